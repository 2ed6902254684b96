"""Motion cueing: classical washout from a simulated motion to ski-plate poses.

Input: a :class:`SimulatedMotion`, the specific force ``f`` [m/s^2] and the
angular velocity ``w`` [rad/s] felt at the skier's feet, in the body frame
(x forward along the skis, y left, z up).

Classical washout, per channel (parameters in :class:`WashoutParameters`):

- translational channels: the specific force (gravity removed) passes a
  third-order high-pass ``s^3 / ((s + wb)(s^2 + 2 zeta wn s + wn^2))`` and is
  integrated twice; position, velocity and acceleration share one
  denominator (``scipy.signal``), so they are consistent, and a sustained
  acceleration washes out to the neutral pose;
- tilt coordination: the sustained lateral and longitudinal specific force
  passes a second-order low-pass and is rendered as plate tilt using gravity,
  ``tilt = atan(f_lp / g)``, rate-limited to the perception threshold;
- rotational channels: the angular velocity passes a first-order high-pass
  ``s / (s + w_r)``; the angle is ``1 / (s + w_r)`` of the rate.

The result is a :class:`~ski_pin.engine.trajectory.Trajectory` per leg around the
neutral pose, scaled down until it stays inside every stroke.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import tomllib
from numpy.typing import NDArray
from scipy import signal
from scipy.interpolate import CubicSpline

from ski_pin._tables import checked_series, read_series
from ski_pin.engine.trajectory import Trajectory
from ski_pin.exceptions import (
    InputError,
    ParameterError,
    SkiPinError,
    StrokeLimitError,
)
from ski_pin.machines.ski.sizing import actuator_report

__all__ = [
    "CueResult",
    "G",
    "SIM_CSV_COLUMNS",
    "SimulatedMotion",
    "WashoutParameters",
    "cue",
    "cue_table",
    "rotational_washout",
    "tilt_coordination",
    "translational_washout",
    "washout_from_toml",
]

G = 9.81


@dataclass(frozen=True)
class SimulatedMotion:
    """Specific force and angular velocity at the feet, body frame.

    Attributes
    ----------
    time
        ``(N,)`` strictly increasing [s].
    specific_force
        ``(N, 3)`` [m/s^2] (acceleration minus gravity; at rest (0, 0, g)).
    angular_velocity
        ``(N, 3)`` [rad/s].
    attitude
        ``(N, 3)`` roll, pitch, yaw of the body [rad] where known, else ``None``.
    """

    time: NDArray[np.float64]
    specific_force: NDArray[np.float64]
    angular_velocity: NDArray[np.float64]
    attitude: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        t, arrays = checked_series(
            self.time,
            {
                "specific_force": self.specific_force,
                "angular_velocity": self.angular_velocity,
            },
            3,
        )
        object.__setattr__(self, "time", t)
        for name, a in arrays.items():
            object.__setattr__(self, name, a)
        if self.attitude is not None:
            att = np.asarray(self.attitude, dtype=float)
            if att.shape != (t.size, 3) or not np.all(np.isfinite(att)):
                raise InputError(f"attitude must be finite, shape ({t.size}, 3)")
            object.__setattr__(self, "attitude", att)

    @classmethod
    def from_csv(cls, path) -> SimulatedMotion:
        """Read ``t,fx,fy,fz,wx,wy,wz`` (SI units, header required).

        Errors name the file, the line and the column, as for trajectories.
        """
        return _motion_from_csv(path)

    @classmethod
    def ski_run(
        cls,
        turns: int = 4,
        speed: float = 12.0,
        turn_radius: float = 18.0,
        edge_angle: float = math.radians(35.0),
        slope: float = math.radians(15.0),
        rate_hz: float = 100.0,
    ) -> SimulatedMotion:
        """A run of linked carving turns (a simple kinematic skier model).

        The skier moves at constant ``speed`` along a path whose heading
        swings sinusoidally; each turn (half a swing period) has the radius
        ``turn_radius`` at its apex, so the peak heading rate is
        ``speed / turn_radius``. The skis are edged in phase with the
        centripetal acceleration, up to ``edge_angle``. In the ski frame the
        specific force is the centripetal acceleration across the skis plus
        gravity's component normal to the ``slope``; speed is constant, so
        there is no longitudinal component. The angular velocity is the
        edging rate (about x) and the heading rate (about z).
        """
        T = 2 * math.pi * turn_radius / speed  # one left-right swing
        t = np.arange(int(round(turns * T / 2 * rate_hz)) + 1) / rate_hz
        w = 2 * math.pi / T
        yaw_rate = (speed / turn_radius) * np.sin(w * t)
        lateral = speed * yaw_rate  # centripetal acceleration [m/s^2]
        edge_rate = edge_angle * w * np.cos(w * t)
        normal = G * math.cos(slope)
        f = np.column_stack([np.zeros_like(t), lateral, np.full_like(t, normal)])
        om = np.column_stack([edge_rate, np.zeros_like(t), yaw_rate])
        heading = -(speed / turn_radius) / w * np.cos(w * t)
        att = np.column_stack(
            [edge_angle * np.sin(w * t), np.full_like(t, -slope), heading]
        )
        return cls(t, f, om, att)


@dataclass(frozen=True)
class WashoutParameters:
    """Classical washout gains and break frequencies.

    Attributes
    ----------
    gain_translation, gain_rotation, gain_tilt
        Scalings of the channels (1 = full cue).
    translation_wn, translation_zeta, translation_wb
        Third-order high-pass of x, y, z: natural frequency [rad/s], damping
        and the first-order break [rad/s].
    tilt_wn, tilt_zeta
        Low-pass of the tilt-coordination channel [rad/s].
    tilt_rate_limit
        Perception threshold on the tilt rate [rad/s] (3 deg/s).
    rotation_w
        First-order high-pass break of the rotational channels [rad/s].
    """

    gain_translation: float = 0.5
    gain_rotation: float = 0.5
    gain_tilt: float = 0.6
    translation_wn: float = 2.5
    translation_zeta: float = 1.0
    translation_wb: float = 1.0
    tilt_wn: float = 3.0
    tilt_zeta: float = 1.0
    tilt_rate_limit: float = math.radians(3.0)
    rotation_w: float = 0.5


def translational_washout(
    acc: NDArray[np.float64], t: NDArray[np.float64], wn: float, zeta: float, wb: float
) -> tuple[NDArray[np.float64], ...]:
    """Position, velocity, acceleration of the third-order high-passed channel.

    The acceleration passes ``s^3 / ((s + wb)(s^2 + 2 zeta wn s + wn^2))``, so
    the position is ``s / ((s + wb)(s^2 + 2 zeta wn s + wn^2))`` of ``acc``: a
    sustained acceleration washes out to zero displacement. The three outputs
    come from the same denominator, so they are consistent derivatives.
    """
    den = np.polymul([1.0, wb], [1.0, 2 * zeta * wn, wn * wn])
    out = []
    for num in ([1.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]):
        _, y, _ = signal.lsim(signal.lti(num, den), acc, t)
        out.append(np.atleast_1d(y))
    return out[0], out[1], out[2]


def rotational_washout(
    rate: NDArray[np.float64], t: NDArray[np.float64], w: float
) -> tuple[NDArray[np.float64], ...]:
    """Angle, rate and acceleration of the first-order high-passed rotation."""
    sys = signal.StateSpace([[-w]], [[1.0]], [[1.0]], [[0.0]])
    _, angle, _ = signal.lsim(sys, rate, t)
    angle = np.atleast_1d(angle)
    hp_rate = rate - w * angle
    return angle, hp_rate, np.gradient(hp_rate, t)


def tilt_coordination(
    force: NDArray[np.float64],
    t: NDArray[np.float64],
    wn: float,
    zeta: float,
    rate_limit: float,
) -> NDArray[np.float64]:
    """Tilt angle [rad] rendering a sustained specific force with gravity.

    The force is low-passed (``wn^2 / (s^2 + 2 zeta wn s + wn^2)``), turned into
    the tilt ``atan(f / g)`` that aligns the felt specific force with the
    simulated one, and rate-limited to ``rate_limit`` [rad/s].
    """
    lp = signal.lti([wn * wn], [1.0, 2 * zeta * wn, wn * wn])
    _, f_lp, _ = signal.lsim(lp, force, t)
    target = np.arctan(np.atleast_1d(f_lp) / G)
    out = np.zeros_like(target)
    for i in range(1, t.size):
        step = rate_limit * (t[i] - t[i - 1])
        out[i] = out[i - 1] + np.clip(target[i] - out[i - 1], -step, step)
    return out


@dataclass(frozen=True)
class CueResult:
    """Cued ski-plate motion.

    Attributes
    ----------
    trajectory
        The left leg's plate trajectory (the right leg's is
        ``for_right_leg(trajectory)`` moved like carving, see :meth:`right`).
    scale
        The overall scaling applied to stay inside the strokes (1 = none).
    parameters
        The washout parameters used.
    """

    trajectory: Trajectory
    scale: float
    parameters: WashoutParameters


def cue(
    motion: SimulatedMotion,
    leg,
    params: WashoutParameters | None = None,
    neutral: NDArray[np.float64] | None = None,
    min_scale: float = 0.05,
) -> CueResult:
    """Classical washout of ``motion`` into a feasible plate trajectory for ``leg``.

    The cue is computed at full gains; if any pose leaves a stroke or the
    workspace, or (when ``leg.params.ratings`` is set) an actuator exceeds its
    rated force, speed or power, every gain is scaled down together
    (bisection on one factor) until the trajectory is feasible. A motion that
    stays infeasible at ``min_scale`` raises the
    :class:`~ski_pin.exceptions.SkiPinError` of the first violation.
    """
    params = WashoutParameters() if params is None else params
    side_y = 0.32 if leg.side == "left" else -0.32
    base = (
        np.array([0.0, side_y, 0.92, 0.0, 0.0, 0.0])
        if neutral is None
        else np.asarray(neutral, dtype=float)
    )
    t = motion.time

    def build(k: float) -> Trajectory:
        p = replace(
            params,
            gain_translation=k * params.gain_translation,
            gain_rotation=k * params.gain_rotation,
            gain_tilt=k * params.gain_tilt,
        )
        acc = motion.specific_force - np.array([0.0, 0.0, G])  # remove gravity
        pose = np.tile(base, (t.size, 1))
        twist, accel = np.zeros_like(pose), np.zeros_like(pose)
        for axis in range(3):
            x, v, a = translational_washout(
                p.gain_translation * acc[:, axis],
                t,
                p.translation_wn,
                p.translation_zeta,
                p.translation_wb,
            )
            pose[:, axis] += x
            twist[:, axis], accel[:, axis] = v, a
        tilt_roll = tilt_coordination(
            p.gain_tilt * motion.specific_force[:, 1],
            t,
            p.tilt_wn,
            p.tilt_zeta,
            p.tilt_rate_limit,
        )
        tilt_pitch = tilt_coordination(
            -p.gain_tilt * motion.specific_force[:, 0],
            t,
            p.tilt_wn,
            p.tilt_zeta,
            p.tilt_rate_limit,
        )
        for axis, tilt in ((3, tilt_roll), (4, tilt_pitch), (5, None)):
            ang, _, _ = rotational_washout(
                p.gain_rotation * motion.angular_velocity[:, axis - 3], t, p.rotation_w
            )
            total = ang + (tilt if tilt is not None else 0.0)
            spline = CubicSpline(t, total)
            pose[:, axis] += total
            twist[:, axis], accel[:, axis] = spline(t, 1), spline(t, 2)
        return Trajectory(t, pose, twist, accel, name=f"cued (scale {k:.3g})")

    ratings = getattr(getattr(leg, "params", None), "ratings", None)

    def feasible(traj: Trajectory) -> SkiPinError | None:
        try:
            leg.inverse_kinematics(traj.pose, traj.time)
        except SkiPinError as exc:
            return exc
        if ratings is not None:  # forces, speeds and powers within the ratings
            rep = actuator_report(leg.inverse_dynamics(traj), ratings, leg=leg)
            for a in rep.actuators:
                for kind in ("force", "speed", "power"):
                    m = getattr(a, f"{kind}_margin")
                    if m is not None and m < 1.0:
                        peak = getattr(a, f"peak_{kind}")
                        return StrokeLimitError(
                            f"{a.actuator} {kind} rating", 0, None, peak, 0.0, peak * m
                        )
        return None

    traj = build(1.0)
    if feasible(traj) is None:
        return CueResult(traj, 1.0, params)
    err = feasible(build(min_scale))
    if err is not None:
        raise err
    lo, hi = min_scale, 1.0  # feasible at lo, not at hi
    while hi - lo > 1e-3:
        mid = 0.5 * (lo + hi)
        if feasible(build(mid)) is None:
            lo = mid
        else:
            hi = mid
    return CueResult(build(lo), lo, params)


def cue_table(
    motion: SimulatedMotion, cues: dict[str, CueResult]
) -> tuple[list[str], NDArray[np.float64]]:
    """Columns (with units) and rows of the cued poses of each leg, time first."""
    cols = ["t[s]"] + [
        f"{side}_{c}"
        for side in cues
        for c in ("x[m]", "y[m]", "z[m]", "alpha[rad]", "beta[rad]", "gamma[rad]")
    ]
    table = np.column_stack([motion.time] + [c.trajectory.pose for c in cues.values()])
    return cols, table


# ------------------------------------------------------------------ CSV input
SIM_CSV_COLUMNS = ("t", "fx", "fy", "fz", "wx", "wy", "wz")


def _motion_from_csv(path) -> SimulatedMotion:
    d = read_series(path, SIM_CSV_COLUMNS)
    return SimulatedMotion(d[:, 0], d[:, 1:4], d[:, 4:7])


def washout_from_toml(path) -> WashoutParameters:
    """Washout parameters from a TOML file's ``[washout]`` table (SI units)."""
    data = tomllib.loads(Path(path).read_text()).get("washout", {})
    known = set(WashoutParameters.__dataclass_fields__)
    for key, value in data.items():
        if key not in known:
            raise ParameterError(
                f"washout.{key}",
                value,
                f"unknown key; allowed keys are {sorted(known)}",
            )
        if isinstance(value, bool) or not isinstance(value, (int, float)) or value < 0:
            raise ParameterError(f"washout.{key}", value, "must be a number >= 0")
    return WashoutParameters(**{k: float(v) for k, v in data.items()})
