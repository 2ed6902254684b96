"""End-effector tasks with a subset of the pose, for machines with fewer freedoms.

A planar linkage's end point moves in a plane (``task="xy"``), a
translational platform in space (``"xyz"``), a Schoenflies platform adds a
turn about the vertical (``"xyz+yaw"``). A task names the components of the
end effector's motion that are prescribed; the mechanism decides the rest.

Components, as rows of the end effector's world twist ``[v; w]``:

- ``x``, ``y``, ``z``: the frame origin's world position [m] (velocity
  [m/s], classical acceleration [m/s^2]);
- ``roll``, ``pitch``, ``yaw``: rotations about the world x, y, z axes.
  Their velocity and acceleration are the world angular velocity's and
  acceleration's components [rad/s, rad/s^2]; their position is the pose
  vector's angle of that rank (``alpha``, ``beta``, ``gamma``, R = Rx Ry Rz),
  which is the rotation about that world axis when the mechanism holds the
  other two angles at zero (a Schoenflies platform's yaw). Prescribe
  angles only on such mechanisms, or give the whole pose (no task).

``task=None`` (or ``"pose"``) is the whole 6D pose with its XYZ Euler
angles, as everywhere else in the engine.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ski_pin.exceptions import InputError

__all__ = ["COMPONENTS", "Task", "as_task", "task_targets"]

#: The components a task may name, in twist-row order.
COMPONENTS: tuple[str, ...] = ("x", "y", "z", "roll", "pitch", "yaw")


@dataclass(frozen=True)
class Task:
    """The prescribed components of the end effector's motion.

    Attributes
    ----------
    spec
        As given (``"xy"``, ``"xyz+yaw"`` ...), or ``"pose"``.
    rows
        Their rows in the world twist ``[vx, vy, vz, wx, wy, wz]``, in the
        order the task names them (the columns of the task's arrays).
    """

    spec: str
    rows: tuple[int, ...]

    @property
    def full(self) -> bool:
        """Whether the task is the whole pose (Euler angles, the default)."""
        return self.spec == "pose"

    @property
    def names(self) -> tuple[str, ...]:
        """The components, in column order."""
        return tuple(COMPONENTS[r] for r in self.rows)

    def __len__(self) -> int:
        return len(self.rows)


def as_task(spec: str | Task | None) -> Task:
    """Parse a task: letters of ``xyz`` then ``+``-joined angle names.

    ``"xy"``, ``"xyz"``, ``"xz+pitch"``, ``"xyz+yaw"``, ``"yaw"``; ``None`` or
    ``"pose"`` for the whole pose. A component named twice, or an unknown
    one, is refused with the valid names.
    """
    if isinstance(spec, Task):
        return spec
    if spec is None or spec == "pose":
        return Task("pose", tuple(range(6)))
    if not isinstance(spec, str) or not spec.strip():
        raise InputError(
            f"task must be a string such as 'xy' or 'xyz+yaw', got {spec!r}"
        )
    parts = [p.strip() for p in spec.split("+")]
    rows: list[int] = []
    names: list[str] = []
    for k, part in enumerate(parts):
        if part in COMPONENTS[3:]:
            names.append(part)
        elif k == 0 and part and set(part) <= set("xyz"):
            names.extend(part)
        else:
            raise InputError(
                f"task {spec!r}: {part!r} is not a component; use letters of "
                "'xyz' first, then '+roll', '+pitch' or '+yaw' (e.g. 'xyz+yaw')"
            )
    for name in names:
        if COMPONENTS.index(name) in rows:
            raise InputError(f"task {spec!r} names {name!r} twice")
        rows.append(COMPONENTS.index(name))
    return Task(spec, tuple(rows))


def task_targets(
    task: Task,
    position: ArrayLike,
    velocity: ArrayLike | None,
    acceleration: ArrayLike | None,
) -> tuple[NDArray[np.float64], ...]:
    """The task's arrays ``(N, k)`` checked, zero derivatives by default."""
    k = len(task)
    p = np.atleast_2d(np.asarray(position, dtype=float))
    if p.ndim != 2 or p.shape[1] != k:
        raise InputError(
            f"task {task.spec!r} has {k} components ({', '.join(task.names)}): "
            f"its positions must have shape ({k},) or (N, {k}), got "
            f"{np.shape(position)}"
        )
    out = [p]
    for name, x in (("velocities", velocity), ("accelerations", acceleration)):
        a = np.zeros_like(p) if x is None else np.atleast_2d(np.asarray(x, dtype=float))
        if a.shape != p.shape:
            raise InputError(
                f"task {task.spec!r}: {name} must have the positions' shape "
                f"{p.shape}, got {a.shape}"
            )
        out.append(a)
    for name, a in zip(("positions", "velocities", "accelerations"), out):
        bad = np.argwhere(~np.isfinite(a))
        if bad.size:
            i, j = bad[0]
            raise InputError(
                f"task {task.spec!r}: {name} at sample {i}, component "
                f"{task.names[j]!r} is not finite ({a[i, j]})"
            )
    return tuple(out)
