"""A 6-RSS motion platform from a URDF and a sidecar: six idle rod spins.

The description (``tests/rss6.py``) is the engine's only input. Checks:
the hand count of its freedoms, the crank torques of a pose trajectory
against d'Alembert's virtual work on the closed-form geometry (a second
formulation, not a second engine), Pinocchio's own ``constraintDynamics``
run forward with those torques, and the route the data takes.
"""

import numpy as np
import pinocchio as pin
import pytest

import rss6
from ski_pin import Mechanism
from ski_pin.engine.backend import kernel_info, numpy_route
from ski_pin.engine.simulation import ConstraintForward

AMPLITUDE = np.array([0.03, -0.02, 0.025, 0.06, -0.05, 0.07])  # m, rad
NEUTRAL = np.array([0.0, 0.0, rss6.HEIGHT, 0.0, 0.0, 0.0])
OMEGA = 2 * np.pi  # rad/s


def pose_at(t):
    return NEUTRAL + AMPLITUDE * np.sin(OMEGA * t)


def motion(t):
    s, c = np.sin(OMEGA * t)[:, None], np.cos(OMEGA * t)[:, None]
    return (
        NEUTRAL + AMPLITUDE * s,
        AMPLITUDE * OMEGA * c,
        -AMPLITUDE * OMEGA**2 * s,
    )


@pytest.fixture(scope="module")
def rss():
    with numpy_route():
        return Mechanism.from_urdf(rss6.urdf(), rss6.sidecar())


def spins(mech):
    return [mech.v_index(f"rod_{k}_spin") for k in range(1, 7)]


def test_the_freedoms_by_hand(rss):
    # nv = 6 cranks + 6 x 3 sphere joints + 6 platform = 30; six point
    # closures, 18 independent rows: dof 12. The cranks fix the platform (6
    # actuated) and each rod may spin about its own axis (6 idle).
    r = rss.mobility(rss.closed_configuration(pose_at(0.1)))
    assert (rss.model.nv, r.closure_rows, r.rank) == (30, 18, 18)
    assert (r.dof, r.redundant, r.actuated, r.idle, r.underactuated) == (12, 0, 6, 6, 0)
    # Each idle motion is a spin joint's rate alone (the axis passes through
    # the upper sphere), so the idle basis lies in the spin coordinates.
    assert np.linalg.norm(r.idle_basis[spins(rss)], axis=0) == pytest.approx(
        np.ones(6), abs=1e-12
    )


def test_crank_torques_agree_with_virtual_work_on_the_closed_form_geometry(rss):
    t = np.linspace(0.0, 1.0, 41)
    res = rss.inverse_dynamics(*motion(t))
    u = res.actuator_forces
    peak = np.abs(u).max()
    assert peak > 5.0  # N m: gravity and inertia, not a trivial load
    # The actuation equation is consistent: no force is left on the spins.
    assert res.equation_residual.max() < 1e-10 * peak
    picks = [0, 7, 13, 22, 31, 40]
    theirs = np.array([rss6.virtual_work_torques(pose_at, t[i]) for i in picks])
    assert np.abs(u[picks] - theirs).max() < 1e-6 * peak
    # The cranks' angles are the rod-length equation's, to round-off.
    state = res.state
    for i in picks:
        R = rss6.rotation_of(pose_at(t[i])[3:])
        angles = rss6.crank_angles(pose_at(t[i])[:3], R)
        np.testing.assert_allclose(state.actuators[i], angles, atol=1e-10)


def test_the_rods_do_not_spin_under_the_least_energy_rule(rss):
    # Least kinetic energy: each rod's angular velocity has no component
    # along its axis, though its spin joint's rate is not zero (the three
    # sphere joints share the spin); a minimum-norm rule would leave one.
    t = np.linspace(0.0, 1.0, 11)
    state = rss.kinematic_state(*motion(t))
    model, data = rss.model, rss.model.createData()
    along, rate = [], []
    for q, v in zip(state.q, state.v):
        pin.forwardKinematics(model, data, q, v)
        for k in range(1, 7):
            w = data.v[rss.joint_id(f"rod_{k}_spin")].angular
            along.append(abs(w[2]))  # the rod's axis is its local z
            rate.append(np.linalg.norm(w))
    # Round-off: the spin inertia is 2e-5 of the mass matrix's largest entry,
    # so N^T M v loses about that much of its digits.
    assert max(along) < 1e-9 * max(rate)
    assert np.abs(state.v[:, spins(rss)]).max() > 1e-3


def test_pinocchio_forward_dynamics_with_those_torques_gives_the_motion_back(rss):
    t = np.linspace(0.05, 0.95, 7)
    res = rss.inverse_dynamics(*motion(t))
    state = res.state
    forward = ConstraintForward(rss, mu=1e-12, iterations=50)
    platform = slice(rss.v_index("platform_float"), rss.v_index("platform_float") + 6)
    for i in range(len(t)):
        a = forward(state.q[i], state.v[i], res.actuator_forces[i])
        scale = np.abs(state.a[i]).max()
        # The driven coordinates (the platform's) and the actuators' ...
        for part in (platform, rss.actuated_v):
            assert np.abs(a[part] - state.a[i, part]).max() < 1e-8 * scale
        # ... and the spins follow the same rule as the forward dynamics.
        assert np.abs(a - state.a[i]).max() < 1e-8 * scale


def test_compiled_data_takes_the_reference_route_and_says_why():
    chain = Mechanism.from_urdf(rss6.urdf(), rss6.sidecar())
    if not kernel_info()["route"] == "compiled":
        pytest.skip("the compiled kernel is not built here")
    assert chain.backend == "compiled"
    t = np.linspace(0.0, 1.0, 9)
    ours = chain.inverse_dynamics(*motion(t))
    info = kernel_info(chain)
    assert info["route"] == "numpy" and chain.backend == "reference"
    assert "leaves 6 freedoms open" in info["reason"]
    with numpy_route():
        ref = Mechanism.from_urdf(rss6.urdf(), rss6.sidecar())
    np.testing.assert_allclose(
        ours.actuator_forces, ref.inverse_dynamics(*motion(t)).actuator_forces,
        rtol=0, atol=1e-12,
    )  # fmt: skip


def test_driven_by_its_cranks_it_follows_the_same_motion(rss):
    # The actuator-driven state (forward kinematics by damped least squares,
    # Newton calling the spins singular) finds the platform's pose back, and
    # its torques are the pose-driven ones.
    t = np.linspace(0.0, 0.5, 6)
    res = rss.inverse_dynamics(*motion(t))
    s = res.state
    back = rss.state_from_actuators(
        s.actuators, s.actuator_velocities, s.actuator_accelerations, s.q[0], t
    )
    for q, pose in zip(back.q, motion(t)[0]):
        np.testing.assert_allclose(rss.end_effector_pose(q), pose, atol=1e-9)
    again = rss.state_inverse_dynamics(back)
    peak = np.abs(res.actuator_forces).max()
    assert np.abs(again.actuator_forces - res.actuator_forces).max() < 1e-8 * peak


def test_the_simulation_driven_by_those_torques_follows_the_trajectory(rss):
    # Open loop, RK4 at 2 ms over 0.3 s: the spins follow the forward
    # dynamics, which is the rule the inverse dynamics used.
    from ski_pin.engine.trajectory import Trajectory

    t = np.arange(0.0, 0.3 + 1e-12, 2e-3)
    run = rss.simulate(Trajectory(t, *motion(t)))
    poses = np.array([rss.end_effector_pose(q) for q in run.q])
    # Measured 2.6e-6 (yaw), 8e-7 (pitch), 5e-7 m (x).
    assert np.abs(poses - motion(t)[0]).max() < 1e-5
    assert run.closure_error.max() < 1e-8


def test_crank_torques_against_mujoco(rss):
    # MuJoCo's projected inverse dynamics of the model built from this
    # mechanism (its floating platform a MuJoCo free joint). Measured 1.9e-9
    # of the peak: MuJoCo gives the massless links inside the spheres 1e-9 kg.
    from ski_pin.validation.mujoco_generic import projected_actuator_forces

    t = np.linspace(0.0, 1.0, 6)
    ours = rss.inverse_dynamics(*motion(t))
    theirs = projected_actuator_forces(rss, ours.state)
    peak = np.abs(ours.actuator_forces).max()
    assert np.abs(theirs - ours.actuator_forces).max() < 1e-7 * peak


def test_the_real_time_object_and_the_simulation_take_the_reference_route():
    # Made on compiled data, both see the idle spins before their first call
    # and run on numpy: finite forces, equal to the dataclass API's.
    from ski_pin.engine.trajectory import Trajectory

    if not kernel_info()["route"] == "compiled":
        pytest.skip("the compiled kernel is not built here")
    chain = Mechanism.from_urdf(rss6.urdf(), rss6.sidecar())
    chain = chain.replace(q_guess=chain.neutral())
    rt = chain.realtime()
    assert rt.route != "compiled" and kernel_info(chain)["route"] == "numpy"
    pose, twist, accel = (x[0] for x in motion(np.array([0.1])))
    u = rt.inverse_dynamics(pose, twist, accel)
    ref = chain.inverse_dynamics(pose, twist, accel).actuator_forces[0]
    np.testing.assert_allclose(u, ref, rtol=1e-12, atol=1e-12)
    fresh = Mechanism.from_urdf(rss6.urdf(), rss6.sidecar())
    t = np.arange(0.0, 0.02 + 1e-12, 2e-3)
    run = fresh.simulate(Trajectory(t, *motion(t)))
    assert kernel_info(fresh)["route"] == "numpy"
    assert np.all(np.isfinite(run.q)) and run.closure_error.max() < 1e-8
