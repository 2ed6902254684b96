import math

import numpy as np
import pytest

import problems
from ski_pin import (
    ConvergenceError,
    SingularConfigurationError,
    StrokeLimitError,
    UnreachablePoseError,
)
from ski_pin.engine.trajectory import Trajectory
from ski_pin.machines.ski.motions import carving, paper


@pytest.mark.parametrize("side", ["left", "right"])
def test_ik_fk_round_trip_over_the_workspace(side):
    leg = problems.leg(side)
    poses = problems.poses(side, 100, seed=21)
    act = leg.inverse_kinematics(poses)
    for pose, a in zip(poses, act):
        np.testing.assert_allclose(leg.forward_kinematics(a), pose, atol=1e-10)


@pytest.mark.parametrize("side", ["left", "right"])
def test_closed_configuration_closes_the_loops(side):
    leg = problems.leg(side)
    for pose in problems.poses(side, 100, seed=22):
        q = leg.closed_configuration(pose)
        assert np.max(np.abs(leg.closure_residual(q))) < 1e-12
        # The tree's own forward kinematics puts frame E at the pose.
        np.testing.assert_allclose(leg.end_effector_pose(q), pose, atol=1e-12)


def test_ik_is_vectorised_and_batch_equals_single():
    leg = problems.leg("left")
    poses = problems.poses("left", 10)
    batch = leg.inverse_kinematics(poses)
    assert batch.shape == (10, 6)
    for p, b in zip(poses, batch):
        np.testing.assert_array_equal(leg.inverse_kinematics(p), b)


def test_ik_matches_the_mechanism_md_self_check_pose():
    # Pose (0, 0.32, 0.92, 0, 0, 0): P = (0, 0.32, 0.80), rods reach
    # w = sqrt(0.8^2 - 0.55^2), the cylinder is vertical: L2 = 0.80 - 0.05.
    act = problems.leg("left").inverse_kinematics([0, 0.32, 0.92, 0, 0, 0])
    w = math.sqrt(0.8**2 - 0.55**2)
    np.testing.assert_allclose(
        act, [0.175 + w, 0.75, -0.175 - w, 0.32, 0, 0], atol=1e-15
    )


def test_right_leg_mirrors_the_left():
    left, right = problems.leg("left"), problems.leg("right")
    poses = problems.poses("left", 20)
    mirrored = poses * np.array([1, -1, 1, -1, 1, -1])
    np.testing.assert_allclose(
        right.inverse_kinematics(mirrored), left.inverse_kinematics(poses), atol=1e-15
    )


@pytest.mark.parametrize("side", ["left", "right"])
def test_kinematic_state_satisfies_closure_and_ik_derivatives(side):
    leg = problems.leg(side)
    traj = carving(rate_hz=2000.0, side=side)
    st = leg.kinematic_state(traj)
    assert st.closure_position_error.max() < 1e-12
    assert st.closure_velocity_error.max() < 1e-10
    assert st.closure_acceleration_error.max() < 1e-10
    # Finite differences of the closed-form IK along the trajectory (h = 0.5 ms,
    # 4th-order central differences: truncation ~ (omega h)^4 ~ 1e-11 relative).
    h = traj.time[1] - traj.time[0]
    act = leg.inverse_kinematics(traj.pose)

    def d(x):
        return (x[:-4] - 8 * x[1:-3] + 8 * x[3:-1] - x[4:]) / (12 * h)

    fd_v = d(act)
    scale_v = np.abs(st.actuator_velocities).max(axis=0) + 1e-300
    assert np.max(np.abs(fd_v - st.actuator_velocities[2:-2]) / scale_v) < 1e-6
    fd_a = d(st.actuator_velocities)
    scale_a = np.abs(st.actuator_accelerations).max(axis=0)
    assert np.max(np.abs(fd_a - st.actuator_accelerations[2:-2]) / scale_a) < 1e-6


@pytest.mark.slow
def test_body_kinematics_against_finite_differences_of_com_positions():
    leg = problems.leg("left")
    traj = carving(rate_hz=4000.0)
    idx = slice(0, 10001, 125)  # sampled across the turn
    bodies = leg.body_kinematics(traj)
    assert set(bodies) == set(b.name for b in leg.params.bodies)
    h = traj.time[1] - traj.time[0]
    for name, bk in bodies.items():
        p, v = bk.position, bk.velocity
        fd_v = (p[2:] - p[:-2]) / (2 * h)
        fd_a = (v[2:] - v[:-2]) / (2 * h)
        for fd, ref in ((fd_v, v[1:-1]), (fd_a, bk.acceleration[1:-1])):
            scale = np.abs(ref).max()
            if scale < 1e-9:
                continue  # a body with no motion of this kind (e.g. a fixed axis)
            assert np.max(np.abs(fd[idx] - ref[idx])) / scale < 1e-6, name
        w = bk.angular_velocity
        fd_w = (w[2:] - w[:-2]) / (2 * h)
        if np.abs(bk.angular_acceleration).max() > 1e-9:
            assert (
                np.max(np.abs(fd_w - bk.angular_acceleration[1:-1]))
                / np.abs(bk.angular_acceleration).max()
            ) < 1e-6, name


def test_body_angular_velocity_against_rotation_finite_differences():
    import pinocchio as pin

    leg = problems.leg("left")
    traj = carving(rate_hz=4000.0)
    st = leg.kinematic_state(
        Trajectory(
            traj.time[100:103],
            traj.pose[100:103],
            traj.twist[100:103],
            traj.accel[100:103],
        )
    )
    h = traj.time[1] - traj.time[0]
    bodies = leg.body_kinematics(st)
    Rs = [leg.frame_placement(q, "ski_plate").rotation for q in st.q]
    w_fd = pin.log3(Rs[2] @ Rs[0].T) / (2 * h)
    np.testing.assert_allclose(w_fd, bodies["ski_plate"].angular_velocity[1], rtol=1e-6)


def test_stroke_limit_error_names_actuator_sample_time_and_limits():
    leg = problems.leg("left")
    with pytest.raises(StrokeLimitError) as err:
        leg.inverse_kinematics(
            paper(literal_pitch=True).pose,
            times=paper(literal_pitch=True).time,
        )
    e = err.value
    assert e.actuator == "pitch" and e.index == 0 and e.time == 0.0
    assert e.value == pytest.approx(math.radians(44.0))
    assert (e.lower, e.upper) == pytest.approx((-math.pi / 6, math.pi / 6))
    assert "pitch" in str(e) and "sample 0" in str(e)
    with pytest.raises(StrokeLimitError, match="actuator L4"):
        leg.inverse_kinematics([0, -0.5, 0.92, 0, 0, 0])


def test_unreachable_pose_names_the_chain_and_heights():
    leg = problems.leg("left")
    poses = np.array([[0, 0.32, 0.92, 0, 0, 0], [0, 0.32, 1.20, 0, 0, 0]])
    with pytest.raises(
        UnreachablePoseError, match=r"front PRU rod cannot reach at sample 1"
    ) as err:
        leg.inverse_kinematics(poses, times=[0.0, 0.5])
    assert "rail-to-platform height 0.83 m >= rod 0.8 m" in str(err.value)
    assert err.value.time == 0.5


def test_nan_input_is_a_value_error():
    leg = problems.leg("left")
    with pytest.raises(ValueError, match="sample 1 is not finite"):
        leg.inverse_kinematics([[0, 0.32, 0.92, 0, 0, 0], [0, np.nan, 0.92, 0, 0, 0]])
    with pytest.raises(ValueError, match="shape"):
        leg.inverse_kinematics([0, 0.32, 0.92])
    with pytest.raises(ValueError, match="not finite"):
        leg.forward_kinematics([np.inf, 0.7, -0.7, 0.3, 0, 0])


def test_forward_kinematics_refuses_bad_actuators():
    leg = problems.leg("left")
    with pytest.raises(StrokeLimitError, match="L1"):
        leg.forward_kinematics([1.5, 0.7, -0.7, 0.3, 0, 0])
    # Sliders too far apart for the rods: no assembly exists.
    with pytest.raises((UnreachablePoseError, ConvergenceError)):
        leg.forward_kinematics([1.2, 0.7, -1.2, 0.3, 0, 0])
    # Rods vertical (L1 - L3 = 2b) is outside the default strokes; widen them.
    from dataclasses import replace

    from ski_pin import Leg
    from ski_pin.machines.ski.parameters import Stroke

    p = leg.params
    wide = Leg(
        "left",
        p.replace(
            strokes=replace(p.strokes, L1=Stroke(0.1, 1.2), L3=Stroke(-1.2, -0.1))
        ),
    )
    with pytest.raises(SingularConfigurationError, match="vertical"):
        wide.forward_kinematics([0.175, 0.7, -0.175, 0.3, 0, 0])
    # From a nearby guess Newton cannot converge at the singular point; either
    # error is a clear refusal (never a wrong pose).
    with pytest.raises((SingularConfigurationError, ConvergenceError)):
        wide.forward_kinematics(
            [0.175, 0.7, -0.175, 0.3, 0, 0],
            pose_guess=[0.0, 0.3, 0.25 + 0.8 + 0.12 - 1e-3, 0, 0, 0],
        )
