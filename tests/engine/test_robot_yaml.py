"""The robot.yaml convention: every key, joint types rewritten, clear errors."""

import numpy as np
import pytest
from test_fourbar import SIDECAR, URDF

from ski_pin import Mechanism
from ski_pin.exceptions import ClosureFileError, UnknownNameError

# The four-bar of test_fourbar: its tip meets the ground pivot at a point.
YAML = """closed_loop: [['ground_pivot', 'rocker_tip']]
type: ['3d']
name_mot: ['crank_joint']
"""


def write(tmp_path, text, urdf=URDF):
    (tmp_path / "robot.urdf").write_text(urdf)
    (tmp_path / "robot.yaml").write_text(text)
    return str(tmp_path / "robot.urdf")


def drive(t):
    w = 2 * np.pi
    return (
        (-0.6 + 0.3 * np.sin(w * t))[:, None],
        (0.3 * w * np.cos(w * t))[:, None],
        (-0.3 * w * w * np.sin(w * t))[:, None],
    )


def test_the_yaml_four_bar_is_the_sidecar_four_bar(tmp_path):
    mech = Mechanism.from_urdf(write(tmp_path, YAML), "robot.yaml")
    assert [c.rows for c in mech.closures] == [3]
    assert mech.closures[0].parent_frame == "ground_pivot"
    assert mech.actuated_joints == ("crank_joint",)
    ref = Mechanism.from_urdf(URDF, SIDECAR)
    q0 = ref.close_loops(np.array([-0.6, 0.2, 1.6]), np.array([-0.6]))
    t = np.linspace(0.0, 1.0, 21)
    ours = mech.inverse_dynamics(mech.state_from_actuators(*drive(t), q0, t))
    theirs = ref.inverse_dynamics(ref.state_from_actuators(*drive(t), q0, t))
    np.testing.assert_allclose(ours.actuator_forces, theirs.actuator_forces, atol=1e-12)


def test_a_spherical_joint_type_adds_the_rockers_idle_spin(tmp_path):
    # The rocker's hinge made SPHERICAL: three revolutes (rocker_joint_x,
    # rocker_joint_y, rocker_joint). The rocker's ends stay in the plane, so
    # the one new freedom is its spin about its own axis (idle), and its
    # inertia is symmetric about that axis: the crank torque is unchanged.
    text = YAML + "joint_name: ['rocker_joint']\njoint_type: ['SPHERICAL']\n"
    mech = Mechanism.from_urdf(write(tmp_path, text), "robot.yaml")
    assert mech.joint_names == (
        "crank_joint", "coupler_joint", "rocker_joint_x", "rocker_joint_y",
        "rocker_joint",
    )  # fmt: skip
    ref = Mechanism.from_urdf(URDF, SIDECAR)
    q_ref = ref.close_loops(np.array([-0.6, 0.2, 1.6]), np.array([-0.6]))
    q0 = np.zeros(5)
    q0[[0, 1]] = q_ref[:2]
    q0[mech.q_index("rocker_joint_y")] = q_ref[2]  # the hinge was about y
    assert np.max(np.abs(mech.closure_residual(q0))) < 1e-12
    r = mech.mobility(q0)
    assert (r.dof, r.actuated, r.idle) == (2, 1, 1)
    t = np.linspace(0.0, 1.0, 21)
    ours = mech.inverse_dynamics(mech.state_from_actuators(*drive(t), q0, t))
    theirs = ref.inverse_dynamics(ref.state_from_actuators(*drive(t), q_ref, t))
    peak = np.abs(theirs.actuator_forces).max()
    assert np.abs(ours.actuator_forces - theirs.actuator_forces).max() < 1e-9 * peak


def test_universal_and_fixed_joint_types(tmp_path):
    text = YAML + (
        "joint_name: ['rocker_joint', 'coupler_joint']\n"
        "joint_type: ['UJOINT_XY', 'FIXED']\n"
    )
    mech = Mechanism.from_urdf(write(tmp_path, text), "robot.yaml")
    assert mech.joint_names == ("crank_joint", "rocker_joint_X", "rocker_joint_Y")
    axes = [mech.model.joints[mech.joint_id(n)].shortname() for n in mech.joint_names]
    assert axes == ["JointModelRY", "JointModelRX", "JointModelRY"]


@pytest.mark.parametrize(
    "text, match",
    [
        (YAML + "colour: red\n", r"unknown keys \['colour'\]"),
        ("type: ['3d']\nname_mot: ['crank_joint']\n", "'closed_loop' is missing"),
        (YAML.replace("['3d']", "['3d', '6d']"), "2 entries for 1"),
        (YAML.replace("'3d'", "'4d'"), "expected '6d' or '3d'"),
        (YAML + "joint_name: ['rocker_joint']\n", "they pair up"),
        (
            YAML + "joint_name: ['rocker_joint']\njoint_type: ['BALL']\n",
            "joint_type 'BALL'",
        ),
        (
            YAML + "joint_name: ['no_such']\njoint_type: ['FIXED']\n",
            "'no_such' is not a joint",
        ),
        ("closed_loop: ground_pivot\nname_mot: []\n", "list of \\[frame_A"),
        ("closed_loop: [[\n", "line 2"),
    ],
)
def test_yaml_errors_name_the_file_and_the_key(tmp_path, text, match):
    with pytest.raises(ClosureFileError, match=match) as err:
        Mechanism.from_urdf(write(tmp_path, text), "robot.yaml")
    assert "robot.yaml" in str(err.value)


def test_a_missing_yaml_names_both_places_looked_at(tmp_path):
    urdf = write(tmp_path, YAML)
    with pytest.raises(ClosureFileError, match="nor beside the URDF"):
        Mechanism.from_urdf(urdf, "other.yaml")
    with pytest.raises(UnknownNameError, match="no frame 'nowhere'"):
        Mechanism.from_urdf(
            write(tmp_path, YAML.replace("rocker_tip", "nowhere")), "robot.yaml"
        )
