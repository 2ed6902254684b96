"""The batch route against Pinocchio's per-sample algorithms and the old route.

Independent references: ``pin.forwardKinematics`` placements, Pinocchio's own
world Jacobian and its time variation, ``pin.rnea`` with ``fext`` and its
``data.f``, and the per-sample route of :mod:`ski_pin.engine.kinematics` and
:mod:`ski_pin.engine.dynamics`, which never touches :mod:`ski_pin.engine.batch`.
"""

import numpy as np
import pinocchio as pin
import pytest

import problems
import ski_pin.engine.dynamics as dynamics_module
import ski_pin.engine.kinematics as kinematics_module
from ski_pin import Trajectory
from ski_pin.engine.batch import supports_batch, tree_batch
from ski_pin.engine.dynamics import inverse_dynamics
from ski_pin.machines.ski.motions import carving, carving_skier, paper
from ski_pin.validation.metrics import ABLATIONS


@pytest.fixture(autouse=True)
def numpy_route(monkeypatch):
    # These tests hold the numpy route's batch against its per-sample route;
    # the compiled kernel is compared with the numpy route in test_kernel.py.
    from conftest import forbid_the_kernel
    from ski_pin.engine import backend

    with backend.numpy_route():
        forbid_the_kernel(monkeypatch)
        yield


def _state_inputs(mech, n=60, rng=None):
    rng = np.random.default_rng(3) if rng is None else rng
    traj = paper(0.01, 1000.0, side=getattr(mech, "side", "left"))
    traj = Trajectory(traj.time[:n], traj.pose[:n], traj.twist[:n], traj.accel[:n])
    state = mech.kinematic_state(traj)
    v = state.v + 0.3 * rng.standard_normal(state.v.shape)  # any velocity
    a = 2.0 * rng.standard_normal(state.a.shape)
    return traj, state, v, a


@pytest.mark.parametrize(
    "mech", [problems.leg("left"), problems.leg("right"), problems.machine().combined()]
)
def test_placements_jacobians_and_rates_match_pinocchio(mech):
    assert supports_batch(mech)
    q = np.array(
        [mech.neutral() + 0.2 * np.sin(k + np.arange(mech.model.nq)) for k in range(7)]
    )
    v = np.cos(np.arange(mech.model.nv))[None] * np.linspace(0.5, 2.0, 7)[:, None]
    batch = tree_batch(mech)
    tree = batch.with_rates(batch.samples(q), q, v)
    model, data = mech.model, mech.model.createData()
    placements = tree.placements()
    for i in range(q.shape[0]):
        J = pin.computeJointJacobians(model, data, q[i])
        np.testing.assert_allclose(tree.jacobian[:, i], J, atol=1e-13)
        for j in range(1, model.njoints):
            np.testing.assert_allclose(
                placements[i, j - 1], data.oMi[j].homogeneous, atol=1e-13
            )
        pin.computeJointJacobiansTimeVariation(model, data, q[i], v[i])
        np.testing.assert_allclose(tree.jacobian_rate[:, i], data.dJ, atol=1e-12)


def test_joint_wrenches_are_rneas_with_external_forces():
    mech = problems.leg("left")
    _, state, v, a = _state_inputs(mech)
    rng = np.random.default_rng(5)
    plate = mech.frame(mech.end_effector_frame).parentJoint
    f_ext = 50.0 * rng.standard_normal((state.q.shape[0], 6))
    batch = tree_batch(mech)
    tree = batch.with_rates(batch.samples(state.q), state.q, v)
    local, world = batch.joint_wrenches(mech.model, tree, v, a, {plate: f_ext})
    tau_ne = batch.joint_torques(tree, world)
    model, data = mech.model, mech.model.createData()
    fext = pin.StdVec_Force()
    for _ in range(model.njoints):
        fext.append(pin.Force.Zero())
    scale = 0.0
    for i in range(state.q.shape[0]):
        fext[plate] = pin.Force(f_ext[i])
        tau = pin.rnea(model, data, state.q[i], v[i], a[i], fext)
        f = np.array([x.vector for x in data.f[1:]])
        scale = max(scale, np.abs(f).max())
        np.testing.assert_allclose(local[i], f, atol=1e-10)
        np.testing.assert_allclose(tau_ne[i], tau, atol=1e-10)
    assert scale > 10.0  # the comparison is not between zeros
    tau_batch = batch.rnea(model, state.q, v, a)
    tau_plain = np.array([pin.rnea(model, data, *x) for x in zip(state.q, v, a)])
    np.testing.assert_allclose(tau_batch, tau_plain, atol=1e-10)


def _per_sample_route(monkeypatch):
    monkeypatch.setattr(kinematics_module, "use_batch", lambda mech, n: False)
    monkeypatch.setattr(dynamics_module, "use_batch", lambda mech, n: False)


@pytest.mark.parametrize("side", ["left", "right"])
def test_batch_inverse_dynamics_equals_the_per_sample_route(side, monkeypatch):
    mech = problems.leg(side)
    traj = carving(500.0, side=side)
    traj = Trajectory(traj.time[:80], traj.pose[:80], traj.twist[:80], traj.accel[:80])
    load = carving_skier(traj)
    fast = mech.inverse_dynamics(traj, load=load)
    assert fast.newton_euler_residual is not None
    assert fast.newton_euler_residual.max() < 1e-9
    _per_sample_route(monkeypatch)
    slow = mech.inverse_dynamics(traj, load=load)
    assert slow.newton_euler_residual is None
    peak = np.abs(slow.actuator_forces).max(axis=0)
    assert np.all(peak > 0.01)  # the comparison is not between zeros
    np.testing.assert_allclose(fast.actuator_forces, slow.actuator_forces, atol=1e-9)
    np.testing.assert_allclose(fast.multipliers, slow.multipliers, atol=1e-8)
    np.testing.assert_allclose(fast.state.v, slow.state.v, atol=1e-12)
    np.testing.assert_allclose(fast.state.a, slow.state.a, atol=1e-10)
    for name, r in slow.reactions.items():
        np.testing.assert_allclose(fast.reaction(name).joint, r.joint, atol=1e-8)
        np.testing.assert_allclose(fast.reaction(name).world, r.world, atol=1e-8)


def test_batch_ablation_variants_equal_the_per_sample_route(monkeypatch):
    mech = problems.leg("left")
    traj, state, _, _ = _state_inputs(mech)
    variants = list(ABLATIONS.values())
    fast = [
        inverse_dynamics(
            mech, state, mech.end_effector_frame, traj.pose, None, t
        ).actuator_forces
        for t in variants
    ]
    _per_sample_route(monkeypatch)
    for t, u in zip(variants, fast):
        slow = inverse_dynamics(
            mech, state, mech.end_effector_frame, traj.pose, None, t
        )
        np.testing.assert_allclose(u, slow.actuator_forces, atol=1e-9)


def test_minimum_norm_multipliers_match_the_pseudo_inverse():
    mech = problems.leg("left")
    traj, state, _, _ = _state_inputs(mech, n=20)
    res = mech.inverse_dynamics(traj)
    J, S = state.closure_jacobians, mech.selection
    data = mech.model.createData()
    for i in range(J.shape[0]):
        tau_closure = np.einsum("ij,i->j", J[i], res.multipliers[i])
        lam_pinv = np.linalg.pinv(J[i].T, rcond=1e-10) @ tau_closure
        np.testing.assert_allclose(res.multipliers[i], lam_pinv, atol=1e-8)
        # and the actuation equation holds against Pinocchio's own RNEA at
        # the state: S u + J^T lambda = M a + h.
        tau = S @ res.actuator_forces[i] + tau_closure
        tau_rnea = pin.rnea(mech.model, data, state.q[i], state.v[i], state.a[i])
        np.testing.assert_allclose(tau, tau_rnea, atol=1e-9 * np.abs(tau_rnea).max())


def test_a_single_sample_takes_the_per_sample_route_and_agrees():
    mech = problems.leg("right")
    traj = carving(500.0, side="right")
    k = 37
    batch = mech.inverse_dynamics(traj)
    assert batch.newton_euler_residual is not None  # the batch route ran
    one = mech.inverse_dynamics(traj.pose[k], traj.twist[k], traj.accel[k])
    assert one.newton_euler_residual is None  # the per-sample route ran
    np.testing.assert_allclose(
        one.actuator_forces[0], batch.actuator_forces[k], atol=1e-9
    )
    for name in ("pru_rear_u_x", "L2", "closure_rear_u"):
        np.testing.assert_allclose(
            one.reaction(name).world[0], batch.reaction(name).world[k], atol=1e-8
        )


def test_compliant_split_is_the_same_below_and_above_the_batch_threshold():
    mech = problems.leg("left")
    full = carving(1000.0)

    def head(n):
        return Trajectory(full.time[:n], full.pose[:n], full.twist[:n], full.accel[:n])

    big, small = head(60), head(5)
    a = mech.inverse_dynamics(big, load=carving_skier(big), reaction_split="compliant")
    b = mech.inverse_dynamics(
        small, load=carving_skier(small), reaction_split="compliant"
    )
    assert a.newton_euler_residual is not None and b.newton_euler_residual is None
    assert np.abs(a.end_effector_deflection).max() > 1e-4  # a real deflection
    np.testing.assert_allclose(b.multipliers, a.multipliers[:5], atol=1e-9)
    np.testing.assert_allclose(
        b.end_effector_deflection, a.end_effector_deflection[:5], atol=1e-15
    )


def test_chunked_batches_equal_one_batch(monkeypatch):
    import ski_pin.engine.batch as batch_module

    mech = problems.leg("left")
    traj = carving(500.0)
    traj = Trajectory(traj.time[:80], traj.pose[:80], traj.twist[:80], traj.accel[:80])
    load = carving_skier(traj)
    whole = mech.inverse_dynamics(traj, load=load, reaction_split="compliant")
    monkeypatch.setattr(batch_module, "BATCH_CHUNK", 32)  # chunks of 32, 32, 16
    cut = mech.inverse_dynamics(traj, load=load, reaction_split="compliant")
    np.testing.assert_allclose(cut.actuator_forces, whole.actuator_forces, atol=1e-10)
    np.testing.assert_allclose(cut.multipliers, whole.multipliers, atol=1e-9)
    np.testing.assert_allclose(cut.state.a, whole.state.a, atol=1e-12)
    np.testing.assert_allclose(
        cut.end_effector_deflection, whole.end_effector_deflection, atol=1e-15
    )
    for name, r in whole.reactions.items():
        np.testing.assert_allclose(cut.reaction(name).world, r.world, atol=1e-9)
    assert cut.state.tree is not None and cut.state.tree.jacobian.shape[1] == 80
