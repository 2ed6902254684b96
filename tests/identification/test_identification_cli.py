"""``ski-pin identify`` and ``calibrate``: every number they print, recomputed."""

import re

import numpy as np
import pytest

from ski_pin import Leg
from ski_pin.cli import main
from ski_pin.identification import Measurements, calibrate, excitation, identify
from ski_pin.machines.ski.workspace import random_reachable_poses
from ski_pin.validation.plants import plant_forces


def test_identify_prints_what_the_identification_holds(tmp_path, capsys):
    leg = Leg("left")
    traj = excitation(leg, duration=5.0, evaluations=0, seed=2)
    noisy, _ = plant_forces(traj)
    m = Measurements.from_arrays(traj.time, traj.pose, noisy, leg.actuator_names)
    path = m.to_csv(tmp_path / "measured.csv")
    out = tmp_path / "id"
    assert main(["identify", str(path), "--out", str(out)]) == 0
    text = capsys.readouterr().out
    # The same file through the API (the command's defaults: friction, WLS,
    # the physical fit, the default pose smoothing).
    back = Measurements.from_csv(path, leg.actuator_names)
    idf = identify(leg, back)
    n = re.search(
        r"identified (\d+) base parameters \(condition number ([\d.e+]+)\)", text
    )
    assert int(n.group(1)) == len(idf.beta)
    # Printed to 3 significant digits: equal to half a unit of the third.
    assert float(n.group(2)) == pytest.approx(idf.condition_number, rel=5e-3)
    worst = np.max(idf.fit_residual / np.sqrt(np.mean(back.forces**2, axis=0)))
    share = float(re.search(r"at most ([\d.e+-]+) %", text).group(1))
    assert share == pytest.approx(100 * worst, rel=5e-3)
    md = (out / "identification.md").read_text()
    for k, a in enumerate(idf.actuators):
        assert f"| {a} | " in md and f"{idf.fit_residual[k]:.4g}" in md


def test_calibrate_prints_what_the_calibration_holds(tmp_path, capsys):
    leg = Leg("left")
    poses = random_reachable_poses(leg, 60, np.random.default_rng(4))
    act = leg.inverse_kinematics(poses)
    act[:, :4] += 5e-6 * np.random.default_rng(5).standard_normal((60, 4))
    path = tmp_path / "cal.csv"
    header = "x[m],y[m],z[m],alpha[rad],beta[rad],gamma[rad]," + ",".join(
        leg.actuator_names
    )
    np.savetxt(path, np.hstack([poses, act]), delimiter=",", header=header, comments="")
    assert main(["calibrate", str(path), "--out", str(tmp_path / "c")]) == 0
    text = capsys.readouterr().out
    cal = calibrate(leg, poses, act)
    m = re.search(r"rank (\d+), RMS residual ([\d.e+-]+) um", text)
    assert int(m.group(1)) == cal.rank
    assert float(m.group(2)) == pytest.approx(1e6 * cal.rms_residual_m, rel=5e-3)
