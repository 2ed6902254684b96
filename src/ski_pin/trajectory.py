"""Ski-plate trajectories: the seed's reference motions, CSV files, mirroring.

A :class:`Trajectory` holds sample times and the pose vector
``[x, y, z, alpha, beta, gamma]`` with its first and second time
derivatives (``twist`` and ``accel`` here always mean those derivatives of
the pose vector, not spatial twists). Units: s, m, rad.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ski_pin.exceptions import TrajectoryFormatError

#: CSV columns of a trajectory file (SI units).
CSV_COLUMNS: tuple[str, ...] = ("t", "x", "y", "z", "alpha", "beta", "gamma")
#: Sign flips of the mirroring rule (MECHANISM.md section 2).
MIRROR = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])
DEG = math.pi / 180.0

#: Period of the paper motion's x, y, beta, gamma at time scale 1 [s].
PAPER_PERIOD = 200.0
#: Period of the carving turn [s].
CARVING_PERIOD = 2.5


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
        raise ValueError(f"rate_hz must be a finite number > 0, got {rate_hz}")
    if not (math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration must be a finite number > 0 [s], got {duration}")
    n = int(round(duration * rate_hz))
    return np.arange(n + 1) / rate_hz


@dataclass(frozen=True)
class Trajectory:
    """Sampled ski-plate motion.

    Attributes
    ----------
    time
        ``(N,)`` strictly increasing [s].
    pose
        ``(N, 6)`` x, y, z [m], alpha, beta, gamma [rad] (R = Rx Ry Rz).
    twist
        ``(N, 6)`` time derivative of ``pose`` [m/s, rad/s].
    accel
        ``(N, 6)`` second time derivative [m/s^2, rad/s^2].
    name
        A label for reports.
    """

    time: NDArray[np.float64]
    pose: NDArray[np.float64]
    twist: NDArray[np.float64]
    accel: NDArray[np.float64]
    name: str = "trajectory"

    def __post_init__(self) -> None:
        t = np.asarray(self.time, dtype=float)
        if t.ndim != 1 or t.size < 1:
            raise ValueError(
                f"time must have shape (N,), N >= 1; got {np.shape(self.time)}"
            )
        object.__setattr__(self, "time", t)
        for field in ("pose", "twist", "accel"):
            a = np.asarray(getattr(self, field), dtype=float)
            if a.shape != (t.size, 6):
                raise ValueError(
                    f"{field} must have shape ({t.size}, 6) to match time; "
                    f"got {a.shape}"
                )
            object.__setattr__(self, field, a)
        for field in ("time", "pose", "twist", "accel"):
            a = getattr(self, field)
            bad = ~np.isfinite(a.reshape(t.size, -1)).all(axis=1)
            if np.any(bad):
                i = int(np.argmax(bad))
                raise ValueError(f"{field} is not finite at sample {i} (t = {t[i]!r})")
        dt = np.diff(t)
        if np.any(dt <= 0):
            i = int(np.argmax(dt <= 0)) + 1
            raise ValueError(
                f"time must be strictly increasing; sample {i} has "
                f"t = {t[i]!r} after {t[i - 1]!r}"
            )

    def __len__(self) -> int:
        return int(self.time.size)

    @property
    def duration(self) -> float:
        """Last minus first sample time [s]."""
        return float(self.time[-1] - self.time[0])

    # ----------------------------------------------------------- reference
    @classmethod
    def paper(
        cls,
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
            raise ValueError(
                f"time_scale must be a finite number > 0, got {time_scale}"
            )
        t = _times(PAPER_PERIOD * s, rate_hz)
        w1, w2 = math.pi / (100.0 * s), math.pi / (60.0 * s)
        ph1 = ph2 = 0.0
        if side == "right":
            ph1, ph2 = -w1 * 100.0 * s, -w2 * 100.0 * s
        elif side != "left":
            raise ValueError(f"unknown side {side!r}; expected 'left' or 'right'")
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
        traj = cls(t, p, d1, d2, name=f"paper(s={s:g})")
        return traj.mirrored() if side == "right" else traj

    @classmethod
    def carving(
        cls, rate_hz: float = 1000.0, periods: int = 1, side: str = "left"
    ) -> Trajectory:
        """A parallel carving turn, period 2.5 s (MECHANISM.md section 6).

        ``side = "right"`` is the right ski of the same parallel turn, in
        phase: its rest position is mirrored (y = -0.32 m) but it moves, edges
        and steers the same way in the world as the left ski (x, y - y_rest, z,
        alpha, beta, gamma equal to the left's). ``periods`` sets the duration.
        """
        if side not in ("left", "right"):
            raise ValueError(f"unknown side {side!r}; expected 'left' or 'right'")
        if int(periods) < 1:
            raise ValueError(f"periods must be >= 1, got {periods}")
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
        return cls(t, p, d1, d2, name=f"carving ({side})")

    def mirrored(self) -> Trajectory:
        """The mirror-image motion (y, alpha, gamma change sign), same times."""
        return Trajectory(
            self.time,
            self.pose * MIRROR,
            self.twist * MIRROR,
            self.accel * MIRROR,
            name=f"{self.name} mirrored",
        )

    def for_right_leg(self, delay: float = 0.0) -> Trajectory:
        """The right leg's motion from this left-leg motion.

        The pose is mirrored; with ``delay`` [s] > 0 it is also shifted in time
        (right leg behind), treating the motion as periodic over its duration.
        """
        if delay == 0.0:
            return self.mirrored()
        period = self.duration
        if period <= 0:
            raise ValueError("a delayed copy needs at least two samples")
        shifted = (self.time - self.time[0] - delay) % period + self.time[0]
        hi = np.clip(np.searchsorted(self.time, shifted), 1, len(self) - 1)
        nearer_lo = (shifted - self.time[hi - 1]) < (self.time[hi] - shifted)
        idx = np.where(nearer_lo, hi - 1, hi)
        if not np.allclose(self.time[idx], shifted, atol=1e-9 * max(1.0, period)):
            raise ValueError(f"delay {delay} s is not a whole number of samples")
        moved = Trajectory(
            self.time,
            self.pose[idx],
            self.twist[idx],
            self.accel[idx],
            name=f"{self.name} delayed {delay:g} s",
        )
        return moved.mirrored()

    # ------------------------------------------------------------------ CSV
    @classmethod
    def from_csv(cls, path: str | Path, smoothing: float | None = None) -> Trajectory:
        """Load ``t,x,y,z,alpha,beta,gamma`` (SI units, header line required).

        Derivatives come from a scipy spline through the samples:
        ``CubicSpline`` (interpolating, not-a-knot ends) by default, or
        ``make_smoothing_spline(lam=smoothing)`` for noisy data. A cubic spline
        reproduces cubic motions exactly; otherwise twist errors are
        O(h^3) and accel errors O(h^2) in the sample spacing h.
        """
        from scipy.interpolate import CubicSpline, make_smoothing_spline

        path = Path(path)
        try:
            text = path.read_text()
        except OSError as exc:
            raise TrajectoryFormatError(
                str(path), None, None, f"cannot be read: {exc}"
            ) from exc
        rows = list(csv.reader(text.splitlines()))
        if not rows:
            raise TrajectoryFormatError(str(path), 1, None, "file is empty")
        header = [h.strip() for h in rows[0]]
        if header != list(CSV_COLUMNS):
            raise TrajectoryFormatError(
                str(path),
                1,
                None,
                f"header must be {','.join(CSV_COLUMNS)}, got {','.join(header)}",
            )
        values: list[list[float]] = []
        for lineno, row in enumerate(rows[1:], start=2):
            if not row or all(not c.strip() for c in row):
                continue
            if len(row) != len(CSV_COLUMNS):
                raise TrajectoryFormatError(
                    str(path),
                    lineno,
                    None,
                    f"expected {len(CSV_COLUMNS)} fields, got {len(row)}",
                )
            rec = []
            for col, cell in zip(CSV_COLUMNS, row):
                try:
                    x = float(cell)
                except ValueError:
                    raise TrajectoryFormatError(
                        str(path), lineno, col, f"{cell.strip()!r} is not a number"
                    ) from None
                if not math.isfinite(x):
                    raise TrajectoryFormatError(
                        str(path), lineno, col, f"{cell.strip()!r} is not finite"
                    )
                rec.append(x)
            if values and rec[0] <= values[-1][0]:
                raise TrajectoryFormatError(
                    str(path),
                    lineno,
                    "t",
                    f"time {rec[0]!r} is not after the previous {values[-1][0]!r}",
                )
            values.append(rec)
        if len(values) < 4:
            raise TrajectoryFormatError(
                str(path), None, None, f"needs at least 4 samples, got {len(values)}"
            )
        data = np.array(values)
        t, pose = data[:, 0], data[:, 1:]
        if smoothing is None:
            spline = CubicSpline(t, pose, axis=0)
            d1, d2 = spline(t, 1), spline(t, 2)
            p = pose
        else:
            splines = [
                make_smoothing_spline(t, pose[:, k], lam=smoothing) for k in range(6)
            ]
            p = np.column_stack([s(t) for s in splines])
            d1 = np.column_stack([s.derivative(1)(t) for s in splines])
            d2 = np.column_stack([s.derivative(2)(t) for s in splines])
        return cls(t, p, d1, d2, name=path.stem)

    def to_csv(self, path: str | Path, overwrite: bool = False) -> Path:
        """Write ``t,x,y,z,alpha,beta,gamma`` with full precision.

        Raises ``FileExistsError`` if ``path`` exists and ``overwrite`` is False.
        """
        path = Path(path)
        if path.exists() and not overwrite:
            raise FileExistsError(f"{path} exists; pass overwrite=True to replace it")
        path.parent.mkdir(parents=True, exist_ok=True)
        data = np.column_stack([self.time, self.pose])
        np.savetxt(
            path,
            data,
            delimiter=",",
            header=",".join(CSV_COLUMNS),
            comments="",
            fmt="%.17g",
        )
        return path


def as_trajectory(
    pose: ArrayLike, twist: ArrayLike | None = None, accel: ArrayLike | None = None
) -> Trajectory:
    """A trajectory from one pose (or a batch), zero derivatives by default."""
    p = np.atleast_2d(np.asarray(pose, dtype=float))
    if p.ndim != 2 or p.shape[1] != 6:
        raise ValueError(f"pose must have shape (6,) or (N, 6), got {np.shape(pose)}")
    z = np.zeros_like(p)
    tw = z if twist is None else np.atleast_2d(np.asarray(twist, dtype=float))
    ac = z if accel is None else np.atleast_2d(np.asarray(accel, dtype=float))
    return Trajectory(np.arange(p.shape[0], dtype=float), p, tw, ac, name="poses")


@dataclass(frozen=True)
class Load:
    """External force-moment pair on the ski plate, at frame E, per sample.

    The seed's section 3 assumption (ii): external loads reduce to a force and
    a moment through the plate's centre. Both are in world axes; the moment
    is about E.

    Attributes
    ----------
    force_world
        ``(N, 3)`` or ``(3,)`` [N] (a ``(3,)`` value holds for every sample).
    moment_world
        ``(N, 3)`` or ``(3,)`` [N m] about E; zero if omitted.
    """

    force_world: NDArray[np.float64]
    moment_world: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        f = np.atleast_2d(np.asarray(self.force_world, dtype=float))
        m = (
            np.zeros_like(f)
            if self.moment_world is None
            else np.atleast_2d(np.asarray(self.moment_world, dtype=float))
        )
        for name, arr in (("force_world", f), ("moment_world", m)):
            if arr.ndim != 2 or arr.shape[1] != 3:
                raise ValueError(
                    f"{name} must have shape (3,) or (N, 3), got {arr.shape}"
                )
            bad = ~np.isfinite(arr).all(axis=1)
            if np.any(bad):
                raise ValueError(
                    f"{name} is not finite at sample {int(np.argmax(bad))}"
                )
        if f.shape[0] != m.shape[0] and 1 not in (f.shape[0], m.shape[0]):
            raise ValueError(
                f"force_world has {f.shape[0]} samples but moment_world "
                f"has {m.shape[0]}"
            )
        object.__setattr__(self, "force_world", f)
        object.__setattr__(self, "moment_world", m)

    def samples(self, n: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Force and moment broadcast to ``(n, 3)`` each; checks the count."""
        out = []
        for name, arr in (
            ("force_world", self.force_world),
            ("moment_world", self.moment_world),
        ):
            assert arr is not None
            if arr.shape[0] not in (1, n):
                raise ValueError(
                    f"load {name} has {arr.shape[0]} samples, the trajectory has {n}"
                )
            out.append(np.broadcast_to(arr, (n, 3)))
        return out[0], out[1]

    @classmethod
    def in_plate_frame(
        cls, force_plate: ArrayLike, moment_plate: ArrayLike, trajectory: Trajectory
    ) -> Load:
        """A load given in the ski-plate frame E, rotated to world by the poses."""
        from scipy.spatial.transform import Rotation

        R = Rotation.from_euler("XYZ", trajectory.pose[:, 3:]).as_matrix()
        n = len(trajectory)
        f = np.broadcast_to(np.asarray(force_plate, dtype=float), (n, 3))
        m = np.broadcast_to(np.asarray(moment_plate, dtype=float), (n, 3))
        return cls(np.einsum("nij,nj->ni", R, f), np.einsum("nij,nj->ni", R, m))

    @classmethod
    def carving_skier(
        cls,
        trajectory: Trajectory,
        gravity: float = 9.81,
        skier_mass: float = 80.0,
        lateral_peak: float = 4.0,
        period: float = CARVING_PERIOD,
    ) -> Load:
        """The skier load of MECHANISM.md section 6, per ski.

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
        return cls(f, my[:, None] * y_axis)

    def power(self, plate_velocity_world: NDArray[np.float64]) -> NDArray[np.float64]:
        """Power ``F . v_E + M . omega`` [W] for plate velocities ``(N, 6)``."""
        f, m = self.samples(plate_velocity_world.shape[0])
        return np.sum(f * plate_velocity_world[:, :3], axis=1) + np.sum(
            m * plate_velocity_world[:, 3:], axis=1
        )
