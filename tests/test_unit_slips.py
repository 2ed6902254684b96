"""Likely unit slips get an error that names the unit to use."""

import subprocess
import sys

import numpy as np
import pytest

from ski_pin import Leg, MechanismParameters, carving
from ski_pin.engine.trajectory import Trajectory
from ski_pin.exceptions import (
    ParameterError,
    StrokeLimitError,
    TrajectoryFormatError,
    UnreachablePoseError,
)
from ski_pin.machines.ski.parameter_file import to_toml


@pytest.mark.parametrize(
    "old, new, match",
    [
        ("youngs_modulus = 210000000000.0", "youngs_modulus = 210.0", "210 GPa"),
        ("gravity = 9.81", "gravity = 9810.0", "mm/s"),
        ("density = 7850.0", "density = 7.85", "7850"),
    ],
)
def test_a_parameter_in_the_wrong_unit_names_the_right_one(tmp_path, old, new, match):
    text = to_toml(MechanismParameters.default())
    assert old in text
    path = tmp_path / "p.toml"
    path.write_text(text.replace(old, new))
    with pytest.raises(ParameterError, match=match):
        MechanismParameters.from_toml(path)


def test_a_trajectory_in_millimetres_or_degrees_says_so(tmp_path):
    traj = carving(100.0)
    mm = Trajectory(
        traj.time,
        traj.pose * np.array([1e3, 1e3, 1e3, 1, 1, 1]),
        traj.twist,
        traj.accel,
    )
    with pytest.raises(UnreachablePoseError, match="millimetres"):
        Leg("left").inverse_kinematics(mm.pose)
    deg = traj.pose * np.array([1, 1, 1, 180 / np.pi, 180 / np.pi, 180 / np.pi])
    with pytest.raises(StrokeLimitError, match="degrees"):
        Leg("left").inverse_kinematics(deg)
    # A header with the unit is refused with the conversion.
    path = tmp_path / "t.csv"
    path.write_text("t,x[mm],y,z,alpha,beta,gamma\n0,0,0.32,0.92,0,0,0\n")
    with pytest.raises(TrajectoryFormatError, match=r"x\[m\] \(multiply by 0.001\)"):
        Trajectory.from_csv(path)
    # ...and the SI header that ski-pin writes is read back.
    path.write_text(
        "t[s],x[m],y[m],z[m],alpha[rad],beta[rad],gamma[rad]\n"
        + "\n".join(f"{0.1 * k},0,0.32,0.92,0,0,0" for k in range(5))
    )
    assert len(Trajectory.from_csv(path)) == 5


def test_workspace_fix_takes_degrees_only_when_said(tmp_path):
    run = subprocess.run(
        [sys.executable, "-m", "ski_pin.cli", "workspace", "--axes", "x,z", "--fix",
         "alpha=20", "--out", str(tmp_path / "m.png")],
        capture_output=True, text=True,
    )  # fmt: skip
    assert run.returncode == 2 and "alpha=20deg" in run.stderr


def test_every_bad_key_of_a_file_is_reported_at_once(tmp_path):
    text = to_toml(MechanismParameters.default())
    text = text.replace("youngs_modulus = 210000000000.0", "youngs_modulus = 210.0")
    text = text.replace("rod_length = 0.8", "rod_lenght = 0.8")
    text = text.replace("gravity = 9.81", "gravity = 9810.0")
    path = tmp_path / "p.toml"
    path.write_text(text)
    with pytest.raises(ParameterError) as exc:
        MechanismParameters.from_toml(path)
    msg = str(exc.value)
    assert "3 problems" in msg
    assert "rod_lenght" in msg and "youngs_modulus" in msg and "gravity" in msg
