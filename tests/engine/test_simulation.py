"""Forward simulation: constrained accelerations, integrators, tracking."""

import numpy as np
import pinocchio as pin
import pytest

import problems
from ski_pin import Trajectory
from ski_pin.machines.ski.motions import carving, carving_skier, paper


def test_constraint_dynamics_returns_the_prescribed_accelerations():
    leg = problems.leg("left")
    traj = carving(100.0)
    load = carving_skier(traj)
    res = leg.inverse_dynamics(traj, load=load)
    model, data = leg.model, leg.model.createData()
    cms = pin.StdVec_RigidConstraintModel()
    for cm in leg.constraint_models:
        cms.append(cm)
    cds = pin.StdVec_RigidConstraintData()
    for cm in cms:
        cds.append(cm.createData())
    pin.initConstraintDynamics(model, data, cms, cds)
    fid = leg.frame_id(leg.end_effector_frame)
    f, m = load.samples(len(traj))
    for i in range(0, len(traj), 10):
        q, v = res.state.q[i], res.state.v[i]
        pin.computeJointJacobians(model, data, q)
        JE = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        tau = leg.selection @ res.actuator_forces[i] + JE.T @ np.concatenate(
            [f[i], m[i]]
        )
        a = pin.constraintDynamics(
            model, data, q, v, tau, cms, cds, pin.ProximalSettings(1e-14, 1e-9, 50)
        )
        np.testing.assert_allclose(a, res.state.a[i], atol=1e-8)


def test_forward_simulation_drift_and_tracking():
    from ski_pin.engine.simulation import tracking_controller

    leg = problems.leg("left")
    traj = paper(0.01, 1000.0)
    ref = leg.inverse_dynamics(traj)
    # Light PD (2000 N/m, 100 N s/m; same in N m/rad for the motors).
    sim = leg.simulate(traj, tracking_controller(leg, ref, kp=2000.0, kd=100.0))
    assert sim.closure_error.max() < 1e-6
    poses = np.array([leg.end_effector_pose(q) for q in sim.q])
    assert np.max(np.abs(poses[:, :3] - traj.pose[:, :3])) < 1e-4  # 0.1 mm
    assert (
        np.degrees(np.max(np.abs(poses[:, 3:] - traj.pose[:, 3:]))) < 0.01
    )  # 0.01 deg


def test_open_loop_replay_follows_the_reference_at_first():
    # Without feedback the replay is unstable in the long run, but over the
    # first 0.2 s the inverse-dynamics forces alone must reproduce the motion.
    leg = problems.leg("left")
    full = paper(0.01, 1000.0)
    traj = Trajectory(
        full.time[:201], full.pose[:201], full.twist[:201], full.accel[:201]
    )
    sim = leg.simulate(traj)
    poses = np.array([leg.end_effector_pose(q) for q in sim.q])
    assert np.max(np.abs(poses[:, :3] - traj.pose[:, :3])) < 1e-6


def test_simulate_rejects_a_bad_schedule():
    leg = problems.leg("left")
    traj = paper(0.01, 1000.0)
    with pytest.raises(ValueError, match="schedule must have shape"):
        leg.simulate(traj, np.zeros((3, 6)))


@pytest.mark.parametrize("integrator, order", [("euler", 1), ("midpoint", 2)])
def test_cheaper_integrators_converge_to_rk4_at_their_order(integrator, order):
    # Open loop over 0.1 s from the reference forces: the error against RK4
    # at the same step must fall by 2**order when the step halves.
    from ski_pin.engine.simulation import simulate

    leg = problems.leg("left")
    errors = []
    for rate in (1000.0, 2000.0, 4000.0):
        full = paper(0.01, rate)
        n = int(round(0.1 * rate)) + 1
        traj = Trajectory(full.time[:n], full.pose[:n], full.twist[:n], full.accel[:n])
        u = leg.inverse_dynamics(traj).actuator_forces
        st = leg.kinematic_state(traj.pose[0], traj.twist[0], traj.accel[0])
        runs = [
            simulate(leg, st.q[0], st.v[0], u, 1.0 / rate, n - 1, integrator=i)
            for i in ("rk4", integrator)
        ]
        errors.append(np.abs(runs[0].q[-1] - runs[1].q[-1]).max())
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert errors[0] > 1e-12  # the scheme is not RK4
    np.testing.assert_allclose(ratios, 2.0**order, rtol=0.2)


def test_simulate_rejects_an_unknown_integrator():
    leg = problems.leg("left")
    traj = paper(0.01, 1000.0)
    with pytest.raises(ValueError, match="unknown integrator 'verlet'"):
        leg.simulate(traj, integrator="verlet")


def test_machine_simulation_in_one_model_equals_each_legs_own():
    # The legs share only the fixed base: simulating the 12-DOF model must
    # give each leg's own simulation (same PD, same loads, same steps).
    from ski_pin.engine.simulation import tracking_controller

    sim = problems.machine()
    trajs, loads = [], []
    for side in ("left", "right"):
        full = carving(1000.0, side=side)
        t = Trajectory(full.time[:81], full.pose[:81], full.twist[:81], full.accel[:81])
        trajs.append(t)
        loads.append(carving_skier(t))
    both = sim.simulate(*trajs, loads=tuple(loads), kp=2e4, kd=300.0, one_model=True)
    legs = sim.simulate(*trajs, loads=tuple(loads), kp=2e4, kd=300.0)
    for leg, traj, load in zip(sim.legs, trajs, loads):
        ref = leg.inverse_dynamics(traj, load=load)
        own = leg.simulate(traj, tracking_controller(leg, ref, 2e4, 300.0), load=load)
        # The per-leg run tracks its reference: the actuated joints stay on the
        # inverse-kinematics path (the feed-forward forces do the work, the PD
        # only corrects: 0.1 mm / 1 mrad over these 80 ms).
        act = legs[leg.side].q[:, leg.actuated_q]
        assert np.abs(act - ref.state.actuators).max() < 1e-4
        mine = both[leg.side]
        assert mine.q.shape == own.q.shape
        np.testing.assert_allclose(mine.q, own.q, atol=1e-10)
        np.testing.assert_allclose(mine.actuator_forces, own.actuator_forces, atol=1e-6)
        assert mine.closure_error.max() < 1e-9
        moved = np.abs(mine.q[-1] - mine.q[0]).max()
        assert moved > 1e-3  # the comparison is between moving legs


def test_machine_simulation_rejects_mismatched_times():
    sim = problems.machine()
    left = paper(0.01, 1000.0)
    right = paper(0.01, 500.0, side="right")
    with pytest.raises(ValueError, match="same times"):
        sim.simulate(left, right)


def test_five_solver_iterations_give_the_motion_of_twenty():
    # The default proximal iteration count must not change the physics: the
    # carving motion under the skier load, RK4, against 20 iterations.
    from ski_pin.engine.simulation import tracking_controller

    leg = problems.leg("right")
    full = carving(1000.0, side="right")
    traj = Trajectory(
        full.time[:301], full.pose[:301], full.twist[:301], full.accel[:301]
    )
    load = carving_skier(traj)
    ctl = tracking_controller(leg, leg.inverse_dynamics(traj, load=load), 2e4, 300.0)
    runs = [leg.simulate(traj, ctl, load=load, solver_iterations=k) for k in (5, 20)]
    moved = np.abs(runs[1].q[-1] - runs[1].q[0]).max()
    assert moved > 1e-2
    np.testing.assert_allclose(runs[0].q, runs[1].q, atol=1e-12)
    np.testing.assert_allclose(runs[0].a, runs[1].a, atol=1e-8)
    with pytest.raises(ValueError, match="solver_iterations must be >= 1"):
        leg.simulate(traj, ctl, solver_iterations=0)
