"""Driving coordinates: actuators, chosen joints, end-effector tasks; and the
forces a motion asks for along freedoms no actuator drives.
"""

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from ski_pin import Mechanism
from ski_pin.engine import assembly
from ski_pin.exceptions import ConvergenceError, UnderactuatedError

DATA = Path(__file__).resolve().parents[1] / "data" / "example_parallel_robots"


def swing(center, t, amp=0.1):
    arg = 2 * np.pi * t[:, None] + np.arange(len(center))
    w = 2 * np.pi
    return (
        center + amp * np.sin(arg),
        amp * w * np.cos(arg),
        -amp * w * w * np.sin(arg),
    )


def not_idle(mech):
    """The coordinates other than the welded pair's spin (its two hinges)."""
    spin = {mech.q_index("closedloop1_A"), mech.q_index("closedloop1_B")}
    return [i for i in range(mech.model.nq) if i not in spin]


@pytest.fixture(scope="module")
def five_bar():
    mech = Mechanism.from_urdf(
        str(DATA / "5bar_linkage" / "robot.urdf"), "robot.yaml", end_effector="effector"
    )
    q0 = mech.assemble().q
    return mech.replace(q_guess=q0), q0


def test_driven_by_its_elbows_the_five_bar_has_the_motor_driven_forces(five_bar):
    mech, q0 = five_bar
    t = np.linspace(0.0, 1.0, 11)
    by_motors = mech.state_from_actuators(*swing(q0[mech.actuated_q], t), q0, t)
    ref = mech.inverse_dynamics(by_motors)
    # The same motion given by the two passive elbow joints.
    elbows = ["free1", "free2"]
    idx = [mech.v_index(j) for j in elbows]
    by_elbows = mech.state_from_joints(
        elbows, by_motors.q[:, idx], by_motors.v[:, idx], by_motors.a[:, idx], q0, t
    )
    # The same configurations but for the idle spin of the welded pair.
    keep = not_idle(mech)
    np.testing.assert_allclose(by_elbows.q[:, keep], by_motors.q[:, keep], atol=1e-9)
    got = mech.inverse_dynamics(by_elbows)
    peak = np.abs(ref.actuator_forces).max()
    assert np.abs(got.actuator_forces - ref.actuator_forces).max() < 1e-8 * peak


def test_the_five_bar_driven_by_its_end_point_in_its_plane(five_bar):
    # Its end point moves in the world y-z plane: task "yz". The same motion
    # given as the end point's path gives the motors' forces again.
    mech, q0 = five_bar
    t = np.linspace(0.0, 1.0, 11)
    by_motors = mech.state_from_actuators(*swing(q0[mech.actuated_q], t), q0, t)
    ref = mech.inverse_dynamics(by_motors)
    model, data = mech.model, mech.model.createData()
    fid = mech.frame_id("effector")
    P, V, A = (np.zeros((len(t), 2)) for _ in range(3))
    world = pin.LOCAL_WORLD_ALIGNED
    for i, (q, v, a) in enumerate(zip(by_motors.q, by_motors.v, by_motors.a)):
        pin.forwardKinematics(model, data, q, v, a)
        P[i] = pin.updateFramePlacement(model, data, fid).translation[1:]
        V[i] = pin.getFrameVelocity(model, data, fid, world).linear[1:]
        A[i] = pin.getFrameClassicalAcceleration(model, data, fid, world).linear[1:]
    got = mech.inverse_dynamics(P, V, A, task="yz")
    keep = not_idle(mech)
    np.testing.assert_allclose(got.state.q[:, keep], by_motors.q[:, keep], atol=1e-9)
    peak = np.abs(ref.actuator_forces).max()
    assert np.abs(got.actuator_forces - ref.actuator_forces).max() < 1e-8 * peak


def test_a_motion_no_actuator_can_give_raises_naming_the_freedom():
    # The four-bar whose rocker may spin, driven by its crank and by the spin
    # accelerating: nothing drives the spin, so the spin's torque is missing.
    from test_fourbar import _spin_fourbar

    spin, q0 = _spin_fourbar(["crank_joint"])
    t = np.linspace(0.0, 1.0, 21)
    crank = q0[spin.q_index("crank_joint")]
    drive = swing(np.array([crank, 0.7]), t, amp=0.3)
    state = spin.state_from_joints(["crank_joint", "rocker_spin"], *drive, q0, t)
    with pytest.raises(UnderactuatedError, match=r"rocker_spin") as err:
        spin.inverse_dynamics(state)
    assert err.value.freedoms[0] == "rocker_spin"
    # Asked for, the least-squares forces come with the residual: the spin
    # torque the motion needs, I_xx of the rocker times the spin's
    # acceleration (the spin axis is the rocker's own x, through its CoM).
    res = spin.inverse_dynamics(state, least_squares=True)
    ixx = spin.model.inertias[spin.joint_id("rocker_spin")].inertia[0, 0]
    spin_acc = state.a[:, spin.v_index("rocker_spin")]
    np.testing.assert_allclose(
        res.equation_residual, np.abs(ixx * spin_acc), rtol=1e-6, atol=1e-12
    )
    # Driven by the crank alone, the spin follows its own dynamics: balanced.
    ok = spin.state_from_actuators(
        drive[0][:, :1], drive[1][:, :1], drive[2][:, :1], q0, t
    )
    assert spin.inverse_dynamics(ok).equation_residual.max() < 1e-9


def test_forward_kinematics_assembles_where_newton_does_not_converge():
    # The Talos-like leg from neutral: Newton stops at a residual near 1
    # (the report); forward kinematics then assembles by damped least
    # squares and finds the foot where the assembled configuration has it.
    mech = Mechanism.from_urdf(
        str(DATA / "talos_like" / "robot.urdf"), "robot.yaml", end_effector="foot"
    )
    assembled = mech.assemble()
    motors = assembled.q[mech.actuated_q]
    with pytest.raises(ConvergenceError, match="residual 9.8"):
        mech.close_loops(mech.neutral(), motors)
    pose = mech.forward_kinematics(motors, mech.neutral())
    np.testing.assert_allclose(pose, mech.end_effector_pose(assembled.q), atol=1e-9)


def test_inverse_kinematics_falls_back_to_damped_least_squares():
    # Newton given two iterations from a far start cannot converge; the
    # damped least squares from the same start closes to the pose.
    import rss6

    mech = Mechanism.from_urdf(rss6.urdf(), rss6.sidecar())
    pose = np.array([0.05, -0.04, 0.65, 0.2, -0.15, 0.25])
    far = mech.neutral()
    far[:24] += np.random.default_rng(1).uniform(-1.0, 1.0, 24)
    q = assembly.solve_pose(mech, pose, far, max_iter=2)
    np.testing.assert_allclose(mech.end_effector_pose(q), pose, atol=1e-10)
    assert np.max(np.abs(mech.closure_residual(q))) < 1e-10
