"""Closed-loop robots others describe: five models of example-parallel-robots.

The URDF and ``robot.yaml`` files are the collection's own (BSD-3, LAAS-CNRS
and INRIA; ``tests/data/example_parallel_robots/LICENSE``), loaded by
``Mechanism.from_urdf(urdf, "robot.yaml")`` with nothing written by hand.
For each: the mobility against the hand count, assembly from the neutral
configuration, the inverse dynamics driven by the motors against
Pinocchio's own ``constraintDynamics`` run forward with those forces, and
against MuJoCo's projected inverse dynamics of the same files.
"""

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from ski_pin import Mechanism
from ski_pin.engine.backend import numpy_route
from ski_pin.engine.simulation import ConstraintForward

DATA = Path(__file__).resolve().parents[1] / "data" / "example_parallel_robots"

#: (dof, redundant closure rows, actuated, idle, underactuated) by hand, no
#: end effector named (the collection names none).
HAND_COUNTS = {
    # Six revolutes about parallel axes; the 6D weld between the two
    # "sphere" bodies is 3 planar rows (3 redundant). 6 - 3 = 3: the
    # five-bar's 2, and the welded pair spinning on its two coaxial
    # revolutes (idle: it moves no motor).
    "5bar_linkage": (3, 3, 2, 1, 0),
    # Fourteen parallel revolutes, three planar welds of 3 rows each (9
    # redundant): 14 - 9 = 5, two motors and one idle spin per weld (each
    # joins two revolute-hung bodies coaxially).
    "robot_delta": (5, 9, 2, 3, 0),
    # Thirteen revolutes; one weld (6 rows) closes a rod between two
    # three-revolute spherical joints: 13 - 6 = 7, six motors and the rod's
    # spin about its own axis.
    "talos_like": (7, 0, 6, 1, 0),
    # Nineteen revolutes, two S-S rods closed by welds: 19 - 12 = 7, five
    # motors and two spins.
    "cassie_like": (7, 0, 5, 2, 0),
    # Twenty-seven revolutes, three S-S rods: 27 - 18 = 9, six motors and
    # three spins (the "mobility 9 for 6 motors").
    "digit_like": (9, 0, 6, 3, 0),
}
MODELS = sorted(HAND_COUNTS)


def load(name):
    with numpy_route():
        return Mechanism.from_urdf(str(DATA / name / "robot.urdf"), "robot.yaml")


@pytest.fixture(scope="module", params=MODELS)
def robot(request):
    mech = load(request.param)
    return request.param, mech, mech.assemble(seeds=8)


def motor_motion(mech, q0, t):
    """Each motor swings 0.1 rad about its assembled angle, phases apart."""
    w, phase = 2 * np.pi, np.arange(len(mech.actuated_joints))
    arg = w * t[:, None] + phase
    return (
        q0[mech.actuated_q] + 0.1 * np.sin(arg),
        0.1 * w * np.cos(arg),
        -0.1 * w * w * np.sin(arg),
    )


def test_the_files_load_with_their_licence():
    assert "BSD 3-Clause" in (DATA / "LICENSE").read_text()
    for name in MODELS:
        mech = load(name)
        assert mech.closures and mech.actuated_joints


def test_assembly_closes_from_the_neutral_configuration(robot):
    # Newton from neutral stops on these (the idle spins make the passive
    # Jacobian singular; the Talos-like one did not converge at all); damped
    # least squares with a line search closes every one from neutral.
    name, mech, assembled = robot
    assert assembled.residual < 1e-10
    assert np.max(np.abs(mech.closure_residual(assembled.q))) < 1e-10
    assert assembled.start == "neutral"


def test_mobility_matches_the_hand_count(robot):
    name, mech, assembled = robot
    r = mech.mobility(assembled.q)
    assert (r.dof, r.redundant, r.actuated, r.idle, r.underactuated) == HAND_COUNTS[
        name
    ]


def test_motor_driven_dynamics_against_pinocchio_forward_dynamics(robot):
    name, mech, assembled = robot
    t = np.linspace(0.0, 1.0, 11)
    state = mech.state_from_actuators(
        *motor_motion(mech, assembled.q, t), assembled.q, t
    )
    assert state.max_closure_error < 1e-9
    res = mech.inverse_dynamics(state)
    peak = np.abs(res.actuator_forces).max()
    assert res.equation_residual.max() < 1e-9 * peak
    # Redundant welds (the planar ones) need the proximal iterations.
    forward = ConstraintForward(mech, mu=1e-10, iterations=200)
    act = mech.actuated_v
    for i in range(len(t)):
        a = forward(state.q[i], state.v[i], res.actuator_forces[i])
        scale = np.abs(state.a[i, act]).max()
        assert np.abs(a[act] - state.a[i, act]).max() < 1e-8 * scale


def test_motor_driven_dynamics_against_mujoco(robot):
    from ski_pin.validation.mujoco_generic import projected_actuator_forces

    name, mech, assembled = robot
    t = np.linspace(0.0, 1.0, 6)
    state = mech.state_from_actuators(
        *motor_motion(mech, assembled.q, t), assembled.q, t
    )
    ours = mech.inverse_dynamics(state)
    theirs = projected_actuator_forces(mech, state)
    peak = np.abs(ours.actuator_forces).max()
    # Measured 1e-11 (five-bar) to 9e-9 (Digit-like): MuJoCo gives the
    # massless links between the revolutes of a spherical joint 1e-9 kg.
    assert np.abs(theirs - ours.actuator_forces).max() < 1e-7 * peak


def test_the_five_bar_weighs_what_its_file_says():
    # Its two "sphere" links weigh 654 498 kg each in the collection's URDF
    # (a density slip in the CAD export, not ours): the motor torques are
    # about 1.2e6 N m. The engine takes the file as written.
    mech = load("5bar_linkage")
    masses = {
        f.name: mech.model.inertias[f.parentJoint].mass
        for f in mech.model.frames
        if f.type == pin.FrameType.BODY and f.name.startswith("sphere")
    }
    assert masses and min(masses.values()) > 6.5e5


def test_a_replay_draws_a_collection_model_with_its_meshes(tmp_path):
    from ski_pin.viz.replay import record_html

    mech = load("5bar_linkage")
    q0 = mech.assemble().q
    t = np.linspace(0.0, 1.0, 21)
    state = mech.state_from_actuators(*motor_motion(mech, q0, t), q0, t)
    page = record_html(mech, state, tmp_path / "five_bar.html")
    html = page.read_text()
    # The STL meshes beside the URDF are in the page (none reported missing).
    assert "ski-pin-missing" not in html
    assert page.stat().st_size > 1_000_000
    # A model whose meshes are absent says so on the page.
    bare = Mechanism.from_urdf(
        (DATA / "robot_delta" / "robot.urdf").read_text(),
        DATA / "robot_delta" / "robot.yaml",
    )
    q0 = bare.assemble().q
    state = bare.state_from_actuators(*motor_motion(bare, q0, t), q0, t)
    html = record_html(bare, state, tmp_path / "delta.html").read_text()
    assert "meshes not found beside the URDF" in html


def test_each_collection_model_replays(robot, tmp_path):
    from ski_pin.viz.replay import record_html

    name, mech, assembled = robot
    t = np.linspace(0.0, 1.0, 6)
    state = mech.state_from_actuators(
        *motor_motion(mech, assembled.q, t), assembled.q, t
    )
    html = record_html(mech, state, tmp_path / f"{name}.html").read_text()
    # Meshes are vendored for the five-bar only; the page says when not.
    has_meshes = any((DATA / name).glob("*.stl"))
    assert ("meshes not found beside the URDF" in html) != has_meshes
