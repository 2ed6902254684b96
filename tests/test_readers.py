"""Property-based tests of the file readers: malformed input, typed errors.

Whatever bytes a user's CSV or TOML file holds, reading it either gives a
valid object with finite values or raises one of the package's errors; never
another exception, never NaN.
"""

import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ski_pin import MechanismParameters, SkiPinError, Trajectory
from ski_pin.cueing.washout import SimulatedMotion

SETTINGS = settings(
    max_examples=200,
    derandomize=True,  # the same examples in every CI run
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)

cells = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-10, 10).map(str),
    st.sampled_from(["", " ", "x", "1e", "nan", "inf", "-", "1,2", '"3"', "0x10"]),
)


def _rows(n_cols):
    return st.lists(st.lists(cells, min_size=0, max_size=n_cols + 1), max_size=8)


def _csv(header, rows):
    return "\n".join([header] + [",".join(r) for r in rows]) + "\n"


@SETTINGS
@given(
    header=st.sampled_from(
        ["t,x,y,z,alpha,beta,gamma", "t,x,y,z,alpha,beta", "time,x,y,z,a,b,c", ""]
    ),
    rows=_rows(7),
)
def test_any_trajectory_csv_reads_or_raises_a_package_error(tmp_path, header, rows):
    f = tmp_path / "t.csv"
    f.write_text(_csv(header, rows))
    try:
        traj = Trajectory.from_csv(f)
    except SkiPinError:
        return
    for a in (traj.time, traj.pose, traj.twist, traj.accel):
        assert np.all(np.isfinite(a))
    assert np.all(np.diff(traj.time) > 0)


@SETTINGS
@given(rows=_rows(7))
def test_any_simulated_motion_csv_reads_or_raises_a_package_error(tmp_path, rows):
    f = tmp_path / "m.csv"
    f.write_text(_csv("t,fx,fy,fz,wx,wy,wz", rows))
    try:
        motion = SimulatedMotion.from_csv(f)
    except SkiPinError:
        return
    assert np.all(np.isfinite(motion.specific_force))
    assert np.all(np.isfinite(motion.angular_velocity))


DEFAULT = (
    __import__("importlib.resources", fromlist=["files"])
    .files("ski_pin.machines.ski")
    .joinpath("data/default.toml")
    .read_text()
)
# Every "key = value" line of the default file, by position.
LINES = DEFAULT.splitlines()
VALUE_LINES = [i for i, ln in enumerate(LINES) if "=" in ln and not ln.startswith("#")]

values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(
        lambda x: "nan" if math.isnan(x) else ("inf" if math.isinf(x) else repr(x))
    ),
    st.integers(-(10**6), 10**6).map(str),
    st.sampled_from(['"box"', '"sphere"', "[1, 2]", "[]", "true", '"0.8"', "{}", ""]),
)


@SETTINGS
@given(edits=st.lists(st.tuples(st.sampled_from(VALUE_LINES), values), max_size=4))
def test_any_edited_parameter_file_reads_or_raises_a_package_error(edits):
    lines = list(LINES)
    for i, value in edits:
        key = lines[i].split("=", 1)[0]
        lines[i] = f"{key}= {value}"
    text = "\n".join(lines) + "\n"
    try:
        p = MechanismParameters.from_toml_string(text)
    except SkiPinError:
        return
    for b in p.bodies:
        assert b.mass > 0 and np.all(np.isfinite(b.inertia()))
    assert math.isfinite(p.gravity)
