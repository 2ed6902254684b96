"""The real-time API's argument handling, on both routes, against the dataclass API.

Every accepted layout of pose, twist, accel and load must give the forces of
``Leg.inverse_dynamics`` for the same sample; every other layout must raise
:class:`InputError`, never reshape silently (a ``(2, 2, 3)`` load read as
``(2, 6)`` rows once gave a pitch moment of 310 N m instead of 1.9).
"""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import problems
from ski_pin.engine import backend
from ski_pin.engine.dynamics import FULL
from ski_pin.engine.realtime import NumpyRealTime
from ski_pin.engine.trajectory import Load
from ski_pin.exceptions import InputError

POSES = np.array(
    [[0.0, 0.32, 0.92, 0.0, 0.05, 0.1], [0.03, -0.35, 0.9, -0.1, 0.02, -0.2]]
)
TWISTS = np.array([[0.1, -0.2, 0.05, 0.3, -0.1, 0.2], [-0.1, 0.1, 0.0, -0.2, 0.1, 0.4]])
ACCELS = np.array([[1.0, 0.5, -0.3, 2.0, -1.0, 3.0], [-0.5, 0.2, 0.4, -1.0, 0.5, -2.0]])
FORCES = np.array([[10.0, 20.0, -500.0], [5.0, -10.0, -400.0]])  # [N]
MOMENTS = np.array([[1.0, 2.0, 3.0], [-1.0, 2.0, -3.0]])  # [N m]


def _group(route: str, both: bool):
    machine = problems.machine()
    legs = machine.legs if both else [machine.legs[0]]
    if route == "numpy":
        return NumpyRealTime(legs, not both, FULL)
    if not backend.available(warn=False):
        pytest.skip("the compiled kernel is not built")
    from ski_pin.engine.realtime import realtime

    return realtime(legs, squeeze=not both)


@pytest.fixture(params=["compiled", "numpy"])
def route(request):
    return request.param


def _reference(n: int) -> np.ndarray:
    """The dataclass API's forces for the test samples, with the load [N, N m]."""
    legs = problems.machine().legs[:n]
    return np.array(
        [
            leg.inverse_dynamics(
                POSES[i][None],
                TWISTS[i][None],
                ACCELS[i][None],
                load=Load(FORCES[i], MOMENTS[i]),
            ).actuator_forces[0]
            for i, leg in enumerate(legs)
        ]
    )


def _close(u, ref):
    # Both routes solve the same equations to round-off: 1e-9 of the peak.
    return np.abs(np.asarray(u) - ref).max() <= 1e-9 * np.abs(ref).max()


def _strided(a: np.ndarray) -> np.ndarray:
    """A non-contiguous view holding ``a``'s numbers (every other column)."""
    wide = np.zeros(a.shape[:-1] + (2 * a.shape[-1],))
    wide[..., ::2] = a
    return wide[..., ::2]


def _two_leg_loads():
    W = np.hstack([FORCES, MOMENTS])
    return {
        "rows (2, 6)": W,
        "rows as lists": W.tolist(),
        "pair tuple (F, M)": (FORCES, MOMENTS),
        "pair list [F, M]": [FORCES, MOMENTS],
        "pair array (2, 2, 3)": np.stack([FORCES, MOMENTS]),
        "rows, Fortran order": np.asfortranarray(W),
        "rows, a strided view": _strided(W),
        "rows as float32": W.astype(np.float32),
    }


@pytest.mark.parametrize("layout", list(_two_leg_loads()))
def test_every_accepted_load_layout_gives_the_dataclass_forces(route, layout):
    rt = _group(route, both=True)
    load = _two_leg_loads()[layout]
    if layout == "rows as float32":
        ref = _reference(2)  # float32 rounds the load: compare at its precision
        u = rt.inverse_dynamics(POSES, TWISTS, ACCELS, load=load)
        assert np.abs(u - ref).max() < 1e-5 * np.abs(ref).max()
        return
    u = rt.inverse_dynamics(POSES, TWISTS, ACCELS, load=load)
    assert _close(u, _reference(2))
    # set_load(force, moment), then no load argument: the same forces.
    rt.set_load(FORCES, MOMENTS)
    assert _close(rt.inverse_dynamics(POSES, TWISTS, ACCELS), _reference(2))


@pytest.mark.parametrize(
    "load",
    [
        np.hstack([FORCES, MOMENTS]).ravel(),  # (12,): the right count, no layout
        np.hstack([FORCES, MOMENTS]).reshape(3, 4),
        np.hstack([FORCES, MOMENTS]).T,  # (6, 2)
        np.zeros((2, 2, 3, 1)),
        np.zeros((1, 6)),
        (FORCES, MOMENTS, MOMENTS),
        (FORCES[0], MOMENTS[0]),  # one leg's pair for two legs
    ],
    ids=["(12,)", "(3, 4)", "(6, 2)", "(2, 2, 3, 1)",
         "(1, 6)", "triple", "one leg's pair"],
)  # fmt: skip
def test_any_other_load_layout_raises(route, load):
    rt = _group(route, both=True)
    with pytest.raises(InputError, match="load"):
        rt.inverse_dynamics(POSES, TWISTS, ACCELS, load=load)


def test_the_pair_read_the_other_way_is_the_pair(route):
    # np.stack([F, M], axis=1) has shape (2, 2, 3) too, the pair's: it is
    # read as the pair (F, M) = (rows 0, rows 1), the documented layout, so
    # the result is the pair's and the documentation says which axis is which.
    rt = _group(route, both=True)
    swapped = np.stack([FORCES, MOMENTS], axis=1)
    u = rt.inverse_dynamics(POSES, TWISTS, ACCELS, load=swapped).copy()
    F, M = swapped[0], swapped[1]
    rt2 = _group(route, both=True)
    rt2.set_load(F, M)
    assert _close(u, rt2.inverse_dynamics(POSES, TWISTS, ACCELS))


@pytest.mark.parametrize(
    "bad",
    [POSES.ravel(), POSES.T, POSES[:1], np.zeros((2, 5)), np.zeros((2, 6, 1))],
    ids=["(12,)", "(6, 2)", "(1, 6)", "(2, 5)", "(2, 6, 1)"],
)
def test_a_pose_in_any_other_layout_raises(route, bad):
    rt = _group(route, both=True)
    with pytest.raises(InputError, match=r"pose must be \(2, 6\) rows"):
        rt.inverse_dynamics(bad, TWISTS, ACCELS)
    with pytest.raises(InputError, match=r"accel must be \(2, 6\) rows"):
        rt.inverse_dynamics(POSES, TWISTS, bad)


def test_one_chain_takes_six_vectors_and_the_three_vector_pair(route):
    rt = _group(route, both=False)
    ref = _reference(1)[0]
    for load in (
        np.hstack([FORCES[0], MOMENTS[0]]),
        np.hstack([FORCES[0], MOMENTS[0]])[None],
        (FORCES[0], MOMENTS[0]),
        (FORCES[:1], MOMENTS[:1]),
    ):
        u = rt.inverse_dynamics(POSES[0], TWISTS[0], ACCELS[0], load=load)
        assert u.shape == (6,) and _close(u, ref)
    for bad in (np.zeros(3), np.zeros(12), np.zeros((6, 1)), (FORCES, MOMENTS)):
        with pytest.raises(InputError, match="load"):
            rt.inverse_dynamics(POSES[0], TWISTS[0], ACCELS[0], load=bad)
    with pytest.raises(InputError, match="force"):
        rt.set_load(np.zeros(6))


def test_non_finite_and_non_numeric_inputs_raise(route):
    rt = _group(route, both=True)
    bad = POSES.copy()
    bad[1, 3] = np.inf
    with pytest.raises(InputError, match="pose element 9 is inf"):
        rt.inverse_dynamics(bad, TWISTS, ACCELS)
    load = np.hstack([FORCES, MOMENTS])
    load[0, 0] = np.nan
    with pytest.raises(InputError, match="finite"):
        rt.inverse_dynamics(POSES, TWISTS, ACCELS, load=load)
    with pytest.raises(InputError, match="pose"):
        rt.inverse_dynamics([["a"] * 6] * 2, TWISTS, ACCELS)


# A property test: random arrangements of the same numbers, each either
# accepted with the dataclass forces or refused with InputError.
_SHAPES = [(2, 6), (12,), (6, 2), (3, 4), (2, 2, 3), (1, 12), (2, 6, 1)]


@st.composite
def _arrangement(draw, base: np.ndarray):
    """``base``'s numbers in a drawn shape, dtype, memory order and view."""
    # Half the draws the documented layout, so that accepted calls are tried too.
    shape = draw(st.one_of(st.just((2, 6)), st.sampled_from(_SHAPES)))
    a = base.reshape(-1)
    kind = draw(st.sampled_from(["plain", "fortran", "strided", "list", "int"]))
    if kind == "int":
        a = np.round(a * 1000) / 1000  # exact in float64 either way
    arr = a.reshape(shape)
    if kind == "fortran":
        arr = np.asfortranarray(arr)
    elif kind == "strided":
        wide = np.zeros(arr.shape + (2,))
        wide[..., 0] = arr
        arr = wide[..., 0]  # a non-contiguous view of the same numbers
    elif kind == "list":
        return shape, arr.tolist()
    return shape, arr


@settings(
    max_examples=100,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(data=st.data())
def test_property_any_arrangement_is_accepted_right_or_refused(route, data):
    rt = _group(route, both=True)
    (ps, pose), (ts, twist), (as_, accel) = (
        data.draw(_arrangement(x)) for x in (POSES, TWISTS, ACCELS)
    )
    ls, load = data.draw(_arrangement(np.hstack([FORCES, MOMENTS])))
    accepted = all(s == (2, 6) for s in (ps, ts, as_)) and ls == (2, 6)
    pair_shaped = ls == (2, 2, 3)
    if accepted:
        assert _close(rt.inverse_dynamics(pose, twist, accel, load=load), _reference(2))
    elif all(s == (2, 6) for s in (ps, ts, as_)) and pair_shaped:
        # Read as the pair (force, moment): the numbers' rows 0-5 are the
        # forces, 6-11 the moments; the forces must be the pair's.
        flat = np.asarray(load, dtype=float).reshape(2, 6)
        F, M = flat.reshape(2, 2, 3)
        ref = _group(route, both=True)
        ref.set_load(F, M)
        expect = ref.inverse_dynamics(POSES, TWISTS, ACCELS).copy()
        assert _close(rt.inverse_dynamics(pose, twist, accel, load=load), expect)
    else:
        with pytest.raises(InputError):
            rt.inverse_dynamics(pose, twist, accel, load=load)
