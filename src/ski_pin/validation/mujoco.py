"""MuJoCo as an independent engine: its own model writer and inverse dynamics.

The MuJoCo model is built with ``mujoco.MjSpec`` straight from
:class:`~ski_pin.machines.ski.parameters.MechanismParameters`, with its own joint table
and its own mirroring, not from our URDF: an error in the URDF writer or in
the dynamics shows up as a disagreement. Joint names are those of
docs/machine.md (prefixed ``left_`` / ``right_`` in the machine).

``mj_inverse`` alone gives no actuator forces for a closed chain (with the
welds satisfied, ``efc_force`` is zero), so the inverse dynamics here
projects: ``tau = M qdd + qfrc_bias - qfrc(load)`` with MuJoCo's mass matrix
(``mj_fullM``), bias forces and dense constraint Jacobian (``efc_J``), and
solves ``[S, J^T] [u; lambda] = tau``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ski_pin.engine.trajectory import Load
from ski_pin.exceptions import InputError, UnknownNameError
from ski_pin.machines.ski.parameters import MechanismParameters

__all__ = [
    "configured",
    "mujoco_module",
    "JointMap",
    "MJ_ACTUATED",
    "MujocoInverseDynamics",
    "MujocoTracking",
    "TIGHT_SOLIMP",
    "TIGHT_SOLREF",
    "build_mujoco_model",
    "joint_map",
    "mass_matrix",
    "mujoco_inverse_dynamics",
    "mujoco_tracking",
    "mujoco_xml",
    "projected_inverse_dynamics",
]

#: Tight weld settings (default MuJoCo welds keep loops closed to ~1e-4 m only).
TIGHT_SOLREF = (0.005, 1.0)
TIGHT_SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)
#: Actuated joints in actuator order.
MJ_ACTUATED = ("L1", "L2", "L3", "pulley", "pitch", "steer")


def mujoco_module():
    """The ``mujoco`` module, or an ImportError that says how to install it."""
    try:
        import mujoco
    except ImportError as exc:  # pragma: no cover - mujoco is a dependency
        raise ImportError("the MuJoCo cross-check needs `pip install mujoco`") from exc
    return mujoco


def _leg_table(params: MechanismParameters):
    """(joint, type, axis, parent body, position, child body) of the left leg.

    Written from the parameters, independently of
    :mod:`ski_pin.machines.ski.description`.
    """
    g = params.geometry
    c, b, zr = g.rod_length, g.platform_half_size, g.rail_height
    X, Y, Z = (1, 0, 0), (0, 1, 0), (0, 0, 1)
    return (
        ("pulley", "slide", Y, None, (0, 0, 0), "carriage"),
        ("L1", "slide", X, "carriage", (0, 0, zr), "pru_front_slider"),
        ("pru_front_hinge", "hinge", Y, "pru_front_slider", (0, 0, 0), "pru_front_rod"),
        ("pru_front_u_y", "hinge", Y, "pru_front_rod", (0, 0, c), "pru_front_cross"),
        ("pru_front_u_x", "hinge", X, "pru_front_cross", (0, 0, 0), "platform"),
        ("pitch", "hinge", Y, "platform", (-b, 0, 0), "pitch_yoke"),
        ("steer", "hinge", Z, "pitch_yoke", (0, 0, 0), "ski_plate"),
        ("L3", "slide", X, "carriage", (0, 0, zr), "pru_rear_slider"),
        ("pru_rear_hinge", "hinge", Y, "pru_rear_slider", (0, 0, 0), "pru_rear_rod"),
        ("pru_rear_u_y", "hinge", Y, "pru_rear_rod", (0, 0, c), "pru_rear_cross"),
        ("pru_rear_u_x", "hinge", X, "pru_rear_cross", (0, 0, 0), "pru_rear_closure"),
        (
            "prpr_slider",
            "slide",
            X,
            "carriage",
            (0, g.cylinder_base_y, g.cylinder_base_z),
            "prpr_slider_block",
        ),
        (
            "prpr_base_hinge",
            "hinge",
            X,
            "prpr_slider_block",
            (0, 0, 0),
            "cylinder_barrel",
        ),
        ("L2", "slide", Z, "cylinder_barrel", (0, 0, 0), "cylinder_rod"),
        ("prpr_top_hinge", "hinge", X, "cylinder_rod", (0, 0, 0), "prpr_closure"),
    )


def _add_leg(
    spec,
    params: MechanismParameters,
    side: str,
    prefix: str,
    solref: Sequence[float],
    solimp: Sequence[float],
) -> None:
    mujoco = mujoco_module()
    sy = -1.0 if side == "right" else 1.0

    def pos(p):  # mirror a point about the x-z plane for the right leg
        return [p[0], sy * p[1], p[2]]

    def axis(a, kind):  # a slide axis is a vector, a hinge axis a pseudo-vector
        if side == "left":
            return list(a)
        return [a[0], -a[1], a[2]] if kind == "slide" else [-a[0], a[1], -a[2]]

    bodies: dict[str | None, Any] = {None: spec.worldbody}
    for joint, kind, ax, parent, p, child in _leg_table(params):
        body = bodies[parent].add_body(name=prefix + child, pos=pos(p))
        bp = params.body(child)
        body.mass = bp.mass
        body.ipos = pos(bp.com)
        body.inertia = list(np.diag(bp.inertia()))  # diagonal: mirroring keeps it
        body.explicitinertial = True
        j = body.add_joint(name=prefix + joint, axis=axis(ax, kind))
        j.type = (
            mujoco.mjtJoint.mjJNT_SLIDE
            if kind == "slide"
            else mujoco.mjtJoint.mjJNT_HINGE
        )
        bodies[child] = body
    g = params.geometry
    b = g.platform_half_size
    bodies["platform"].add_site(
        name=prefix + "platform_rear_u", pos=pos((-2 * b, 0, 0))
    )
    bodies["platform"].add_site(
        name=prefix + "platform_cylinder_top", pos=pos((-b, g.cylinder_top_offset, 0))
    )
    bodies["platform"].add_site(name=prefix + "platform_center", pos=pos((-b, 0, 0)))
    bodies["ski_plate"].add_site(
        name=prefix + "ski_plate_E", pos=(0, 0, g.plate_height)
    )
    bodies["pru_rear_closure"].add_site(name=prefix + "pru_rear_closure", pos=(0, 0, 0))
    bodies["prpr_closure"].add_site(name=prefix + "prpr_closure", pos=(0, 0, 0))
    for name, s1, s2 in (
        ("closure_rear_u", "platform_rear_u", "pru_rear_closure"),
        ("closure_cylinder_top", "platform_cylinder_top", "prpr_closure"),
    ):
        eq = spec.add_equality(name=prefix + name)
        eq.type = mujoco.mjtEq.mjEQ_WELD
        eq.objtype = mujoco.mjtObj.mjOBJ_SITE
        eq.name1, eq.name2 = prefix + s1, prefix + s2
        data = np.zeros(mujoco.mjNEQDATA)
        data[10] = 1.0  # torquescale
        eq.data = data
        eq.solref = list(solref)
        eq.solimp = list(solimp)


def _set_options(opt, gravity, timestep: float) -> None:
    """Gravity, step, dense Jacobians, RK4 and no contacts (dynamics only).

    ``opt`` is a compiled model's ``opt`` or a spec's ``option``.
    """
    mujoco = mujoco_module()
    opt.gravity = np.asarray(gravity, dtype=float)
    opt.timestep = timestep
    opt.jacobian = mujoco.mjtJacobian.mjJAC_DENSE
    opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT


def configured(model, gravity, timestep: float):
    """``model`` with the options of :func:`_set_options`."""
    _set_options(model.opt, gravity, timestep)
    return model


def build_mujoco_model(
    params: MechanismParameters | None = None,
    side: str = "left",
    solref: Sequence[float] = TIGHT_SOLREF,
    solimp: Sequence[float] = TIGHT_SOLIMP,
    timestep: float = 5e-4,
):
    """Build the MuJoCo model of one leg (``"left"``/``"right"``) or ``"both"``.

    Parameters
    ----------
    params
        Mechanism parameters (default: the machine of docs/machine.md).
    side
        ``"left"``, ``"right"`` or ``"both"`` (joint names prefixed then).
    solref, solimp
        Weld softness (see :data:`TIGHT_SOLREF`, :data:`TIGHT_SOLIMP`).
    timestep
        Integration step [s].

    Returns
    -------
    mujoco.MjModel with dense Jacobians and RK4 integration.
    """
    params = MechanismParameters.default() if params is None else params
    return _spec(params, side, solref, solimp, timestep).compile()


def _spec(params, side, solref, solimp, timestep):
    """The MjSpec of one leg or both, with the options of :func:`_configured`."""
    mujoco = mujoco_module()
    if side not in ("left", "right", "both"):
        raise InputError(f"unknown side {side!r}; expected 'left', 'right' or 'both'")
    spec = mujoco.MjSpec()
    spec.modelname = "ski_simulator" if side == "both" else f"{side}_leg"
    sides = ("left", "right") if side == "both" else (side,)
    for s in sides:
        _add_leg(spec, params, s, f"{s}_" if side == "both" else "", solref, solimp)
    _set_options(spec.option, (0.0, 0.0, -params.gravity), timestep)
    return spec


def mujoco_xml(
    params: MechanismParameters | None = None,
    side: str = "both",
    solref: Sequence[float] = TIGHT_SOLREF,
    solimp: Sequence[float] = TIGHT_SOLIMP,
    timestep: float = 5e-4,
) -> str:
    """MJCF text of :func:`build_mujoco_model`'s model (same options).

    ``mujoco.MjModel.from_xml_string`` of it gives the same model: same
    bodies, joints and welds; MuJoCo's writer keeps 6 significant digits of
    the masses, inertias and positions.
    """
    params = MechanismParameters.default() if params is None else params
    spec = _spec(params, side, solref, solimp, timestep)
    spec.compile()
    return spec.to_xml()


@dataclass(frozen=True)
class JointMap:
    """Index maps between our joint order and a MuJoCo model's, by name."""

    qpos: NDArray[np.intp]  #: MuJoCo qpos address of each of our joints
    dof: NDArray[np.intp]  #: MuJoCo dof address of each of our joints
    actuated_dof: NDArray[np.intp]  #: MuJoCo dofs of the actuators, in order


def joint_map(model, joint_names: Sequence[str], actuated: Sequence[str]) -> JointMap:
    """Map joint names (ours) to a MuJoCo model's addresses."""
    mujoco = mujoco_module()

    def jid(name):
        i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if i < 0:
            raise UnknownNameError(f"MuJoCo model has no joint {name!r}")
        return i

    ids = [jid(n) for n in joint_names]
    return JointMap(
        np.array([model.jnt_qposadr[i] for i in ids]),
        np.array([model.jnt_dofadr[i] for i in ids]),
        np.array([model.jnt_dofadr[jid(n)] for n in actuated]),
    )


def mass_matrix(model, data, qpos: NDArray[np.float64]) -> NDArray[np.float64]:
    """MuJoCo's joint-space mass matrix ``(nv, nv)`` at ``qpos``."""
    mujoco = mujoco_module()
    data.qpos[:] = qpos
    mujoco.mj_forward(model, data)
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)
    return M


@dataclass(frozen=True)
class MujocoInverseDynamics:
    """Actuator forces from MuJoCo's own dynamics.

    Attributes
    ----------
    actuator_forces
        ``(N, 6)`` [N, N m] in order L1, L2, L3, L4, pitch, steer.
    residual
        ``(N,)`` ``||[S, J^T] x - tau||``.
    """

    actuator_forces: NDArray[np.float64]
    residual: NDArray[np.float64]


def mujoco_inverse_dynamics(
    model,
    trajectory,
    load: Load | None = None,
    *,
    leg=None,
    prefix: str = "",
    state=None,
) -> MujocoInverseDynamics:
    """Actuator forces of a leg's trajectory computed by MuJoCo.

    The joint trajectory (q, v, a) comes from ``leg.kinematic_state``; the
    mass matrix, bias forces, constraint Jacobian and the load's generalised
    force all come from MuJoCo.

    Parameters
    ----------
    model
        From :func:`build_mujoco_model`.
    trajectory
        A :class:`~ski_pin.engine.trajectory.Trajectory` of the leg's ski plate.
    load
        Load on frame E, or ``None``.
    leg
        The :class:`~ski_pin.machines.ski.leg.Leg` that gives the joint trajectory. By
        default the default-parameter leg of the model's side (``left_leg`` /
        ``right_leg``); pass it for other parameters or for the two-leg model.
    prefix
        Joint-name prefix in ``model`` (``"left_"`` in the two-leg model).
    state
        ``leg.kinematic_state(trajectory)`` if already computed.
    """
    mujoco_module()  # a clear ImportError early if mujoco is missing
    if leg is None:
        from ski_pin.machines.ski.leg import Leg

        model_name = bytes(model.names).split(b"\0", 1)[0].decode()
        side = {"left_leg": "left", "right_leg": "right"}.get(model_name)
        if side is None:
            raise InputError("pass leg= for a model that is not a single leg")
        leg = Leg(side)
    state = leg.kinematic_state(trajectory) if state is None else state
    return projected_inverse_dynamics(
        model,
        leg,
        state,
        load,
        joint_names=[prefix + n for n in leg.joint_names],
        actuated=[prefix + n for n in MJ_ACTUATED],
        equalities=[prefix + nm for nm in ("closure_rear_u", "closure_cylinder_top")],
        plate_site=prefix + "ski_plate_E",
    )


def projected_inverse_dynamics(
    model,
    mech,
    state,
    load: Load | None,
    *,
    joint_names,
    actuated,
    equalities,
    plate_site,
) -> MujocoInverseDynamics:
    """MuJoCo's projected inverse dynamics of ``mech``'s kinematic state.

    ``tau = M qdd + qfrc_bias - qfrc(load)`` from MuJoCo, then
    ``[S, J^T] [u; lambda] = tau`` with the rows of the named equalities.
    ``joint_names`` are MuJoCo's names of ``mech.joint_names`` (same order).
    """
    mujoco = mujoco_module()
    data = mujoco.MjData(model)
    jm = joint_map(model, list(joint_names), list(actuated))
    our_v = np.array([mech.v_index(n) for n in mech.joint_names])
    our_q = np.array([mech.q_index(n) for n in mech.joint_names])
    n, nv, na = state.q.shape[0], model.nv, len(actuated)
    loaded = load is not None
    if load is not None:
        f, m = load.samples(n)
        site_e = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, plate_site)
        body_e = model.site_bodyid[site_e]
    S = np.zeros((nv, na))
    S[jm.actuated_dof, np.arange(na)] = 1.0
    eq_ids = [
        mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_EQUALITY, nm) for nm in equalities
    ]
    u = np.zeros((n, na))
    res = np.zeros(n)
    M = np.zeros((nv, nv))
    qfrc = np.zeros(nv)
    free = _free_joints(model, mech, joint_names)
    rows_of = np.unique(np.concatenate([jm.dof] + [d + np.arange(6) for *_, d in free]))
    for i in range(n):
        data.qpos[:] = 0.0
        data.qvel[:] = 0.0
        qacc = np.zeros(nv)
        data.qpos[jm.qpos] = state.q[i, our_q]
        data.qvel[jm.dof] = state.v[i, our_v]
        qacc[jm.dof] = state.a[i, our_v]
        for iq, iv, qadr, dadr in free:
            _set_free(data, qacc, state, i, iq, iv, qadr, dadr)
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, data, M)
        tau = M @ qacc + data.qfrc_bias
        if loaded:
            qfrc[:] = 0.0
            mujoco.mj_applyFT(
                model, data, f[i], m[i], data.site_xpos[site_e], body_e, qfrc
            )
            tau = tau - qfrc
        rows = [
            r
            for r in range(data.nefc)
            if data.efc_type[r] == mujoco.mjtConstraint.mjCNSTR_EQUALITY
            and data.efc_id[r] in eq_ids
        ]
        J = data.efc_J.reshape(data.nefc, nv)[rows]
        A = np.hstack([S, J.T])[rows_of]
        x, *_ = np.linalg.lstsq(A, tau[rows_of], rcond=None)
        u[i] = x[:na]
        res[i] = np.linalg.norm(A @ x - tau[rows_of])
    return MujocoInverseDynamics(u, res)


def _free_joints(model, mech, joint_names) -> list[tuple[int, int, int, int]]:
    """(our q index, our v index, MuJoCo qpos and dof address) of free joints."""
    mujoco = mujoco_module()
    out = []
    for ours, theirs in zip(mech.joint_names, joint_names):
        joint = mech.model.joints[mech.joint_id(ours)]
        if joint.nq == 7 and joint.nv == 6:
            j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, theirs)
            out.append(
                (joint.idx_q, joint.idx_v, model.jnt_qposadr[j], model.jnt_dofadr[j])
            )
    return out


def _set_free(data, qacc, state, i, iq, iv, qadr, dadr) -> None:
    """A free joint's state in MuJoCo's coordinates from Pinocchio's.

    Pinocchio's free flyer: position, quaternion (x, y, z, w); velocity and
    (spatial) acceleration in the body frame. MuJoCo's free joint: the
    quaternion (w, x, y, z); the linear velocity and acceleration (classical)
    of the body origin in the world, the angular ones in the body frame.
    """
    q, v, a = state.q[i, iq : iq + 7], state.v[i, iv : iv + 6], state.a[i, iv : iv + 6]
    R = pin.Quaternion(q[6], q[3], q[4], q[5]).matrix()
    data.qpos[qadr : qadr + 3] = q[:3]
    data.qpos[qadr + 3 : qadr + 7] = [q[6], q[3], q[4], q[5]]
    data.qvel[dadr : dadr + 3] = R @ v[:3]
    data.qvel[dadr + 3 : dadr + 6] = v[3:]
    qacc[dadr : dadr + 3] = R @ (a[:3] + np.cross(v[3:], v[:3]))
    qacc[dadr + 3 : dadr + 6] = a[3:]


@dataclass(frozen=True)
class MujocoTracking:
    """MuJoCo forward co-simulation of one leg.

    Attributes
    ----------
    time
        ``(N,)`` [s] at the trajectory samples.
    plate_position_error
        ``(N,)`` |E_mujoco - E_ref| [m].
    plate_angle_error
        ``(N,)`` rotation angle between the plate orientations [rad].
    closure_gap
        ``(N,)`` largest weld-site distance [m] (constraint softness).
    """

    time: NDArray[np.float64]
    plate_position_error: NDArray[np.float64]
    plate_angle_error: NDArray[np.float64]
    closure_gap: NDArray[np.float64]


def mujoco_tracking(
    model,
    leg,
    trajectory,
    reference,
    load: Load | None = None,
    kp: float = 2000.0,
    kd: float = 100.0,
) -> MujocoTracking:
    """Drive MuJoCo with our inverse-dynamics forces plus the light PD.

    ``reference`` is our :class:`~ski_pin.engine.dynamics.InverseDynamicsResult` for
    ``trajectory``; forces are interpolated linearly to MuJoCo's step, and the
    PD acts on the actuator errors (gains as in the rigid-dynamics issue).
    """
    import pinocchio as pin

    mujoco = mujoco_module()
    data = mujoco.MjData(model)
    jm = joint_map(model, list(leg.joint_names), list(MJ_ACTUATED))
    our_q = np.array([leg.q_index(n) for n in leg.joint_names])
    our_v = np.array([leg.v_index(n) for n in leg.joint_names])
    st = reference.state
    data.qpos[jm.qpos] = st.q[0, our_q]
    data.qvel[jm.dof] = st.v[0, our_v]
    mujoco.mj_forward(model, data)
    t_ref = trajectory.time
    site_e = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "ski_plate_E")
    body_e = model.site_bodyid[site_e]
    pairs = [
        (
            mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, a),
            mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, b),
        )
        for a, b in (
            ("platform_rear_u", "pru_rear_closure"),
            ("platform_cylinder_top", "prpr_closure"),
        )
    ]
    loaded = load is not None
    f, m = (
        load.samples(len(trajectory))
        if load is not None
        else (np.zeros((len(trajectory), 3)), np.zeros((len(trajectory), 3)))
    )
    dt = model.opt.timestep
    steps = int(round((t_ref[-1] - t_ref[0]) / dt))
    out_pos, out_ang, out_gap, out_t = [], [], [], []
    next_sample = 0
    ref_poses = trajectory.pose
    from scipy.spatial.transform import Rotation

    R_ref = Rotation.from_euler("XYZ", ref_poses[:, 3:]).as_matrix()

    def interp(t, table):
        return np.array([np.interp(t, t_ref, col) for col in table.T])

    for k in range(steps + 1):
        t = t_ref[0] + k * dt
        if next_sample < len(t_ref) and t >= t_ref[next_sample] - 1e-12:
            i = next_sample
            pe = data.site_xpos[site_e]
            Re = data.site_xmat[site_e].reshape(3, 3)
            out_t.append(t_ref[i])
            out_pos.append(np.linalg.norm(pe - ref_poses[i, :3]))
            out_ang.append(np.linalg.norm(pin.log3(R_ref[i].T @ Re)))
            out_gap.append(
                max(
                    np.linalg.norm(data.site_xpos[a] - data.site_xpos[b])
                    for a, b in pairs
                )
            )
            next_sample += 1
        if k == steps:
            break
        u = (
            interp(t, reference.actuator_forces)
            + kp * (interp(t, st.actuators) - data.qpos[jm.qpos][leg.actuated_q])
            + kd
            * (interp(t, st.actuator_velocities) - data.qvel[jm.dof][leg.actuated_v])
        )
        data.qfrc_applied[:] = 0.0
        data.qfrc_applied[jm.actuated_dof] = u
        if loaded:
            j = min(int(np.searchsorted(t_ref, t)), len(t_ref) - 1)
            mujoco.mj_applyFT(
                model,
                data,
                f[j],
                m[j],
                data.site_xpos[site_e],
                body_e,
                data.qfrc_applied,
            )
        mujoco.mj_step(model, data)
    return MujocoTracking(
        np.array(out_t), np.array(out_pos), np.array(out_ang), np.array(out_gap)
    )
