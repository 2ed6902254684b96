"""Geometric calibration from poses and actuator readings of a different leg."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from ski_pin import Leg
from ski_pin.exceptions import InputError
from ski_pin.identification.calibration import GEOMETRY_KEYS, calibrate
from ski_pin.machines.ski.parameters import MechanismParameters
from ski_pin.machines.ski.variation import vary
from ski_pin.machines.ski.workspace import random_reachable_poses

#: The built leg's lengths differ from the drawing by 1-2 mm [m].
ERRORS = dict(zip(GEOMETRY_KEYS, (2e-3, -1.5e-3, 1e-3, -2e-3, 1.2e-3, -1e-3, 1.5e-3)))


def _built():
    nominal = MechanismParameters.default()
    g = nominal.geometry
    return Leg(
        "left",
        vary(nominal, {f"geometry.{k}": getattr(g, k) + e for k, e in ERRORS.items()}),
    )


def test_the_seven_lengths_come_back_to_a_tenth_of_a_millimetre(tmp_path):
    built, drawing = _built(), Leg("left")
    rng = np.random.default_rng(3)
    poses = random_reachable_poses(built, 500, rng)
    assert np.degrees(np.abs(poses[:, 3]).max()) > 20  # roll up to about 25 deg
    act = built.inverse_kinematics(poses)  # every stroke respected
    act[:, :4] += 5e-6 * rng.standard_normal((500, 4))  # 5 um encoder noise
    cal = calibrate(drawing, poses, act)
    for k in GEOMETRY_KEYS:
        assert abs(cal.geometry[k] - getattr(built.params.geometry, k)) < 1e-4, k
    assert cal.rank == 7 and cal.unidentifiable == ()
    assert cal.rms_residual_m < 1e-5  # the noise, not a misfit
    # The standard deviations are honest: each error within 5 of its std.
    for k in GEOMETRY_KEYS:
        assert (
            abs(cal.geometry[k] - getattr(built.params.geometry, k))
            < 5 * cal.std[k] + 1e-7
        )
    back = Leg(
        "left", MechanismParameters.from_toml(cal.to_toml(tmp_path / "cal.toml"))
    )
    np.testing.assert_allclose(
        back.inverse_kinematics(poses)[:, :4], act[:, :4], atol=5e-5
    )


def test_poses_that_cannot_separate_two_lengths_are_named():
    # Level poses at one height: the rod length and the rail height enter the
    # front and rear actuators only through sqrt(c^2 - (z_P - z_r)^2), which
    # one height cannot split.
    built, drawing = _built(), Leg("left")
    rng = np.random.default_rng(0)
    poses = np.tile([0.0, 0.32, 0.92, 0.0, 0.0, 0.0], (40, 1))
    poses[:, 0] += rng.uniform(-0.1, 0.1, 40)
    poses[:, 1] += rng.uniform(-0.05, 0.05, 40)
    cal = calibrate(drawing, poses, built.inverse_kinematics(poses))
    assert cal.rank < 7
    assert any("rod_length" in u and "rail_height" in u for u in cal.unidentifiable)
    # The suggested poses add what is missing: other heights and rolls.
    assert (
        np.ptp(cal.suggested_poses[:, 2]) > 0.01
        or np.abs(cal.suggested_poses[:, 3]).max() > 0.05
    )


def test_bad_input_is_refused():
    leg = Leg("left")
    with pytest.raises(InputError, match=r"\(N, 6\)"):
        calibrate(leg, np.zeros((10, 6)), np.zeros((10, 5)))
    with pytest.raises(InputError, match="unknown geometry key"):
        calibrate(leg, np.zeros((10, 6)), np.zeros((10, 6)), keys=("rod",))


def test_a_generic_mechanisms_joint_placements_are_calibrated():
    # The Stewart platform as a generic mechanism (its URDF and sidecar): the
    # built machine has leg 0's base joint 2 mm and -1.5 mm off the drawing;
    # its closed-form IK (another route) gives the "measured" leg lengths.

    from ski_pin import Mechanism, StewartPlatform

    drawing = StewartPlatform()
    generic = Mechanism(drawing.urdf_text, drawing.sidecar, gravity=9.81).replace(
        end_effector_frame=drawing.end_effector_frame
    )
    j = drawing.joint_id("leg0_u_x")
    built = StewartPlatform()
    M = built.model.jointPlacements[j]
    true_xy = M.translation[:2] + np.array([2e-3, -1.5e-3])
    rng = np.random.default_rng(1)
    poses = drawing.stewart.neutral_pose + rng.uniform(-1, 1, (40, 6)) * [
        0.08,
        0.08,
        0.06,
        0.08,
        0.08,
        0.1,
    ]
    # The built leg lengths: the distance from the moved base point to the
    # platform point, by the closed form with the base point replaced.
    b = built.stewart.base_points().copy()
    b[0, :2] = true_xy
    R = Rotation.from_euler("XYZ", poses[:, 3:]).as_matrix()
    tops = poses[:, None, :3] + np.einsum(
        "nij,kj->nki", R, built.stewart.platform_points()
    )
    lengths = np.linalg.norm(tops - b[None], axis=2)
    cal = calibrate(generic, poses, lengths, keys=("leg0_u_x.x", "leg0_u_x.y"))
    np.testing.assert_allclose(
        [cal.geometry["leg0_u_x.x"], cal.geometry["leg0_u_x.y"]], true_xy, atol=1e-6
    )
    assert cal.rank == 2
    with pytest.raises(InputError, match="JOINT.x"):
        calibrate(generic, poses, lengths)
    with pytest.raises(InputError, match="parameter file"):
        cal.to_toml("x.toml")
