import math

import numpy as np
import pytest

import problems
from ski_pin.cueing.washout import (
    SimulatedMotion,
    WashoutParameters,
    cue,
    rotational_washout,
    tilt_coordination,
    translational_washout,
)


def test_translational_washout_step_response_closed_form():
    # With zeta = 1 and wb = wn the denominator is (s + w)^3: a step of
    # acceleration a gives x(t) = a t^2 exp(-w t) / 2 (inverse Laplace).
    w, a = 2.0, 0.7
    t = np.linspace(0.0, 10.0, 5001)
    x, v, acc = translational_washout(np.full_like(t, a), t, w, 1.0, w)
    np.testing.assert_allclose(x, a * t**2 * np.exp(-w * t) / 2, atol=1e-6)
    np.testing.assert_allclose(v, a * (t - w * t**2 / 2) * np.exp(-w * t), atol=1e-5)
    assert abs(x[-1]) < 1e-6  # a sustained acceleration washes out to neutral


def test_translational_washout_frequency_response():
    wn, zeta, wb, f = 2.5, 1.0, 1.0, 1.5
    om = 2 * math.pi * f
    t = np.linspace(0.0, 40.0, 40001)
    x, _, _ = translational_washout(np.sin(om * t), t, wn, zeta, wb)
    s = 1j * om
    H = s / ((s + wb) * (s * s + 2 * zeta * wn * s + wn * wn))
    tail = t > 20.0  # past the transient
    assert np.max(np.abs(x[tail])) == pytest.approx(abs(H), rel=1e-3)


def test_rotational_washout_closed_form():
    w = 0.5
    t = np.linspace(0.0, 20.0, 20001)
    angle, rate, _ = rotational_washout(np.ones_like(t), t, w)
    np.testing.assert_allclose(angle, (1 - np.exp(-w * t)) / w, atol=1e-6)
    np.testing.assert_allclose(rate, np.exp(-w * t), atol=1e-6)


def test_tilt_coordination_reaches_atan_within_the_rate_limit():
    a, g = 1.5, 9.81
    t = np.linspace(0.0, 30.0, 3001)
    limit = math.radians(3.0)
    tilt = tilt_coordination(np.full_like(t, a), t, 3.0, 1.0, limit)
    assert tilt[-1] == pytest.approx(math.atan(a / g), rel=1e-6)
    assert np.max(np.abs(np.diff(tilt) / np.diff(t))) <= limit * (1 + 1e-9)


def test_constant_acceleration_washes_out_to_the_neutral_pose():
    leg = problems.leg("left")
    t = np.linspace(0.0, 30.0, 1501)
    f = np.tile([0.0, 0.0, 9.81], (t.size, 1))
    f[:, 0] = 0.5  # a sustained forward acceleration, no rotation
    motion = SimulatedMotion(t, f, np.zeros_like(f))
    res = cue(motion, leg, WashoutParameters(gain_tilt=0.0))
    end = res.trajectory.pose[-1]
    np.testing.assert_allclose(end, [0.0, 0.32, 0.92, 0.0, 0.0, 0.0], atol=1e-4)


def test_cued_ski_runs_never_break_a_stroke():
    leg = problems.leg("left")
    rng = np.random.default_rng(11)
    for _ in range(100):
        motion = SimulatedMotion.ski_run(
            turns=2,
            speed=rng.uniform(6, 20),
            turn_radius=rng.uniform(8, 30),
            edge_angle=math.radians(rng.uniform(10, 60)),
            slope=math.radians(rng.uniform(5, 30)),
            rate_hz=20.0,
        )
        res = cue(motion, leg)
        assert 0 < res.scale <= 1
        leg.inverse_kinematics(res.trajectory.pose)  # raises if any stroke is left


def test_simulated_motion_validates_its_input():
    t = np.arange(3.0)
    z = np.zeros((3, 3))
    with pytest.raises(ValueError, match="strictly increasing"):
        SimulatedMotion(np.array([0.0, 1.0, 1.0]), z, z)
    bad = z.copy()
    bad[1, 0] = np.nan
    with pytest.raises(ValueError, match="specific_force is not finite at sample 1"):
        SimulatedMotion(t, bad, z)


def test_fidelity_metrics_on_a_hand_computed_case():
    from ski_pin.cueing.fidelity import fidelity

    t = np.arange(0.0, 10.0, 0.01)
    ref = np.zeros((t.size, 6))
    ref[:, 1] = np.sin(2 * np.pi * 0.5 * t)
    felt = np.zeros_like(ref)
    felt[:, 1] = np.sin(2 * np.pi * 0.5 * (t - 0.2))  # 0.2 s late
    fid = fidelity(t, ref, felt)
    assert fid.phase_lag[1] == pytest.approx(0.2, abs=0.011)
    assert fid.dominant_frequency[1] == pytest.approx(0.5, abs=0.05)
    assert fid.phase_deg[1] == pytest.approx(36.0, abs=3.0)  # 0.2 s at 0.5 Hz
    # After each of the 10 sign changes of the reference (t = 0, 1, ..., 9 s)
    # the felt signal keeps the old sign for 0.2 s, above the 0.1 threshold for
    # 0.2 - asin(0.1)/pi of it. Each run is quantised to the 0.01 s step, so
    # the total is good to 10 x 0.01 s.
    thr_t = np.arcsin(0.1) / np.pi
    assert fid.false_cue_count[1] == 10
    assert fid.false_cue_duration[1] == pytest.approx(10 * (0.2 - thr_t), abs=0.1)
    # error = 2 sin(pi f d) cos(...): amplitude 2 sin(0.1 pi), RMS over whole periods
    rms_expected = math.sqrt(2) * abs(math.sin(np.pi * 0.5 * 0.2))
    assert fid.rms_error[1] == pytest.approx(rms_expected, rel=0.01)
    expected_corr = math.cos(2 * np.pi * 0.5 * 0.2)
    assert fid.correlation[1] == pytest.approx(expected_corr, rel=0.01)


def test_a_cue_where_the_input_has_none_and_a_jolt_are_reported():
    from ski_pin.cueing.fidelity import fidelity

    t = np.arange(0.0, 10.0, 0.01)
    ref = np.zeros((t.size, 6))
    felt = np.zeros_like(ref)
    # fx: no input, but 0.5 m/s^2 felt between 2 s and 5 s (3 s of a spurious
    # cue above the 0.1 m/s^2 threshold); its correlation is undefined.
    felt[(t >= 2.0) & (t < 5.0), 0] = 0.5
    # wy: a smooth ramp with one step of 0.1 rad/s at t = 7 s (a jolt).
    felt[:, 4] = 0.001 * t + 0.1 * (t >= 7.0)
    fid = fidelity(t, ref, felt)
    assert fid.spurious_duration[0] == pytest.approx(3.0, abs=0.011)
    assert np.isnan(fid.correlation[0])
    assert fid.peak_felt[0] == 0.5
    assert ("wy", pytest.approx(7.0, abs=0.011)) in fid.jumps
    assert ("fx", pytest.approx(2.0, abs=0.011)) in fid.jumps  # its onset too
    table = fid.table()
    assert "fx [m/s^2]" in table and "wz [rad/s]" in table and "n/a" in table
    assert "jumps felt: fx at 2.00 s" in table


def test_felt_motion_of_a_tilted_plate_is_gravity():
    from ski_pin import Trajectory
    from ski_pin.cueing.fidelity import felt_motion

    t = np.arange(5.0)
    pose = np.tile([0.0, 0.32, 0.92, 0.1, 0.0, 0.0], (5, 1))
    z = np.zeros_like(pose)
    f, w = felt_motion(Trajectory(t, pose, z, z))
    np.testing.assert_allclose(f[0], [0.0, 9.81 * math.sin(0.1), 9.81 * math.cos(0.1)])
    np.testing.assert_allclose(w, 0.0)


def test_simulated_motion_from_csv(tmp_path):
    from ski_pin import TrajectoryFormatError

    f = tmp_path / "m.csv"
    f.write_text(
        "t,fx,fy,fz,wx,wy,wz\n0,0,0,9.81,0,0,0\n0.1,0,1,9.81,0,0,0\n"
        "0.2,0,1,9.81,0,0,0\n0.3,0,x,9.81,0,0,0\n"
    )
    with pytest.raises(TrajectoryFormatError, match="line 5") as err:
        SimulatedMotion.from_csv(f)
    assert err.value.column == "fy"
    f.write_text(
        "t,fx,fy,fz,wx,wy,wz\n"
        + "".join(f"{0.1 * i},0,1,9.81,0,0,0\n" for i in range(5))
    )
    motion = SimulatedMotion.from_csv(f)
    np.testing.assert_allclose(motion.time, 0.1 * np.arange(5))
    np.testing.assert_array_equal(motion.specific_force, np.tile([0, 1, 9.81], (5, 1)))
    np.testing.assert_array_equal(motion.angular_velocity, np.zeros((5, 3)))


def test_cli_cue_writes_platform_csv_plot_and_replay(tmp_path):
    import subprocess
    import sys

    out = tmp_path / "platform.csv"
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "ski_pin.cli",
            "cue",
            "--out",
            str(out),
            "--replay",
            str(tmp_path / "cue.html"),
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    assert "channel" in run.stdout and "gains scaled by" in run.stdout
    header = out.read_text().splitlines()[0].split(",")
    assert header[0] == "t[s]" and "right_gamma[rad]" in header
    assert (tmp_path / "platform.png").exists() and (tmp_path / "cue.html").exists()
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    problems.leg("left").inverse_kinematics(data[:, 1:7])  # inside every stroke
    problems.leg("right").inverse_kinematics(data[:, 7:13])


def test_cue_respects_actuator_ratings():
    from ski_pin import Leg
    from ski_pin.machines.ski.parameters import Rating

    leg0 = problems.leg("left")
    motion = SimulatedMotion.ski_run(turns=2, rate_hz=20.0)
    free = cue(motion, leg0)
    v_free = np.abs(
        leg0.kinematic_state(free.trajectory).actuator_velocities[:, 3]
    ).max()
    ratings = tuple(
        Rating(n, 1e6, 0.5 * v_free if n == "L4" else 1e3, 1e6)
        for n in leg0.actuator_names
    )
    leg = Leg("left", leg0.params.replace(ratings=ratings))
    res = cue(motion, leg)
    assert res.scale < free.scale
    v = np.abs(leg.kinematic_state(res.trajectory).actuator_velocities[:, 3]).max()
    assert v <= 0.5 * v_free * (1 + 1e-9)


@pytest.mark.parametrize(
    "axis, force",
    [(0, -1.0), (0, 1.0), (1, 1.0), (1, -1.0)],
    ids=["braking", "accelerating", "left", "right"],
)
def test_a_sustained_specific_force_is_felt_with_its_sign_through_tilt(axis, force):
    # A sustained longitudinal (braking or accelerating) or lateral specific
    # force: the translational channel washes out, and tilt coordination
    # renders it with gravity. The plate must settle at the tilt
    # atan(gain f / g) and the felt specific force must have the input's
    # sign (a braking cue felt as acceleration would be a false cue).
    from ski_pin.cueing.fidelity import felt_motion
    from ski_pin.cueing.washout import SimulatedMotion, WashoutParameters, cue

    g = 9.81
    t = np.arange(0.0, 40.0 + 1e-9, 0.02)
    f = np.tile([0.0, 0.0, g], (t.size, 1))
    f[:, axis] = force * (t > 1.0)
    motion = SimulatedMotion(t, f, np.zeros_like(f))
    params = WashoutParameters()
    res = cue(motion, problems.leg("left"), params)
    assert res.scale == 1.0  # feasible at full gain: no scaling hides a sign
    pose = res.trajectory.pose[-1]
    gain = params.gain_tilt
    expected = math.atan(gain * force / g)
    if axis == 0:  # pitch: a forward (positive) force tilts the plate nose up
        tilt = -pose[4]
    else:  # roll about x: a leftward force
        tilt = pose[3]
    assert tilt == pytest.approx(expected, rel=1e-3)
    felt, _ = felt_motion(res.trajectory)
    assert np.sign(felt[-1, axis]) == np.sign(force)
    assert felt[-1, axis] == pytest.approx(g * math.sin(expected), rel=1e-3)
