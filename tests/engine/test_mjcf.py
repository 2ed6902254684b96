"""Closed chains written in MJCF: a four-bar and a Delta of our own.

``Mechanism.from_mjcf`` reads through MuJoCo's compiler. The four-bar is
checked against the same machine written in URDF (``test_fourbar``), the
Delta against the hand count, Pinocchio's ``constraintDynamics`` and
MuJoCo, driven by its platform's position (``task="xyz"``) and by its
motors.
"""

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from ski_pin import Mechanism
from ski_pin.engine.backend import numpy_route
from ski_pin.engine.simulation import ConstraintForward
from ski_pin.exceptions import ClosureFileError

DATA = Path(__file__).resolve().parents[1] / "data" / "mjcf"
HOME = np.array([0.0, 0.0, -0.45])  # the Delta's platform at qpos0 [m]


def crank_drive(t):
    """The four-bar's crank swinging 0.3 rad at 1 Hz about qpos0."""
    w = 2 * np.pi
    return (
        (0.3 * np.sin(w * t))[:, None],
        (0.3 * w * np.cos(w * t))[:, None],
        (-0.3 * w * w * np.sin(w * t))[:, None],
    )


def test_pinocchio_4_1_reads_only_the_first_tree_of_an_mjcf():
    # The measurement behind reading MJCF through MuJoCo: Pinocchio's own
    # reader keeps the crank's tree and drops the rocker (a second top-level
    # body), then cannot build the connect that names it.
    path = str(DATA / "fourbar.xml")
    assert list(pin.buildModelFromMJCF(path).names) == [
        "universe", "crank_joint", "coupler_joint"
    ]  # fmt: skip
    with pytest.raises(ValueError, match="no.*body named rocker"):
        pin.buildModelAndConstraintsFromMJCF(path)


def test_the_mjcf_four_bar_is_the_urdf_four_bar():
    from test_fourbar import SIDECAR, URDF

    mjcf = Mechanism.from_mjcf(DATA / "fourbar.xml")
    assert mjcf.joint_names == ("crank_joint", "coupler_joint", "rocker_joint")
    assert mjcf.actuator_names == ("crank_motor",)
    assert mjcf.model.gravity.linear[2] == -9.81
    q0 = mjcf.neutral()
    assert np.max(np.abs(mjcf.closure_residual(q0))) < 1e-12  # closed at qpos0
    assert mjcf.mobility(q0).dof == 1
    # The same crank motion on both descriptions, the same assembly mode (the
    # URDF chain started near the MJCF's pose): the same crank torque.
    urdf = Mechanism.from_urdf(URDF, SIDECAR)
    q_urdf = urdf.close_loops(np.array([0.0, -0.92, 2.37]), np.array([0.0]))
    t = np.linspace(0.0, 1.0, 51)
    drive = crank_drive(t)
    ours = mjcf.inverse_dynamics(mjcf.state_from_actuators(*drive, q0, t))
    ref = urdf.inverse_dynamics(urdf.state_from_actuators(*drive, q_urdf, t))
    peak = np.abs(ref.actuator_forces).max()
    assert np.abs(ours.actuator_forces - ref.actuator_forces).max() < 1e-9 * peak


@pytest.fixture(scope="module")
def delta():
    with numpy_route():
        return Mechanism.from_mjcf(DATA / "delta.xml", end_effector="platform")


def platform_motion(t):
    amp, w = np.array([0.05, -0.04, 0.03]), 2 * np.pi
    s, c = np.sin(w * t)[:, None], np.cos(w * t)[:, None]
    return HOME + amp * s, amp * w * c, -amp * w * w * s


def test_the_delta_by_hand(delta):
    q0 = delta.neutral()
    assert np.max(np.abs(delta.closure_residual(q0))) < 1e-12
    np.testing.assert_allclose(delta.end_effector_pose(q0)[:3], HOME, atol=1e-12)
    r = delta.mobility(q0)
    # nv = 3 arms + 6 balls x 3 + 6 (free platform) = 27; 6 connects, 18
    # independent rows: dof 9. The motors fix the three translations (the
    # parallelograms hold the orientation); each rod spins about its axis.
    assert (delta.model.nv, r.closure_rows, r.rank) == (27, 18, 18)
    assert (r.dof, r.redundant, r.actuated, r.idle, r.underactuated) == (9, 0, 3, 6, 0)


def test_the_delta_driven_by_its_platform_position(delta):
    t = np.linspace(0.0, 1.0, 21)
    res = delta.inverse_dynamics(*platform_motion(t), task="xyz")
    state = res.state
    poses = np.array([delta.end_effector_pose(q) for q in state.q])
    np.testing.assert_allclose(poses[:, :3], platform_motion(t)[0], atol=1e-10)
    # The parallelograms keep the platform level: no task needed for it.
    assert np.abs(poses[:, 3:]).max() < 1e-12
    peak = np.abs(res.actuator_forces).max()
    assert res.equation_residual.max() < 1e-10 * peak
    # Pinocchio run forward with those torques gives the motion back.
    platform = delta.v_index("platform_free") + np.arange(6)
    act = delta.actuated_v
    forward = ConstraintForward(delta)
    for i in range(0, len(t), 4):
        a = forward(state.q[i], state.v[i], res.actuator_forces[i])
        for part in (platform, act):
            scale = np.abs(state.a[:, part]).max()  # the motion's peak
            assert np.abs(a[part] - state.a[i, part]).max() < 1e-8 * scale
    # Driven by its motors along the same motion: the same torques.
    back = delta.state_from_actuators(
        state.actuators, state.actuator_velocities, state.actuator_accelerations,
        state.q[0], t,
    )  # fmt: skip
    again = delta.inverse_dynamics(back)
    assert np.abs(again.actuator_forces - res.actuator_forces).max() < 1e-8 * peak


def test_the_delta_against_mujoco(delta):
    from ski_pin.validation.mujoco_generic import projected_actuator_forces

    t = np.linspace(0.0, 1.0, 6)
    ours = delta.inverse_dynamics(*platform_motion(t), task="xyz")
    theirs = projected_actuator_forces(delta, ours.state)
    peak = np.abs(ours.actuator_forces).max()
    # Measured 1.7e-8 of the peak (the ball joints' massless links get 1e-9
    # kg in MuJoCo); the free platform maps to MuJoCo's free joint.
    assert np.abs(theirs - ours.actuator_forces).max() < 1e-7 * peak


def test_a_task_names_components_and_checks_the_arrays(delta):
    from ski_pin.engine.task import as_task
    from ski_pin.exceptions import InputError

    assert as_task("xyz+yaw").rows == (0, 1, 2, 5)
    assert as_task("xz+pitch").names == ("x", "z", "pitch")
    assert as_task(None).full
    for bad, match in (("xq", "not a component"), ("xx", "twice"), ("", "string")):
        with pytest.raises(InputError, match=match):
            as_task(bad)
    with pytest.raises(InputError, match=r"3 components.*\(N, 3\)"):
        delta.kinematic_state(np.zeros((4, 6)), task="xyz")
    with pytest.raises(InputError, match="sample 1, component 'y'"):
        delta.kinematic_state([HOME, [0.0, np.nan, -0.45]], task="xyz")


def test_mjcf_errors_name_the_file_and_what_is_wrong(tmp_path):
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody><body></mujoco>")
    with pytest.raises(ClosureFileError, match="MuJoCo cannot compile it"):
        Mechanism.from_mjcf(bad)
    tilted = tmp_path / "tilted.xml"
    tilted.write_text(
        (DATA / "fourbar.xml")
        .read_text()
        .replace('gravity="0 0 -9.81"', 'gravity="0 -9.81 0"')
    )
    with pytest.raises(ClosureFileError, match="not along -z"):
        Mechanism.from_mjcf(tilted)


def test_the_mjcf_four_bar_against_pinocchio_and_mujoco():
    from ski_pin.validation.mujoco_generic import projected_actuator_forces

    mech = Mechanism.from_mjcf(DATA / "fourbar.xml")
    t = np.linspace(0.0, 1.0, 11)
    state = mech.state_from_actuators(*crank_drive(t), mech.neutral(), t)
    res = mech.inverse_dynamics(state)
    peak_a = np.abs(state.a[:, mech.actuated_v]).max()
    forward = ConstraintForward(mech)
    for i in range(len(t)):
        a = forward(state.q[i], state.v[i], res.actuator_forces[i])
        assert np.abs(a[mech.actuated_v] - state.a[i, mech.actuated_v]).max() < (
            1e-8 * peak_a
        )
    theirs = projected_actuator_forces(mech, state)
    peak = np.abs(res.actuator_forces).max()
    # Measured 2.4e-9 of the peak: the closure frames' massless links get
    # MuJoCo's 1e-9 kg bound, 1e-8 N m of weight at ~1 m.
    assert np.abs(theirs - res.actuator_forces).max() < 1e-8 * peak


@pytest.mark.parametrize("name", ["fourbar", "delta"])
def test_a_replay_draws_each_mjcf_machine(tmp_path, name):
    from ski_pin.viz.replay import record_html

    mech = Mechanism.from_mjcf(DATA / f"{name}.xml")
    t = np.linspace(0.0, 1.0, 11)
    na = len(mech.actuated_joints)
    arg = 2 * np.pi * t[:, None] + np.arange(na)
    state = mech.state_from_actuators(
        0.1 * np.sin(arg), 0.2 * np.pi * np.cos(arg), -0.4 * np.pi**2 * np.sin(arg),
        mech.neutral(), t,
    )  # fmt: skip
    html = record_html(mech, state, tmp_path / "r.html").read_text()
    # Its geoms are drawn (cylinders from the capsules), nothing is missing.
    assert "ski-pin-missing" not in html and "CylinderGeometry" in html


def _fourbar_variant(tmp_path, name, old, new, extra=()):
    text = (DATA / "fourbar.xml").read_text().replace(old, new)
    for a, b in extra:
        assert a in text
        text = text.replace(a, b)
    path = tmp_path / f"{name}.xml"
    path.write_text(text)
    return Mechanism.from_mjcf(path)


CONNECT = (
    '<connect name="coupler_rocker" body1="coupler" body2="rocker" anchor="1.0 0 0"/>'
)
COUPLER_GEOM = '<geom fromto="0 0 0 1.0 0 0"/>'
ROCKER_GEOM = '<geom fromto="0 0 0 0.8 0 0"/>'


def crank_torque(mech):
    t = np.linspace(0.0, 1.0, 21)
    state = mech.state_from_actuators(*crank_drive(t), mech.neutral(), t)
    return mech.inverse_dynamics(state).actuator_forces


def test_a_connect_between_sites_and_a_weld_read_as_the_same_machine(tmp_path):
    ref = crank_torque(Mechanism.from_mjcf(DATA / "fourbar.xml"))
    peak = np.abs(ref).max()
    # The same closure given by two sites.
    sites = _fourbar_variant(
        tmp_path, "sites", CONNECT,
        '<connect name="coupler_rocker" site1="coupler_tip" site2="rocker_tip"/>',
        [(COUPLER_GEOM, COUPLER_GEOM + '<site name="coupler_tip" pos="1.0 0 0"/>'),
         (ROCKER_GEOM, ROCKER_GEOM + '<site name="rocker_tip" pos="0.8 0 0"/>')],
    )  # fmt: skip
    assert sites.closures[0].rows == 3
    assert np.abs(crank_torque(sites) - ref).max() < 1e-12 * peak
    # A hinged pin at the rocker's tip welded to the coupler's tip: the
    # hinge is the coupler-rocker joint (the pin weighs 1e-9 kg, MuJoCo's
    # least). Planar weld: 6 rows, 3 redundant; dof 1.
    weld = _fourbar_variant(
        tmp_path, "weld", CONNECT,
        '<weld name="coupler_rocker" body1="coupler" body2="pin"/>',
        [(ROCKER_GEOM, ROCKER_GEOM + '<body name="pin" pos="0.8 0 0">'
          '<joint name="pin_joint"/><inertial pos="0 0 0" mass="1e-9" '
          'diaginertia="1e-12 1e-12 1e-12"/></body>')],
    )  # fmt: skip
    assert weld.closures[0].rows == 6
    assert np.max(np.abs(weld.closure_residual(weld.neutral()))) < 1e-12
    r = weld.mobility(weld.neutral())
    assert (r.dof, r.redundant) == (1, 3)
    assert np.abs(crank_torque(weld) - ref).max() < 1e-7 * peak
