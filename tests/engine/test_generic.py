import json
from importlib.metadata import files

import numpy as np
import pinocchio as pin
import pytest

import problems
from ski_pin import InputError, Mechanism
from ski_pin.machines.catalog import default_urdf_dir
from ski_pin.machines.ski.motions import carving, carving_skier


def _erd_urdf(name: str) -> str:
    """A URDF shipped by the example-robot-data package (found via its metadata)."""
    for f in files("example-robot-data"):
        if f.name == name:
            return str(f.locate())
    raise FileNotFoundError(name)


def test_generic_numeric_ik_equals_the_closed_form_on_the_ski_leg():
    generic = Mechanism.from_urdf(
        default_urdf_dir() / "left_leg.urdf",
        default_urdf_dir() / "left_leg.closures.json",
    )
    leg = problems.leg("left")
    poses = problems.poses("left", 20, seed=12)
    q = leg.closed_configuration(poses[0]) + 0.02  # one rough guess, then continuation
    for pose in poses:
        q = generic.solve_pose(pose, q)
        np.testing.assert_allclose(q, leg.closed_configuration(pose), atol=1e-10)
    # From the neutral configuration Newton may find another assembly mode (a
    # clear StrokeLimitError then); from a nearby guess it finds this one.
    generic = generic.replace(q_guess=leg.closed_configuration(poses[3]) + 0.02)
    np.testing.assert_allclose(
        generic.forward_kinematics(leg.inverse_kinematics(poses[3])),
        poses[3],
        atol=1e-10,
    )
    np.testing.assert_allclose(
        generic.inverse_kinematics(poses[3]),
        leg.inverse_kinematics(poses[3]),
        atol=1e-10,
    )


def test_generic_code_paths_reproduce_the_legs_dynamics():

    generic = Mechanism.from_files(default_urdf_dir() / "left_leg.urdf")
    leg = problems.leg("left")
    traj = carving(20.0)
    load = carving_skier(traj)
    generic = generic.replace(q_guess=leg.closed_configuration(traj.pose[0]) + 0.01)
    ours = leg.inverse_dynamics(traj, load=load)
    theirs = generic.inverse_dynamics(traj, load=load)
    np.testing.assert_allclose(theirs.actuator_forces, ours.actuator_forces, atol=1e-8)
    # The sidecar carries the elastic members, so the compliant split of the
    # files alone is the leg's (same members, numeric IK instead of closed form).
    ours_c = leg.inverse_dynamics(traj, load=load, reaction_split="compliant")
    theirs_c = generic.inverse_dynamics(traj, load=load, reaction_split="compliant")
    np.testing.assert_allclose(
        theirs_c.end_effector_deflection,
        ours_c.end_effector_deflection,
        rtol=1e-7,
        atol=1e-15,
    )
    np.testing.assert_allclose(
        theirs_c.multipliers, ours_c.multipliers, rtol=1e-7, atol=1e-6
    )
    # A mechanism whose description declares no members refuses the split.
    bare = Mechanism.from_urdf(
        default_urdf_dir() / "left_leg.urdf",
        {**generic_sidecar(), "members": []},
    )
    bare = bare.replace(q_guess=generic.q_guess)
    with pytest.raises(InputError, match="declares none"):
        bare.inverse_dynamics(traj, load=load, reaction_split="compliant")


def generic_sidecar() -> dict:
    return json.loads((default_urdf_dir() / "left_leg.closures.json").read_text())


@pytest.mark.parametrize("n", [10, 40])  # below and above BATCH_MIN_SAMPLES
@pytest.mark.parametrize("urdf", ["double_pendulum.urdf", "ur5_robot.urdf"])
def test_tree_inverse_dynamics_equals_rnea(urdf, n):
    path = _erd_urdf(urdf)
    model = pin.buildModelFromUrdf(path)
    names = list(model.names)[1:]
    sidecar = {"format": "ski_pin-closures/1", "closures": [], "actuated_joints": names}
    mech = Mechanism.from_urdf(path, sidecar)
    rng = np.random.default_rng(0)
    q = np.array([pin.randomConfiguration(mech.model) for _ in range(n)])
    v = rng.normal(size=(n, mech.model.nv))
    a = rng.normal(size=(n, mech.model.nv))
    res = mech.joint_inverse_dynamics(q, v, a)
    data = mech.model.createData()
    for i in range(n):
        tau = pin.rnea(mech.model, data, q[i], v[i], a[i])
        np.testing.assert_allclose(
            res.actuator_forces[i], tau[mech.actuated_v], atol=1e-12
        )


def test_double_pendulum_closed_at_its_tip():
    # example-robot-data's double pendulum (hinges about x, links along z),
    # with a tip link added and the tip closed to a world anchor by a point
    # closure: a planar triangle, so 0 DOF and one redundant (out-of-plane) row.
    import mujoco

    from ski_pin.engine.structure import mobility
    from ski_pin.validation.mujoco import (
        joint_map,
        mass_matrix,
    )
    from ski_pin.validation.mujoco_generic import mujoco_model_from_mechanism

    text = open(_erd_urdf("double_pendulum.urdf")).read()
    base = Mechanism.from_urdf(
        text,
        {
            "format": "ski_pin-closures/1",
            "closures": [],
            "actuated_joints": ["joint1", "joint2"],
        },
    )
    q0 = np.array([0.4, -0.9])
    tip_local = np.array([0.0, 0.0, 0.2])  # 0.2 m up link2
    tip = base.frame_placement(q0, "link2").act(tip_local)
    extra = (
        f'<link name="tip"/><joint name="tip_mount" type="fixed"><parent link="link2"/>'
        f'<child link="tip"/><origin xyz="0 0 0.2"/></joint>'
        f'<link name="anchor"/><joint name="anchor_mount" type="fixed">'
        f'<parent link="base_link"/><child link="anchor"/>'
        f'<origin xyz="{tip[0]} {tip[1]} {tip[2]}"/></joint></robot>'
    )
    closed = Mechanism.from_urdf(
        text.replace("</robot>", extra),
        {
            "format": "ski_pin-closures/1",
            "closures": [
                {
                    "name": "tip",
                    "type": "point_3d",
                    "parent_frame": "anchor",
                    "child_frame": "tip",
                }
            ],
            "actuated_joints": ["joint1", "joint2"],
        },
    )
    assert np.max(np.abs(closed.closure_residual(q0))) < 1e-12
    r = mobility(closed, q0, platform=False)
    assert (r.closure_rows, r.rank, r.dof, r.redundant) == (3, 2, 0, 1)
    model = mujoco_model_from_mechanism(closed)
    data = mujoco.MjData(model)
    jm = joint_map(model, closed.joint_names, closed.actuated_joints)
    qpos = np.zeros(model.nq)
    qpos[jm.qpos] = q0
    M = mass_matrix(model, data, qpos)[np.ix_(jm.dof, jm.dof)]
    Mp = pin.crba(closed.model, closed.data, q0)
    np.testing.assert_allclose(M, np.triu(Mp) + np.triu(Mp, 1).T, atol=1e-12)
    # MuJoCo's connect rows span the same space as ours.
    J_mj = data.efc_J.reshape(data.nefc, model.nv)[:, jm.dof]
    J = closed.closure_jacobian(q0)
    assert np.linalg.matrix_rank(np.vstack([J, J_mj]), tol=1e-9) == 2
