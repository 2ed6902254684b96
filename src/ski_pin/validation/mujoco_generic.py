"""Any mechanism in MuJoCo: the URDF tree, with its closures as equalities.

MuJoCo reads the URDF itself; the closures become ``weld`` (6D) and
``connect`` (3D point) equalities between sites at the closure frames.
Agreement with ski_pin then checks the equations, not the model.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ski_pin.validation.mujoco import (
    TIGHT_SOLIMP,
    TIGHT_SOLREF,
    configured,
    mujoco_module,
    projected_inverse_dynamics,
)

__all__ = [
    "BOUND_INERTIA",
    "BOUND_MASS",
    "mujoco_model_from_mechanism",
    "projected_actuator_forces",
]

#: MuJoCo refuses moving bodies without mass (the links between the three
#: revolutes of a spherical joint written in URDF): it gets at least this
#: mass [kg] and rotational inertia [kg m^2], which bodies with any real
#: mass already exceed. Their effect on the forces is of this order.
BOUND_MASS = 1e-9
BOUND_INERTIA = 1e-12


def mujoco_model_from_mechanism(
    mech,
    solref: Sequence[float] = TIGHT_SOLREF,
    solimp: Sequence[float] = TIGHT_SOLIMP,
    timestep: float = 5e-4,
):
    """Convert any :class:`~ski_pin.engine.mechanism.Mechanism` to MuJoCo.

    MuJoCo reads the URDF tree itself (static links kept, not fused); sites
    are added at every closure frame and at the end effector, and the
    closures become ``weld`` (6D) or ``connect`` (3D point) equalities.
    Joint names are kept. Massless moving bodies get :data:`BOUND_MASS` and
    :data:`BOUND_INERTIA` (MuJoCo's ``boundmass`` and ``boundinertia``).
    """
    import pinocchio as pin

    mujoco = mujoco_module()
    from lxml import etree

    # Dynamics only: drop visuals and collisions (meshes need not exist here).
    root = etree.fromstring(mech.urdf_text.encode())
    for el in root.xpath("//visual | //collision"):
        el.getparent().remove(el)
    root.append(
        etree.fromstring(
            '<mujoco><compiler fusestatic="false" discardvisual="true" '
            f'boundmass="{BOUND_MASS}" boundinertia="{BOUND_INERTIA}"/></mujoco>'
        )
    )
    urdf = etree.tostring(root).decode()
    spec = mujoco.MjSpec.from_string(urdf)
    model_pin = mech.model

    def add_site(frame_name: str) -> str:
        f = mech.frame(frame_name)
        # The body moved by the frame's joint is the link of that joint.
        link = (
            next(
                fr.name
                for fr in model_pin.frames
                if fr.type == pin.FrameType.BODY
                and fr.parentJoint == f.parentJoint
                and model_pin.frames[fr.parentFrame].type == pin.FrameType.JOINT
            )
            if f.parentJoint > 0
            else "world"
        )
        body = spec.worldbody if link == "world" else spec.body(link)
        name = f"site_{frame_name}"
        if spec.site(name) is None:
            M = f.placement
            quat = pin.Quaternion(M.rotation)
            body.add_site(
                name=name,
                pos=list(M.translation),
                quat=[quat.w, quat.x, quat.y, quat.z],
            )
        return name

    for c in mech.closures:
        s1, s2 = add_site(c.parent_frame), add_site(c.child_frame)
        eq = spec.add_equality(name=c.name)
        eq.type = mujoco.mjtEq.mjEQ_WELD if c.rows == 6 else mujoco.mjtEq.mjEQ_CONNECT
        eq.objtype = mujoco.mjtObj.mjOBJ_SITE
        eq.name1, eq.name2 = s1, s2
        data = np.zeros(mujoco.mjNEQDATA)
        if c.rows == 6:
            data[10] = 1.0  # torquescale
        eq.data = data
        eq.solref = list(solref)
        eq.solimp = list(solimp)
    for frame in mech.end_effector_frames:
        add_site(frame)
    return configured(spec.compile(), mech.model.gravity.linear, timestep)


def projected_actuator_forces(mech, state):
    """MuJoCo's actuator forces ``(N, n_act)`` for a state of ``mech``.

    :func:`ski_pin.validation.mujoco.projected_inverse_dynamics` on the model
    :func:`mujoco_model_from_mechanism` builds, every closure an equality and
    no load: MuJoCo's mass matrix, bias forces and constraint Jacobians at
    the state's q, v, a.
    """
    return projected_inverse_dynamics(
        mujoco_model_from_mechanism(mech),
        mech,
        state,
        None,
        joint_names=mech.joint_names,
        actuated=mech.actuated_joints,
        equalities=[c.name for c in mech.closures],
        plate_site="",
    ).actuator_forces
