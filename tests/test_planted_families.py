"""Tests for the families of bugs the suite once let through (planted mutants).

Each test checks a quantity against an independent route, so it catches the
whole family (a transposed rotation, an inverted scaling, a missed mirror, a
ratio the wrong way, an off-by-one lag, a dropped column, a variance for a
standard deviation, an axis of a reduction), not only one planted line.
"""

import re
import subprocess
import sys

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from ski_pin import Leg, Load, Trajectory, carving, carving_skier
from ski_pin.engine.structure import conditioning


def test_a_plate_frame_load_rotates_to_world_with_R_not_R_transposed():
    # A pose rotated about three axes; the plate-frame force e_x must come out
    # as the plate's x axis in world, R[:, 0], and every force's plate
    # components are recovered by R^T (the inverse route).
    pose = np.array([0.0, 0.32, 0.92, 0.4, -0.3, 0.7])
    traj = Trajectory(np.zeros(1), pose[None], np.zeros((1, 6)), np.zeros((1, 6)))
    R = Rotation.from_euler("XYZ", pose[3:]).as_matrix()
    f_plate, m_plate = np.array([1.0, 2.0, -3.0]), np.array([0.5, -1.0, 2.0])
    ld = Load.in_end_effector_frame(f_plate, m_plate, traj)
    f, m = ld.samples(1)
    np.testing.assert_allclose(R.T @ f[0], f_plate, atol=1e-12)
    np.testing.assert_allclose(R.T @ m[0], m_plate, atol=1e-12)
    unit = Load.in_end_effector_frame([1.0, 0, 0], [0, 0, 1.0], traj).samples(1)
    np.testing.assert_allclose(unit[0][0], R[:, 0], atol=1e-12)
    np.testing.assert_allclose(unit[1][0], R[:, 2], atol=1e-12)


def test_conditioning_singular_values_are_those_of_the_finite_difference_jacobian():
    # d act / d pose by central differences of the closed-form IK, scaled by
    # Da (rotary actuators x Lc) and Dp^-1 (rotations / Lc): the same
    # singular values as the conditioning's, at three poses.
    leg = Leg("left")
    Lc = leg.characteristic_length
    Da = np.diag([1, 1, 1, 1, Lc, Lc])
    Dp_inv = np.diag([1, 1, 1, 1 / Lc, 1 / Lc, 1 / Lc])
    for pose in (
        [0.0, 0.32, 0.92, 0.0, 0.0, 0.0],
        [0.05, 0.4, 0.88, 0.2, -0.05, 0.1],
        [-0.1, 0.3, 0.95, -0.25, 0.08, -0.2],
    ):
        pose = np.asarray(pose)
        h = 1e-6
        G = np.column_stack(
            [
                (
                    leg.inverse_kinematics(pose + h * e)
                    - leg.inverse_kinematics(pose - h * e)
                )
                / (2 * h)
                for e in np.eye(6)
            ]
        )
        s_fd = np.linalg.svd(Da @ G @ Dp_inv, compute_uv=False)
        c = conditioning(leg, pose)
        np.testing.assert_allclose(c.singular_values, s_fd, rtol=1e-6)
        assert c.condition_number == pytest.approx(s_fd[0] / s_fd[-1], rel=1e-6)


def test_the_right_leg_transmission_is_the_left_legs_mirror_image():
    # Mirror symmetry about the x-z plane: the right leg at the mirrored pose
    # has the left leg's rod tilts and cylinder-arm angle, at every roll.
    left, right = Leg("left"), Leg("right")
    for alpha in (-0.3, -0.1, 0.0, 0.15, 0.3):
        pose = np.array([0.03, 0.35, 0.9, alpha, 0.05, 0.1])
        mirrored = right.to_left_pose(pose[None])[0]  # its own mirror map
        tl, _ = left.transmission(pose, left.closed_configuration(pose))
        tr, _ = right.transmission(mirrored, right.closed_configuration(mirrored))
        assert tr.keys() == tl.keys()
        for name in tl:
            assert tr[name] == pytest.approx(tl[name], abs=1e-12), name


def test_the_pitch_motor_torque_is_the_joint_torque_over_the_reducer():
    from ski_pin.machines.ski.sizing import actuator_report

    leg = Leg("left")
    turn = carving(500.0)
    res = leg.inverse_dynamics(turn, load=carving_skier(turn))
    pitch = actuator_report(res, leg=leg).actuators[4]
    peak_torque = np.abs(res.actuator_forces[:, 4]).max()
    peak_rate = np.abs(res.state.actuator_velocities[:, 4]).max()
    ratio = leg.params.pitch_gear_ratio
    assert peak_torque > 1.0 and peak_rate > 0.01  # a motion that loads the pitch
    assert pitch.motor_torque_peak == pytest.approx(peak_torque / ratio, rel=1e-12)
    assert pitch.motor_speed_peak == pytest.approx(peak_rate * ratio, rel=1e-12)
    # Power is conserved through the reducer (an ideal one).
    assert pitch.motor_torque_peak * pitch.motor_speed_peak == pytest.approx(
        peak_torque * peak_rate, rel=1e-12
    )


@pytest.mark.parametrize("delay_samples", [1, 3, 7])
def test_the_fidelity_lag_is_the_delay_to_the_sample(delay_samples):
    from ski_pin.cueing.fidelity import fidelity

    dt = 0.01
    t = np.arange(0, 20, dt)
    rng = np.random.default_rng(0)
    # Broadband and stationary: 30 sinusoids, 0.2-5 Hz, random phases.
    f = rng.uniform(0.2, 5.0, (30, 6))
    ph = rng.uniform(0, 2 * np.pi, (30, 6))
    ref = np.sin(2 * np.pi * f[None] * t[:, None, None] + ph[None]).sum(axis=1)
    felt = np.sin(
        2 * np.pi * f[None] * (t[:, None, None] - delay_samples * dt) + ph[None]
    ).sum(axis=1)
    lag = fidelity(t, ref, felt).phase_lag
    np.testing.assert_allclose(lag, delay_samples * dt, atol=dt / 4)


def test_the_study_peak_force_is_the_largest_linear_actuator_force():
    from ski_pin.machines.ski.parameters import MechanismParameters
    from ski_pin.studies.metrics import Evaluation, _Design, evaluate

    params = MechanismParameters.default()
    ev = Evaluation(metrics=("peak_force_N", "peak_torque_Nm"), duration_s=0.3)
    got = evaluate(params, ev)
    design = _Design(params, ev)
    forces = [
        design.leg(side).inverse_dynamics(traj, load=load).actuator_forces
        for _, side, traj, load in design.motions
    ]
    assert got["peak_force_N"] == pytest.approx(
        max(np.abs(u[:, :4]).max() for u in forces)
    )
    assert got["peak_torque_Nm"] == pytest.approx(
        max(np.abs(u[:, 4:]).max() for u in forces)
    )


def test_tolerance_draws_have_the_standard_deviation_asked_for():
    from ski_pin.studies.samplers import tolerances

    for sigma in (1e-4, 2e-3):
        designs = tolerances(
            {"geometry.rod_length": 0.8, "geometry.rail_height": 0.25},
            sigma,
            4000,
            seed=3,
        )
        keys = ("geometry.rod_length", "geometry.rail_height")
        d = np.array([[x[k] for k in keys] for x in designs])
        std = d.std(axis=0, ddof=1)
        # The sample std of 4000 normal draws is within 5 % of sigma (its own
        # spread is sigma / sqrt(2 n) = 1.1 %).
        np.testing.assert_allclose(std, sigma, rtol=0.05)
        np.testing.assert_allclose(
            d.mean(axis=0), [0.8, 0.25], atol=5 * sigma / np.sqrt(4000)
        )


def test_the_printed_dynamics_peaks_are_the_csv_columns_peaks(tmp_path):
    out = tmp_path / "forces.csv"
    run = subprocess.run(
        [sys.executable, "-m", "ski_pin.cli", "dynamics", "--trajectory", "carving",
         "--load", "skier", "--leg", "left", "--out", str(out)],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    data = np.genfromtxt(out, delimiter=",", names=True)
    names = data.dtype.names
    for col in [n for n in names if n.startswith("left_")][:6]:
        peak = np.abs(data[col]).max()
        actuator = col.split("_")[1].rstrip("Nm")  # left_L1N -> L1 (units stripped)
        m = re.search(rf"\b{actuator} ([-\d.e+]+) N", run.stdout)
        assert m, (actuator, run.stdout)
        assert float(m.group(1)) == pytest.approx(peak, rel=5e-3), (
            actuator,
            run.stdout,
        )
