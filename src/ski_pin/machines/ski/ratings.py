"""Actuator ratings: rated force, continuous force, speed and power per drive.

Ratings come from ``[ratings.<actuator>]`` tables, in the parameters or in a
file of their own (``docs/formats.md``); ``data/example_ratings.toml`` ships
plausible catalogue drives to size against.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

import tomllib

from ski_pin.exceptions import ParameterError
from ski_pin.machines.ski.toml_fields import check_keys, number, positive
from ski_pin.machines.ski.toml_fields import table as sub_table

__all__ = [
    "ACTUATOR_NAMES",
    "Rating",
    "example_ratings_path",
    "parse_ratings",
    "read_ratings",
]

#: Actuator names, in the order used everywhere (docs/machine.md).
ACTUATOR_NAMES: tuple[str, ...] = ("L1", "L2", "L3", "L4", "pitch", "steer")


@dataclass(frozen=True)
class Rating:
    """Rated capacity of one actuator (for sizing margins).

    Attributes
    ----------
    force
        Rated force [N] (L1-L4) or torque [N m] (pitch, steer) at the joint.
    speed
        Rated speed [m/s or rad/s] at the joint.
    power
        Rated mechanical power [W].
    continuous_force
        Rated continuous (RMS) force or torque [N or N m], or ``None``.
    """

    actuator: str
    force: float
    speed: float
    power: float
    continuous_force: float | None = None

    def __post_init__(self) -> None:
        for name in ("force", "speed", "power", "continuous_force"):
            if getattr(self, name) is not None:
                positive(f"ratings.{self.actuator}.{name}", getattr(self, name))


def parse_ratings(table: Mapping[str, Any]) -> tuple[Rating, ...]:
    """Ratings from ``[ratings.<actuator>]`` tables, one per actuator."""
    check_keys(table, set(ACTUATOR_NAMES), "ratings")
    out = []
    for name in ACTUATOR_NAMES:
        entry = sub_table(table, name, "ratings.")
        where = f"ratings.{name}"
        check_keys(
            entry, _RATING_KEYS, where, required=_RATING_KEYS - {"continuous_force"}
        )
        out.append(Rating(name, **{k: number(entry, k, where) for k in entry}))
    return tuple(out)


_RATING_KEYS = {"force", "continuous_force", "speed", "power"}


def read_ratings(path: str | Path) -> tuple[Rating, ...]:
    """Actuator ratings from a TOML file of ``[ratings.<actuator>]`` tables.

    Keys: ``force``, optional ``continuous_force``, ``speed``, ``power``
    (``docs/formats.md``); errors name the key.
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise ParameterError("file", str(path), f"cannot be read: {exc}") from exc
    if "ratings" not in data:
        raise ParameterError("ratings", str(path), "the file has no [ratings] tables")
    return parse_ratings(data["ratings"])


def example_ratings_path() -> Path:
    """The example ratings shipped with ski_pin (``data/example_ratings.toml``)."""
    return Path(str(resources.files("ski_pin.machines.ski") / "data")) / (
        "example_ratings.toml"
    )
