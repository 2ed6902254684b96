import subprocess
import sys
import warnings
from dataclasses import replace

import numpy as np
import pytest

import problems
from ski_pin import Leg, SkiPinError, Trajectory
from ski_pin.engine.structure import conditioning
from ski_pin.engine.trajectory import time_scaled
from ski_pin.machines.ski.motions import carving
from ski_pin.machines.ski.parameters import Rating, Stroke
from ski_pin.machines.ski.sizing import actuator_report
from ski_pin.machines.ski.workspace import workspace_map


def test_regular_pose_and_transmission_angles():
    c = conditioning(problems.leg("left"), [0, 0.32, 0.92, 0, 0, 0])
    assert c.status == "regular"
    # Independent: rods reach w = sqrt(0.8^2 - 0.55^2) horizontally.
    angles = c.transmission_angles
    assert set(angles) == {"front_rod_tilt", "rear_rod_tilt", "cylinder_arm_angle"}
    tilt = np.arcsin(np.sqrt(0.8**2 - 0.55**2) / 0.8)
    assert angles["front_rod_tilt"] == pytest.approx(tilt, rel=1e-12)
    assert angles["rear_rod_tilt"] == pytest.approx(tilt, rel=1e-12)
    # vertical cylinder, level arm
    assert angles["cylinder_arm_angle"] == pytest.approx(np.pi / 2)
    assert 1 < c.condition_number < 100
    np.testing.assert_allclose(c.stroke_margin[3], 0.32)  # L4 = 0.32 in [0, 5]


def test_rod_near_vertical_is_flagged():
    p = problems.leg("left").params
    leg = Leg(
        "left",
        p.replace(
            strokes=replace(p.strokes, L1=Stroke(0.1, 1.2), L3=Stroke(-1.2, -0.1))
        ),
    )
    tilt = np.radians(2.0)
    z = 0.25 + 0.8 * np.cos(tilt) + 0.12  # P at rod reach, plate h above
    c = conditioning(leg, [0.0, 0.32, z, 0, 0, 0])
    assert c.status == "near_singular"
    assert "rod" in c.reason or "condition" in c.reason
    regular = conditioning(leg, [0.0, 0.32, 0.92, 0, 0, 0])
    assert c.condition_number > 3 * regular.condition_number


def test_unreachable_pose_names_the_chain():
    c = conditioning(problems.leg("left"), [0, 0.32, 1.3, 0, 0, 0])
    assert c.status == "unreachable" and "front PRU rod" in c.reason


def test_workspace_map_marks_reachability_and_limits():
    leg = problems.leg("left")
    wm = workspace_map(
        leg, {"x": np.linspace(-0.5, 0.5, 11), "z": np.linspace(0.5, 1.3, 9)}
    )
    assert wm.reachable.shape == (11, 9)
    assert wm.reachable[5, 5] and not wm.reachable[5, -1]  # centre yes, z = 1.3 no
    assert wm.limiting[5, -1] == "front PRU rod"
    assert np.isnan(wm.peak_force[5, -1]) and np.isfinite(wm.peak_force[5, 5])
    # Against a direct static solve at one cell.
    from ski_pin import Load

    pose = wm.poses()[5, 5]
    u = leg.inverse_dynamics(pose, load=Load([0, 0, -392.4])).actuator_forces[0]
    assert wm.peak_force[5, 5] == pytest.approx(np.abs(u[:4]).max(), rel=1e-12)


def test_sizing_matches_hand_computation_for_constant_acceleration():
    # The whole leg rides the carriage along y with constant acceleration a:
    # u_L4 = m_leg a, v_end = a T, positive work = m v_end^2 / 2 (no gravity
    # work along y, no friction).
    leg = problems.leg("left")
    a, T = 0.5, 2.0
    t = np.linspace(0.0, T, 401)
    pose = np.tile([0.0, 0.32, 0.92, 0.0, 0.0, 0.0], (t.size, 1))
    pose[:, 1] += 0.5 * a * t**2
    twist = np.zeros_like(pose)
    twist[:, 1] = a * t
    accel = np.zeros_like(pose)
    accel[:, 1] = a
    traj = Trajectory(t, pose, twist, accel)
    rep = actuator_report(leg.inverse_dynamics(traj))
    m = leg.params.total_mass
    l4 = rep.actuators[3]
    assert l4.peak_force == pytest.approx(m * a, rel=1e-9)
    assert l4.rms_force == pytest.approx(m * a, rel=1e-9)
    assert l4.peak_speed == pytest.approx(a * T, rel=1e-12)
    assert l4.peak_power == pytest.approx(m * a * a * T, rel=1e-9)
    assert l4.positive_work == pytest.approx(
        0.5 * m * (a * T) ** 2, rel=1e-4
    )  # trapezoid
    pitch = rep.actuators[4]
    assert pitch.motor_torque_peak == pytest.approx(pitch.peak_force / 500.0)


def test_bisection_finds_the_time_scale_where_a_limit_is_active():
    leg = problems.leg("left")
    traj = carving(100.0)
    res = leg.inverse_dynamics(traj)
    peak_steer_speed = np.abs(res.state.actuator_velocities[:, 5]).max()
    # Generous ratings everywhere except the steer speed: speeds scale as 1/s,
    # so the limit is active exactly at s* = peak / rated.
    rated = 0.8 * peak_steer_speed
    limits = tuple(
        Rating(n, 1e6, rated if n == "steer" else 1e3, 1e6) for n in leg.actuator_names
    )
    rep = actuator_report(res, limits, leg=leg, trajectory=traj)
    assert rep.active_limit == "steer speed"
    assert rep.fastest_time_scale == pytest.approx(peak_steer_speed / rated, rel=1e-5)
    scaled = leg.inverse_dynamics(time_scaled(traj, rep.fastest_time_scale))
    assert np.abs(scaled.state.actuator_velocities[:, 5]).max() == pytest.approx(
        rated, rel=1e-5
    )


@pytest.mark.slow
def test_robustness_sweep_over_the_stroke_box():
    # 10,000 poses drawn by sampling the actuators uniformly in their strokes
    # (seeded) and keeping those that assemble (FK succeeds).
    leg = problems.leg("left")
    rng = np.random.default_rng(2026)
    lo, hi = leg.params.strokes.lower, leg.params.strokes.upper
    poses, flagged = [], 0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        while len(poses) < 10_000:
            act = lo + (hi - lo) * rng.random(6)
            try:
                pose = leg.forward_kinematics(act)
            except SkiPinError:
                continue  # no assembly for these actuator values: refused, not garbage
            back = leg.inverse_kinematics(pose)
            assert np.max(np.abs(back - act)) < 1e-9
            poses.append(pose)
        poses = np.array(poses)
        q = leg.closed_configuration(poses)
        worst = max(np.max(np.abs(leg.closure_residual(qi))) for qi in q[::10])
        assert worst < 1e-10
        res = leg.inverse_dynamics(poses)
        assert np.all(np.isfinite(res.actuator_forces))
        # Relative to the sample's force scale (actuator forces and multipliers,
        # 150 N to 16 kN here): a backward-stable LU leaves a residual of
        # about eps * cond * scale, so an absolute bound fails by the last bits
        # on another machine (1.40e-8 N once, against 1e-8). Measured worst:
        # 1.4e-11 of the scale (6.7e-9 N at a 480 N sample); bound 1e-10.
        scale = np.abs(res.actuator_forces).max(1) + np.abs(res.multipliers).max(1)
        assert np.max(res.equation_residual / scale) < 1e-10
        for pose in poses[::100]:
            c = conditioning(leg, pose)
            assert c.status in ("regular", "near_singular")
            flagged += c.status == "near_singular"
            assert np.isfinite(c.condition_number)
    assert flagged < 100


def test_cli_workspace_and_size(tmp_path):
    out = tmp_path / "map.png"
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "ski_pin.cli",
            "workspace",
            "--axes",
            "x,z",
            "--fix",
            "alpha=0.2",
            "--points",
            "9",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    assert (
        out.exists() and (tmp_path / "map.csv").exists() and "reachable" in run.stdout
    )
    header = (tmp_path / "map.csv").read_text().splitlines()[0]
    assert header.endswith("reachable,condition_number,peak_force[N],limiting")
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "ski_pin.cli",
            "size",
            "--trajectory",
            "carving",
            "--rate",
            "100",
            "--load",
            "skier",
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    assert "pitch motor side" in run.stdout and "L4" in run.stdout
