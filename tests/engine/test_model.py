import numpy as np
import pinocchio as pin
import pytest

import problems
from ski_pin import Mechanism
from ski_pin.machines.catalog import default_urdf_dir


@pytest.mark.parametrize("side", ["left", "right"])
def test_closure_jacobian_matches_finite_differences(side):
    leg = problems.leg(side)
    rng = np.random.default_rng(11)
    eps = 1e-6
    for pose in problems.poses(side, 5):
        q = leg.closed_configuration(pose)
        J = leg.closure_jacobian(q)
        # At a closed configuration log6 = 0, so d log6/dt equals the relative twist.
        for _ in range(3):
            dq = rng.standard_normal(leg.model.nv)
            fd = (
                leg.closure_residual(pin.integrate(leg.model, q, eps * dq))
                - leg.closure_residual(pin.integrate(leg.model, q, -eps * dq))
            ) / (2 * eps)
            np.testing.assert_allclose(J @ dq, fd, atol=1e-8)


def test_closure_jacobian_spans_pinocchio_constraint_jacobian():
    # Independent route: pinocchio's own RigidConstraintModel Jacobian.
    leg = problems.leg("left")
    for pose in problems.poses("left", 5):
        q = leg.closed_configuration(pose)
        ours = leg.closure_jacobian(q)
        data = leg.model.createData()
        pin.computeJointJacobians(leg.model, data, q)
        blocks = []
        for cm in leg.constraint_models:
            cd = cm.createData()
            cm.calc(leg.model, data, cd)
            blocks.append(pin.getConstraintJacobian(leg.model, data, cm, cd))
        theirs = np.vstack(blocks)
        # Same rows up to a sign convention: closed configuration, c1 == c2.
        sign = np.sign(np.sum(ours * theirs))
        np.testing.assert_allclose(ours, sign * theirs, atol=1e-12)


def test_closure_drift_matches_derivative_of_jacobian():
    leg = problems.leg("left")
    rng = np.random.default_rng(5)
    eps = 1e-6
    for pose in problems.poses("left", 5):
        q = leg.closed_configuration(pose)
        v = rng.standard_normal(leg.model.nv)
        fd = (
            (
                leg.closure_jacobian(pin.integrate(leg.model, q, eps * v))
                - leg.closure_jacobian(pin.integrate(leg.model, q, -eps * v))
            )
            @ v
            / (2 * eps)
        )
        np.testing.assert_allclose(leg.closure_drift(q, v), fd, atol=1e-7)


def test_generic_mechanism_loads_from_files():
    mech = Mechanism.from_files(default_urdf_dir() / "left_leg.urdf")
    leg = problems.leg("left")
    assert mech.joint_names == leg.joint_names
    q = leg.closed_configuration(problems.poses("left", 1)[0])
    np.testing.assert_allclose(
        mech.closure_jacobian(q), leg.closure_jacobian(q), atol=0
    )


def test_a_new_end_effector_frame_is_a_new_model_with_the_new_models_answer():
    # The compiled kernel once kept the first end-effector frame's id: after
    # mech.plate_frame = ..., the next inverse dynamics differed from a fresh
    # mechanism's by 27 N (measured). Now a chain never changes: another frame
    # is a new chain, with new data, and its answer is a fresh chain's.
    import numpy as np

    from ski_pin import Leg, Mechanism
    from ski_pin.exceptions import InputError, UnknownNameError

    pose = np.array([0.0, 0.32, 0.92, 0.1, 0.05, 0.1])
    twist, accel = np.full(6, 0.3), np.full(6, 2.0)
    q = Leg("left").closed_configuration(pose)
    used = Mechanism.from_files("urdf/left_leg.urdf").replace(q_guess=q)
    before = used.inverse_dynamics(pose, twist, accel)  # fills used's data for E
    moved = used.replace(end_effector_frame="ski_plate")
    assert moved.end_effector_frame == "ski_plate"
    assert used.end_effector_frame == "ski_plate_E"  # the old one is unchanged
    assert moved.chain_data is not used.chain_data
    assert not moved.chain_data.kernels and moved.chain_data.tree_batch is None
    other = moved.end_effector_pose(q)
    fresh = Mechanism.from_urdf(
        "urdf/left_leg.urdf", "urdf/left_leg.closures.json", end_effector="ski_plate"
    ).replace(q_guess=q)
    a = moved.inverse_dynamics(other, twist, accel).actuator_forces
    b = fresh.inverse_dynamics(other, twist, accel).actuator_forces
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-9)
    # The old chain still answers for its own frame, as before.
    again = used.inverse_dynamics(pose, twist, accel).actuator_forces
    np.testing.assert_array_equal(again, before.actuator_forces)
    with pytest.raises(UnknownNameError):
        fresh.replace(end_effector_frame="ski_plat")
    with pytest.raises(InputError, match=r"does not change.*replace\(end_effector"):
        fresh.end_effector_frame = "ski_plate"  # type: ignore[misc]
    with pytest.raises(InputError, match="build a new one"):
        fresh.label = "mine"
    with pytest.raises(ValueError, match="read-only"):
        fresh.actuator_lower[0] = -1.0


def test_every_machine_implements_the_engine_hooks_and_the_generic_chain_too():
    from ski_pin import Leg, Mechanism, StewartPlatform
    from ski_pin.engine.hooks import MachineHooks

    generic = Mechanism.from_files("urdf/left_leg.urdf")
    for chain in (Leg("left"), StewartPlatform(), generic):
        assert isinstance(chain, MachineHooks), type(chain).__name__
    # The machines override the hooks they know better; the generic chain keeps
    # the engine's defaults (numeric IK, no transmission angles).
    assert Leg.inverse_kinematics is not Mechanism.inverse_kinematics
    assert StewartPlatform.inverse_kinematics is not Mechanism.inverse_kinematics
    assert Leg.transmission is not Mechanism.transmission
    assert generic.transmission(generic.neutral(), generic.neutral()) is None
    assert Leg("left").label == "left leg" and generic.label is None


def test_the_engine_keeps_no_state_outside_a_chains_data():
    # The structure issue's rule, read from the source: no cache hung on an
    # object's __dict__, no module globals rebound, no memoised functions.
    import re
    from pathlib import Path

    engine = Path(__file__).resolve().parents[2] / "src" / "ski_pin" / "engine"
    banned = re.compile(r"__dict__|^\s*global\s|lru_cache|functools\.cache\b")
    found = [
        f"{path.name}:{n}: {line.strip()}"
        for path in sorted(engine.glob("*.py"))
        for n, line in enumerate(path.read_text().splitlines(), 1)
        if banned.search(line)
    ]
    assert found == []
