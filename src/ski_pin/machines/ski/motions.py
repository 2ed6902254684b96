"""The ski simulator's reference motions and loads (``docs/machine.md``).

``paper`` is the seed's eq. (27) with a time-scale factor; ``carving`` is a
parallel carving turn; ``carving_skier`` is the load of an 80 kg skier on
two skis. Poses are ``[x, y, z, alpha, beta, gamma]`` of the ski-plate frame
E [m, rad]; the right leg runs the mirrored pose.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ski_pin.engine.trajectory import Load, Trajectory
from ski_pin.exceptions import InputError

__all__ = [
    "MIRROR",
    "mirrored",
    "CARVING_PERIOD",
    "DEG",
    "PAPER_PERIOD",
    "carving",
    "carving_skier",
    "for_right_leg",
    "paper",
]

DEG = math.pi / 180.0

#: Period of the paper motion's x, y, beta, gamma at time scale 1 [s].
PAPER_PERIOD = 200.0
#: Period of the carving turn [s].
CARVING_PERIOD = 2.5


#: Sign flips of a pose mirrored about the world x-z plane (y -> -y): the right
#: leg's motion is the left leg's mirror image.
MIRROR = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])


def mirrored(trajectory: Trajectory) -> Trajectory:
    """The mirror-image motion (y, alpha, gamma change sign), same times."""
    return Trajectory(
        trajectory.time,
        trajectory.pose * MIRROR,
        trajectory.twist * MIRROR,
        trajectory.accel * MIRROR,
        name=f"{trajectory.name} mirrored",
    )


def _sinusoids(
    t: NDArray[np.float64], terms: list[list[tuple[float, float, float, float]]]
) -> tuple[NDArray[np.float64], ...]:
    """Evaluate per-coordinate sums of ``offset + amp sin(omega t + phase)``.

    ``terms[k]`` lists ``(offset, amp, omega, phase)`` for coordinate k.
    Returns value, first and second derivatives, each ``(N, len(terms))``.
    """
    n, m = t.size, len(terms)
    p, d1, d2 = np.zeros((n, m)), np.zeros((n, m)), np.zeros((n, m))
    for k, coord in enumerate(terms):
        for offset, amp, omega, phase in coord:
            arg = omega * t + phase
            p[:, k] += offset + amp * np.sin(arg)
            d1[:, k] += amp * omega * np.cos(arg)
            d2[:, k] -= amp * omega**2 * np.sin(arg)
    return p, d1, d2


def _times(duration: float, rate_hz: float) -> NDArray[np.float64]:
    if not (math.isfinite(rate_hz) and rate_hz > 0):
        raise InputError(f"rate_hz must be a finite number > 0, got {rate_hz}")
    if not (math.isfinite(duration) and duration > 0):
        raise InputError(f"duration must be a finite number > 0 [s], got {duration}")
    n = int(round(duration * rate_hz))
    return np.arange(n + 1) / rate_hz


def paper(
    time_scale: float = 1.0,
    rate_hz: float = 100.0,
    side: str = "left",
    literal_pitch: bool = False,
) -> Trajectory:
    """The seed's eq. (27) with time scale ``s`` (tau = t / s), 200 s long.

    Parameters
    ----------
    time_scale
        ``s``: 1 is the seed's quasi-static motion; 0.01 gives periods of
        2 s and 1.2 s (the dynamic case, sample it at 1 kHz).
    rate_hz
        Sampling rate [Hz].
    side
        ``"right"`` gives the right leg's motion: the mirrored pose, half
        a period (100 s) behind (the seed's asynchronous bipedal gait).
    literal_pitch
        Use the seed's printed beta = 44 deg + 60 deg sin(...), which
        breaks the pitch stroke (a bad-input case), instead of 4.4 / 6.0.
    """
    s = float(time_scale)
    if not (math.isfinite(s) and s > 0):
        raise InputError(f"time_scale must be a finite number > 0, got {time_scale}")
    t = _times(PAPER_PERIOD * s, rate_hz)
    w1, w2 = math.pi / (100.0 * s), math.pi / (60.0 * s)
    ph1 = ph2 = 0.0
    if side == "right":
        ph1, ph2 = -w1 * 100.0 * s, -w2 * 100.0 * s
    elif side != "left":
        raise InputError(f"unknown side {side!r}; expected 'left' or 'right'")
    b0, b1 = (44.0, 60.0) if literal_pitch else (4.4, 6.0)
    terms = [
        [(0.0, 0.175, w1, ph1)],
        [(0.32, 0.20, w1, ph1)],
        [(0.92, 0.07, w2, ph2)],
        [(0.0, 0.0, w1, ph1)],
        [(b0 * DEG, b1 * DEG, w1, ph1)],
        [(3.0 * DEG, 10.0 * DEG, w1, ph1)],
    ]
    p, d1, d2 = _sinusoids(t, terms)
    traj = Trajectory(t, p, d1, d2, name=f"paper(s={s:g})")
    return mirrored(traj) if side == "right" else traj


def carving(
    rate_hz: float = 1000.0, periods: int = 1, side: str = "left"
) -> Trajectory:
    """A parallel carving turn, period 2.5 s (``docs/machine.md``, reference motions).

    ``side = "right"`` is the right ski of the same parallel turn, in
    phase: its rest position is mirrored (y = -0.32 m) but it moves, edges
    and steers the same way in the world as the left ski (x, y - y_rest, z,
    alpha, beta, gamma equal to the left's). ``periods`` sets the duration.
    """
    if side not in ("left", "right"):
        raise InputError(f"unknown side {side!r}; expected 'left' or 'right'")
    if int(periods) < 1:
        raise InputError(f"periods must be >= 1, got {periods}")
    T = CARVING_PERIOD
    t = _times(T * int(periods), rate_hz)
    w, w2 = 2 * math.pi / T, 4 * math.pi / T
    terms = [
        [(0.0, 0.05, w, 0.0)],
        [(0.32 if side == "left" else -0.32, 0.10, w, 0.0)],
        [(0.92, 0.05, w2, -math.pi / 2)],  # 0.92 - 0.05 cos(4 pi t / T)
        [(0.0, 25.0 * DEG, w, 0.0)],
        [(0.0, 3.0 * DEG, w2, 0.0)],
        [(0.0, 15.0 * DEG, w, 0.0)],
    ]
    p, d1, d2 = _sinusoids(t, terms)
    return Trajectory(t, p, d1, d2, name=f"carving ({side})")


def for_right_leg(trajectory: Trajectory, delay: float = 0.0) -> Trajectory:
    """The right leg's motion from a left-leg motion.

    The pose is mirrored; with ``delay`` [s] > 0 it is also shifted in time
    (right leg behind), treating the motion as periodic over its duration.
    """
    if delay == 0.0:
        return mirrored(trajectory)
    period = trajectory.duration
    if period <= 0:
        raise InputError("a delayed copy needs at least two samples")
    shifted = (trajectory.time - trajectory.time[0] - delay) % period + trajectory.time[
        0
    ]
    hi = np.clip(np.searchsorted(trajectory.time, shifted), 1, len(trajectory) - 1)
    nearer_lo = (shifted - trajectory.time[hi - 1]) < (trajectory.time[hi] - shifted)
    idx = np.where(nearer_lo, hi - 1, hi)
    if not np.allclose(trajectory.time[idx], shifted, atol=1e-9 * max(1.0, period)):
        raise InputError(f"delay {delay} s is not a whole number of samples")
    moved = Trajectory(
        trajectory.time,
        trajectory.pose[idx],
        trajectory.twist[idx],
        trajectory.accel[idx],
        name=f"{trajectory.name} delayed {delay:g} s",
    )
    return mirrored(moved)


# ------------------------------------------------------------------ CSV


def carving_skier(
    trajectory: Trajectory,
    gravity: float = 9.81,
    skier_mass: float = 80.0,
    lateral_peak: float = 4.0,
    period: float = CARVING_PERIOD,
) -> Load:
    """The skier load of ``docs/machine.md`` (reference loads), per ski.

    Half of an 80 kg skier per ski: ``F = (0, -40 a_lat, -40 g)`` in world,
    ``a_lat = 4 m/s^2 sin(2 pi t / T)``, and a moment
    ``F_z 0.05 sin(4 pi t / T)`` about the ski's own y axis (the fore-aft
    centre of pressure), for either leg's trajectory.
    """
    from scipy.spatial.transform import Rotation

    t = trajectory.time
    half = 0.5 * skier_mass
    a_lat = lateral_peak * np.sin(2 * np.pi * t / period)
    f = np.column_stack(
        [np.zeros_like(t), -half * a_lat, -half * gravity * np.ones_like(t)]
    )
    my = f[:, 2] * 0.05 * np.sin(4 * np.pi * t / period)
    y_axis = Rotation.from_euler("XYZ", trajectory.pose[:, 3:]).as_matrix()[:, :, 1]
    return Load(f, my[:, None] * y_axis)
