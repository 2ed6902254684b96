"""Actuator friction: viscous, Coulomb and offset terms per drive.

``[friction.<actuator>]`` tables (``docs/formats.md``), as
:func:`ski_pin.identification.fit` writes them: the force the drive
loses, ``viscous v + coulomb tanh(v / velocity_scale) + offset`` [N or N m]
at actuator speed ``v``, added to the rigid model's force to get what the
drive must deliver.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np
from numpy.typing import NDArray

from ski_pin.exceptions import ParameterError
from ski_pin.machines.ski.ratings import ACTUATOR_NAMES
from ski_pin.machines.ski.toml_fields import check_keys, finite, number
from ski_pin.machines.ski.toml_fields import table as sub_table

__all__ = ["Friction", "VELOCITY_SCALE", "friction_forces", "parse_friction"]

#: Velocity scale of the Coulomb term's tanh [m/s or rad/s].
VELOCITY_SCALE = 1e-3
_KEYS = {"viscous", "coulomb", "offset"}


@dataclass(frozen=True)
class Friction:
    """Friction of one actuator.

    Attributes
    ----------
    viscous
        [N s/m] (L1-L4) or [N m s/rad] (pitch, steer), >= 0.
    coulomb
        [N] or [N m], >= 0.
    offset
        A constant force [N] or [N m] (sensor offset, unmodelled preload).
    """

    actuator: str
    viscous: float
    coulomb: float
    offset: float = 0.0

    def __post_init__(self) -> None:
        where = f"friction.{self.actuator}"
        for k in ("viscous", "coulomb", "offset"):
            finite(f"{where}.{k}", getattr(self, k))
        for k in ("viscous", "coulomb"):
            if getattr(self, k) < 0:
                raise ParameterError(f"{where}.{k}", getattr(self, k), "must be >= 0")


def friction_forces(
    friction: tuple[Friction, ...] | None, velocities: NDArray[np.float64]
) -> NDArray[np.float64]:
    """``(N, 6)`` friction forces at actuator velocities ``(N, 6)`` [N, N m]."""
    v = np.asarray(velocities, dtype=float)
    out = np.zeros_like(v)
    for f in friction or ():
        k = ACTUATOR_NAMES.index(f.actuator)
        out[:, k] = (
            f.viscous * v[:, k]
            + f.coulomb * np.tanh(v[:, k] / VELOCITY_SCALE)
            + f.offset
        )
    return out


def parse_friction(table: Mapping[str, Any]) -> tuple[Friction, ...]:
    """Friction from ``[friction.<actuator>]`` tables (any subset of actuators)."""
    check_keys(table, set(ACTUATOR_NAMES), "friction", required=set())
    out = []
    for name in ACTUATOR_NAMES:
        if name not in table:
            continue
        entry = sub_table(table, name, "friction.")
        where = f"friction.{name}"
        check_keys(entry, _KEYS, where, required={"viscous", "coulomb"})
        out.append(Friction(name, **{k: number(entry, k, where) for k in entry}))
    return tuple(out)
