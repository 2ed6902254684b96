"""Measured motions: end-effector poses and actuator forces over time.

A measurement file is a CSV with the trajectory columns of
``docs/formats.md`` (``t, x, y, z, alpha, beta, gamma``) and one force
column per actuator named as the actuator (``L1 ... steer``), in any order
after ``t``; SI units in brackets are allowed (``L1[N]``, ``pitch[N m]``).
Optional ``<actuator>_position`` columns give the measured actuator
coordinates [m, rad]. Velocities and accelerations come from a smoothing
spline of the poses (:meth:`ski_pin.engine.trajectory.Trajectory.from_samples`).
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ski_pin._tables import checked_series, read_series, split_unit
from ski_pin.engine.trajectory import Trajectory
from ski_pin.exceptions import TrajectoryFormatError

__all__ = ["DEFAULT_SMOOTHING", "Measurements", "POSE_COLUMNS"]

POSE_COLUMNS = ("t", "x", "y", "z", "alpha", "beta", "gamma")
#: Default smoothing of the pose spline (``make_smoothing_spline``'s lam, in
#: s^3): small enough to keep a 5 Hz motion, large enough that millimetre
#: noise does not reach the accelerations as metres per second squared.
DEFAULT_SMOOTHING = 1e-9


@dataclass(frozen=True)
class Measurements:
    """A measured motion of one mechanism.

    Attributes
    ----------
    time
        ``(N,)`` [s], strictly increasing.
    pose
        ``(N, 6)`` end-effector poses [m, rad] (``docs/formats.md``).
    forces
        ``(N, n_act)`` measured actuator forces [N, N m] in ``actuators`` order.
    actuators
        The actuator names of the columns.
    actuator_positions
        ``(N, n_act)`` measured actuator coordinates [m, rad], or ``None``.
    smoothing
        The pose spline's smoothing (``None``: interpolating cubic spline).
    name
        Where the data came from.
    """

    time: NDArray[np.float64]
    pose: NDArray[np.float64]
    forces: NDArray[np.float64]
    actuators: tuple[str, ...]
    actuator_positions: NDArray[np.float64] | None = None
    smoothing: float | None = DEFAULT_SMOOTHING
    name: str = "measurements"
    trajectory: Trajectory = field(init=False, repr=False)

    def __post_init__(self) -> None:
        n_act = len(self.actuators)
        t, arrays = checked_series(self.time, {"pose": self.pose}, 6, min_samples=4)
        _, forces = checked_series(t, {"forces": self.forces}, n_act)
        object.__setattr__(self, "time", t)
        object.__setattr__(self, "pose", arrays["pose"])
        object.__setattr__(self, "forces", forces["forces"])
        if self.actuator_positions is not None:
            _, pos = checked_series(
                t, {"actuator_positions": self.actuator_positions}, n_act
            )
            object.__setattr__(self, "actuator_positions", pos["actuator_positions"])
        traj = Trajectory.from_samples(t, self.pose, self.smoothing, name=self.name)
        object.__setattr__(self, "trajectory", traj)

    def __len__(self) -> int:
        return self.time.shape[0]

    @classmethod
    def from_arrays(
        cls,
        time: ArrayLike,
        pose: ArrayLike,
        forces: ArrayLike,
        actuators: Sequence[str],
        actuator_positions: ArrayLike | None = None,
        smoothing: float | None = DEFAULT_SMOOTHING,
        name: str = "measurements",
    ) -> Measurements:
        """The same as the constructor, from any array-likes."""
        return cls(
            np.asarray(time, dtype=float),
            np.asarray(pose, dtype=float),
            np.asarray(forces, dtype=float),
            tuple(actuators),
            None
            if actuator_positions is None
            else np.asarray(actuator_positions, float),
            smoothing,
            name,
        )

    @classmethod
    def from_csv(
        cls,
        path: str | Path,
        actuators: Sequence[str],
        smoothing: float | None = DEFAULT_SMOOTHING,
    ) -> Measurements:
        """Read a measurement CSV for a mechanism with ``actuators``.

        Raises :class:`TrajectoryFormatError` naming the file, line and column.
        """
        path = Path(path)
        try:
            with path.open(newline="") as f:
                header = next(csv.reader(f), [])
        except OSError as exc:
            raise TrajectoryFormatError(str(path), None, None, f"cannot be read: {exc}")
        names = [split_unit(h)[0] for h in header]
        if names[: len(POSE_COLUMNS)] != list(POSE_COLUMNS):
            raise TrajectoryFormatError(
                str(path), 1, None,
                f"the header must start with {','.join(POSE_COLUMNS)}, got "
                f"{','.join(header[: len(POSE_COLUMNS)])}",
            )  # fmt: skip
        rest = names[len(POSE_COLUMNS) :]
        wanted = set(actuators) | {f"{a}_position" for a in actuators}
        for k, n in enumerate(rest):
            if n not in wanted:
                raise TrajectoryFormatError(
                    str(path), 1, header[len(POSE_COLUMNS) + k],
                    f"unknown column; the actuators are {', '.join(actuators)} "
                    "(a force column each, optionally <actuator>_position)",
                )  # fmt: skip
        missing = [a for a in actuators if a not in rest]
        if missing:
            raise TrajectoryFormatError(
                str(path), 1, None,
                f"no force column for {', '.join(missing)} (one per actuator)",
            )  # fmt: skip
        data = read_series(path, header)
        col = {n: k for k, n in enumerate(names)}
        forces = data[:, [col[a] for a in actuators]]
        positions = None
        if all(f"{a}_position" in col for a in actuators):
            positions = data[:, [col[f"{a}_position"] for a in actuators]]
        return cls(
            data[:, 0],
            data[:, 1:7],
            forces,
            tuple(actuators),
            positions,
            smoothing,
            path.stem,
        )

    def to_csv(self, path: str | Path) -> Path:
        """Write the file :meth:`from_csv` reads (units in the headers)."""
        from ski_pin._tables import write_table

        units = {"t": "s", "x": "m", "y": "m", "z": "m"}
        cols = [f"{c}[{units.get(c, 'rad')}]" for c in POSE_COLUMNS]
        cols += list(self.actuators)
        blocks = [self.time[:, None], self.pose, self.forces]
        if self.actuator_positions is not None:
            cols += [f"{a}_position" for a in self.actuators]
            blocks.append(self.actuator_positions)
        return write_table(path, cols, np.hstack(blocks))
