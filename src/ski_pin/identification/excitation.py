"""Excitation trajectories: what to run on the machine before identifying it.

A finite Fourier series in the end-effector pose (Swevers, Ganseman, Tukel,
De Schutter and Van Brussel 1997), about a centre pose::

    p(t) = p0 + w(t) sum_k [a_k sin(k w_f t) + b_k cos(k w_f t)]

with a quintic ramp ``w`` over the first and last :data:`RAMP_S` so that the
machine starts and stops at rest. Its coefficients are chosen to minimise
the condition number of the column-normalised base regressor over one
period, subject to every sample being reachable (the mechanism's IK refuses
the others), inside the strokes and under the actuator speed limits: a
derivative-free search (Powell) from a seeded random start.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import minimize

from ski_pin.engine.trajectory import Trajectory
from ski_pin.exceptions import InputError, SkiPinError
from ski_pin.identification.base import base_parameters
from ski_pin.identification.regressor import closed_chain_regressor
from ski_pin.machines.ski.leg import Leg
from ski_pin.machines.stewart.platform import StewartPlatform

__all__ = [
    "BASE_FREQUENCY_HZ",
    "DEFAULT_AMPLITUDE",
    "DESIGN_SAMPLES",
    "RAMP_S",
    "condition_number",
    "excitation",
    "fourier_trajectory",
    "home_pose",
]

#: Ramp in and out [s].
RAMP_S = 1.0
#: Default base frequency [Hz]: harmonics 0.4-2 Hz for 5 of them.
BASE_FREQUENCY_HZ = 0.4
#: Default largest deviation per axis from the centre [m, m, m, rad, rad, rad].
DEFAULT_AMPLITUDE = (0.06, 0.06, 0.05, 0.2, 0.08, 0.2)
#: Samples of one period on which the condition number is evaluated.
DESIGN_SAMPLES = 120
_INFEASIBLE = 1e12


def _series(coef, t, harmonics, wf):
    """Deviation and its two derivatives ``(len(t), 6)`` each."""
    a, b = coef[: 6 * harmonics], coef[6 * harmonics :]
    a, b = a.reshape(harmonics, 6), b.reshape(harmonics, 6)
    k = np.arange(1, harmonics + 1)
    ph = wf * np.outer(t, k)  # (N, H)
    s, c = np.sin(ph), np.cos(ph)
    kw = wf * k
    d0 = s @ a + c @ b
    d1 = (c * kw) @ a - (s * kw) @ b
    d2 = -(s * kw**2) @ a - (c * kw**2) @ b
    return d0, d1, d2


def _ramp(t, duration):
    """Quintic ramp up over RAMP_S and down at the end: w, w', w''."""
    r = min(RAMP_S, duration / 2)
    w, w1, w2 = np.ones_like(t), np.zeros_like(t), np.zeros_like(t)
    for sel, x, sign in (
        (t < r, t / r, 1.0),
        (t > duration - r, (duration - t) / r, -1.0),
    ):
        xs = x[sel]
        w[sel] = 10 * xs**3 - 15 * xs**4 + 6 * xs**5
        w1[sel] = sign * (30 * xs**2 - 60 * xs**3 + 30 * xs**4) / r
        w2[sel] = (60 * xs - 180 * xs**2 + 120 * xs**3) / r**2
    return w, w1, w2


def fourier_trajectory(
    center: NDArray[np.float64],
    coef: NDArray[np.float64],
    harmonics: int,
    base_frequency_hz: float,
    duration: float,
    rate_hz: float,
    ramp: bool = True,
) -> Trajectory:
    """The trajectory of coefficients ``coef`` (``(12 harmonics,)``)."""
    t = np.arange(0.0, duration + 0.5 / rate_hz, 1.0 / rate_hz)
    d0, d1, d2 = _series(coef, t, harmonics, 2 * math.pi * base_frequency_hz)
    if ramp:
        w, w1, w2 = _ramp(t, duration)
        d0, d1, d2 = (
            w[:, None] * d0,
            w1[:, None] * d0 + w[:, None] * d1,
            w2[:, None] * d0 + 2 * w1[:, None] * d1 + w[:, None] * d2,
        )
    return Trajectory(t, center + d0, d1, d2, name="excitation")


def home_pose(mechanism) -> NDArray[np.float64]:
    """The centre pose of a machine's motions [m, rad] (the ski leg, the Stewart)."""
    if isinstance(mechanism, Leg):
        y = 0.32 if mechanism.side == "left" else -0.32
        return np.array([0.0, y, 0.92, 0.0, 0.0, 0.0])
    if isinstance(mechanism, StewartPlatform):
        return mechanism.stewart.neutral_pose
    raise InputError("give center= (6,) [m, rad]: this mechanism has no home pose")


def condition_number(mechanism, trajectory: Trajectory) -> float:
    """Condition number of the column-normalised base regressor on a motion.

    The figure the excitation minimises (infinite where a sample is refused).
    """
    return _cost(mechanism, trajectory, None)


def _cost(mech, traj, speed_limit) -> float:
    try:
        state = mech.kinematic_state(traj)
    except (SkiPinError, ValueError, FloatingPointError):
        return _INFEASIBLE
    if speed_limit is not None and np.any(
        np.abs(state.actuator_velocities) > speed_limit
    ):
        return _INFEASIBLE
    reg = closed_chain_regressor(mech, state, traj.pose)
    n, na, p = reg.Y.shape
    W = reg.Y.reshape(n * na, p)
    base = base_parameters(W, reg.names)
    Wb = W[:, base.independent]
    Wb = Wb / np.linalg.norm(Wb, axis=0)
    return float(np.linalg.cond(Wb))


def excitation(
    mechanism,
    duration: float = 20.0,
    harmonics: int = 5,
    rate_hz: float = 1000.0,
    seed: int = 0,
    center: ArrayLike | None = None,
    amplitude: ArrayLike = DEFAULT_AMPLITUDE,
    base_frequency_hz: float = BASE_FREQUENCY_HZ,
    speed_limit: ArrayLike | None = None,
    evaluations: int = 150,
) -> Trajectory:
    """An optimised excitation trajectory for ``mechanism`` (see the module doc).

    Parameters
    ----------
    duration
        [s], at least two ramps long.
    harmonics
        Number of harmonics of ``base_frequency_hz`` [Hz].
    rate_hz
        Sample rate of the returned trajectory [Hz].
    seed
        Seed of the random start.
    center
        Centre pose ``(6,)`` [m, rad]; by default the mechanism's
        ``home_pose`` (the ski leg: x = 0, y = +-0.32, z = 0.92 m, level).
    amplitude
        ``(6,)`` the start's size per axis [m, rad].
    speed_limit
        ``(n_act,)`` actuator speed limits [m/s, rad/s], or ``None``.
    evaluations
        Cost evaluations of the search.
    """
    if not (
        math.isfinite(duration) and duration >= 2 * RAMP_S + 1.0 / base_frequency_hz
    ):
        raise InputError(
            f"duration must be at least {2 * RAMP_S + 1 / base_frequency_hz:g} s "
            f"(two {RAMP_S:g} s ramps and one period), got {duration}"
        )
    if int(harmonics) < 1:
        raise InputError(f"harmonics must be >= 1, got {harmonics}")
    p0 = home_pose(mechanism) if center is None else np.asarray(center, dtype=float)
    amp = np.asarray(amplitude, dtype=float)
    limit = None if speed_limit is None else np.asarray(speed_limit, dtype=float)
    rng = np.random.default_rng(seed)
    H = int(harmonics)
    # Coefficients scaled so that each axis's start stays near its amplitude.
    scale = np.tile(amp / np.sqrt(2 * H), 2 * H)
    period = 1.0 / base_frequency_hz

    def design(z):
        coef = z * scale
        t = fourier_trajectory(
            p0, coef, H, base_frequency_hz, period, DESIGN_SAMPLES / period, ramp=False
        )
        return _cost(mechanism, t, limit)

    best_z, best = None, _INFEASIBLE
    for _ in range(20):  # a feasible random start, shrunk until it is one
        z = rng.standard_normal(12 * H)
        for shrink in (1.0, 0.7, 0.5, 0.35, 0.25):
            c = design(shrink * z)
            if c < best:
                best_z, best = shrink * z, c
                break
        if best_z is not None:
            break
    if best_z is None:
        raise InputError(
            "no reachable excitation found about the centre pose: give a smaller "
            "amplitude= or another center="
        )
    if evaluations <= 0:
        return fourier_trajectory(
            p0, best_z * scale, H, base_frequency_hz, duration, rate_hz
        )
    sol = minimize(
        design, best_z, method="Powell", options={"maxfev": evaluations, "xtol": 1e-2}
    )
    z = sol.x if sol.fun < best else best_z
    traj = fourier_trajectory(p0, z * scale, H, base_frequency_hz, duration, rate_hz)
    try:
        state = mechanism.kinematic_state(traj)
    except SkiPinError as exc:  # the ramps pass other poses: shrink once more
        raise InputError(
            f"the optimised excitation leaves the workspace: {exc}"
        ) from exc
    if limit is not None and np.any(np.abs(state.actuator_velocities) > limit):
        raise InputError("the optimised excitation exceeds a speed limit")
    return traj
