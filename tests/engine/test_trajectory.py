import math
import subprocess
import sys

import numpy as np
import pytest

import problems
from ski_pin import TrajectoryFormatError
from ski_pin.engine.trajectory import Trajectory
from ski_pin.machines.ski.motions import carving, for_right_leg, paper

DEG = math.pi / 180


def test_paper_matches_eq_27_at_known_instants():
    tr = paper()
    assert len(tr) == 20001 and tr.duration == pytest.approx(200.0)
    i = int(np.argmin(np.abs(tr.time - 50.0)))  # pi tau / 100 = pi / 2
    np.testing.assert_allclose(
        tr.pose[i],
        [
            0.175,
            0.52,
            0.92 + 0.07 * math.sin(math.pi * 50 / 60),
            0.0,
            10.4 * DEG,
            13.0 * DEG,
        ],
        atol=1e-15,
    )
    fast = paper(time_scale=0.01, rate_hz=1000.0)
    assert fast.duration == pytest.approx(2.0) and len(fast) == 2001


@pytest.mark.parametrize(
    "traj",
    [
        paper(0.01, 1000.0),
        carving(1000.0),
        paper(0.01, 1000.0, side="right"),
    ],
)
def test_analytic_derivatives_match_finite_differences(traj):
    h = traj.time[1] - traj.time[0]
    fd1 = (traj.pose[2:] - traj.pose[:-2]) / (2 * h)
    fd2 = (traj.pose[2:] - 2 * traj.pose[1:-1] + traj.pose[:-2]) / h**2
    # Central differences: error ~ (omega h)^2 / 6 ~ 1e-5 relative at 1 kHz.
    scale1 = np.abs(traj.twist).max(axis=0) + 1e-12
    scale2 = np.abs(traj.accel).max(axis=0) + 1e-12
    assert np.max(np.abs(fd1 - traj.twist[1:-1]) / scale1) < 1e-4
    assert np.max(np.abs(fd2 - traj.accel[1:-1]) / scale2) < 1e-4


def test_right_leg_schedules():
    left = paper(0.01, 1000.0)
    right = paper(0.01, 1000.0, side="right")
    # Half a period (1 s) behind, mirrored.
    mirror = np.array([1, -1, 1, -1, 1, -1])
    np.testing.assert_allclose(right.pose[1500], left.pose[500] * mirror, atol=1e-14)
    np.testing.assert_allclose(
        for_right_leg(left, delay=1.0).pose[1500], right.pose[1500], atol=1e-12
    )
    # Carving: in phase, both skis moving, edged and steered the same way in
    # the world; only the rest position is mirrored.
    carv_l, carv_r = carving(), carving(side="right")
    np.testing.assert_allclose(carv_r.pose[:, 1], carv_l.pose[:, 1] - 0.64, atol=1e-15)
    np.testing.assert_array_equal(
        carv_r.pose[:, [0, 2, 3, 4, 5]], carv_l.pose[:, [0, 2, 3, 4, 5]]
    )
    np.testing.assert_array_equal(carv_r.twist, carv_l.twist)


def test_csv_round_trip_and_spline_derivatives(tmp_path):
    tr = carving(rate_hz=400.0)
    path = tr.to_csv(tmp_path / "carving.csv")
    with pytest.raises(FileExistsError):
        tr.to_csv(path)
    back = Trajectory.from_csv(path)
    np.testing.assert_array_equal(back.pose, tr.pose)
    # Interpolating cubic spline: O(h^3) on rates, O(h^2) on accelerations
    # (h = 2.5 ms, omega = 5 rad/s), away from the not-a-knot ends.
    inner = slice(20, -20)
    assert np.max(np.abs(back.twist - tr.twist)[inner]) < 1e-6
    assert np.max(np.abs(back.accel - tr.accel)[inner]) < 1e-3


@pytest.mark.parametrize(
    "body,line,column,msg",
    [
        (
            "t,x,y,z,alpha,beta,gamma\n0,0,0.3,0.9,0,0,0\n0.1,0,0.3,abc,0,0,0\n",
            3,
            "z",
            "not a number",
        ),
        (
            "t,x,y,z,alpha,beta,gamma\n0,0,0.3,0.9,0,0,0\n0,0,0.3,0.9,0,0,0\n",
            3,
            "t",
            "not after",
        ),
        ("t,x,y,z,alpha,beta\n0,0,0.3,0.9,0,0\n", 1, None, "header"),
        ("t,x,y,z,alpha,beta,gamma\n0,0,0.3,0.9,0,0\n", 2, None, "expected 7 fields"),
        ("t,x,y,z,alpha,beta,gamma\n0,0,0.3,nan,0,0,0\n", 2, "z", "not finite"),
    ],
)
def test_malformed_csv_names_file_line_and_column(tmp_path, body, line, column, msg):
    f = tmp_path / "bad.csv"
    f.write_text(body)
    with pytest.raises(TrajectoryFormatError, match=msg) as err:
        Trajectory.from_csv(f)
    assert (err.value.line, err.value.column) == (line, column)
    assert str(f) in str(err.value)


def test_trajectory_validates_shapes_and_finiteness():
    t = np.arange(3.0)
    z = np.zeros((3, 6))
    with pytest.raises(ValueError, match="shape"):
        Trajectory(t, z[:2], z, z)
    bad = z.copy()
    bad[1, 2] = np.inf
    with pytest.raises(ValueError, match="pose is not finite at sample 1"):
        Trajectory(t, bad, z, z)
    with pytest.raises(ValueError, match="strictly increasing"):
        Trajectory(np.array([0.0, 1.0, 1.0]), z, z, z)


def test_cli_ik_writes_both_legs(tmp_path):
    out = tmp_path / "ik.csv"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "ski_pin.cli",
            "ik",
            "--trajectory",
            "paper",
            "--time-scale",
            "0.01",
            "--rate",
            "1000",
            "--leg",
            "both",
            "--out",
            str(out),
        ],
        check=True,
        capture_output=True,
    )
    header = out.read_text().splitlines()[0].split(",")
    assert (
        header[:2] == ["t[s]", "left_L1[m]"]
        and header[-1] == "right_steer[rad]"
        and len(header) == 13
    )
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    ref = problems.leg("right").inverse_kinematics(
        paper(0.01, 1000.0, side="right").pose
    )
    np.testing.assert_allclose(data[:, 7:], ref, rtol=1e-11, atol=1e-12)


def test_cli_ik_reports_stroke_errors(tmp_path):
    f = tmp_path / "lit.csv"
    paper(literal_pitch=True, rate_hz=1.0).to_csv(f)
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "ski_pin.cli",
            "ik",
            "--trajectory",
            str(f),
            "--out",
            str(tmp_path / "o.csv"),
        ],
        capture_output=True,
        text=True,
    )
    assert run.returncode == 2
    assert "actuator pitch leaves its stroke at sample 0" in run.stderr


def test_time_scaling_the_slow_paper_motion_gives_the_fast_one():
    # paper(s) is the same path with tau = t / s: scaling paper(1) by 0.01 in
    # time must give paper(0.01) in pose, twist (x 1/s) and accel (x 1/s^2).
    from ski_pin.engine.trajectory import time_scaled

    slow = paper(1.0, 100.0)
    fast = paper(0.01, 10_000.0)
    scaled = time_scaled(slow, 0.01)
    np.testing.assert_allclose(scaled.time, fast.time, atol=1e-12)
    np.testing.assert_allclose(scaled.pose, fast.pose, atol=1e-12)
    np.testing.assert_allclose(scaled.twist, fast.twist, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(scaled.accel, fast.accel, rtol=1e-9, atol=1e-9)
    with pytest.raises(ValueError, match="time scale"):
        time_scaled(slow, 0.0)
