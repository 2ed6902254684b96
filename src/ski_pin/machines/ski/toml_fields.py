"""Checked fields of the ski machine's TOML files: numbers, tables, lengths.

Every error names the dotted key (``geometry.rod_length``) and the rule it
breaks; a length that looks like millimetres says so.
"""

from __future__ import annotations

import contextlib
import math
from typing import Any, Iterator, Mapping

import numpy as np
from numpy.typing import NDArray

from ski_pin.exceptions import ParameterError

__all__ = [
    "MAX_LENGTH",
    "Problems",
    "check_inertia",
    "check_keys",
    "finite",
    "inertia_matrix",
    "length",
    "number",
    "numbers",
    "positive",
    "table",
]


def positive(field: str, value: float) -> None:
    """Refuse a value that is not a finite number > 0."""
    if not (math.isfinite(value) and value > 0.0):
        raise ParameterError(field, value, "must be a finite number > 0")


def finite(field: str, value: float) -> None:
    """Refuse a value that is not finite."""
    if not math.isfinite(value):
        raise ParameterError(field, value, "must be finite")


#: Longest plausible length of the machine [m]: beyond it a value was
#: almost surely written in millimetres.
MAX_LENGTH = 20.0


def length(field: str, value: float) -> None:
    """A plausible length in metres; a hint when it looks like millimetres."""
    if abs(value) > MAX_LENGTH:
        raise ParameterError(
            field,
            value,
            f"is {value:g} m, beyond the machine's size ({MAX_LENGTH:g} m): "
            f"lengths are in metres; in millimetres this would be "
            f"{value / 1000:g} m",
        )


def table(data: Mapping[str, Any], key: str, where: str) -> Mapping[str, Any]:
    """The sub-table ``key`` of ``data``; refused when missing or not a table."""
    if key not in data:
        raise ParameterError(f"{where}{key}", None, "is missing")
    value = data[key]
    if not isinstance(value, Mapping):
        raise ParameterError(f"{where}{key}", value, "must be a table")
    return value


def check_keys(
    table: Mapping[str, Any],
    allowed: set[str],
    where: str,
    required: set[str] | None = None,
) -> None:
    """Refuse unknown keys, and missing ``required`` ones (default: all)."""
    for key in table:
        if key not in allowed:
            raise ParameterError(
                f"{where}.{key}",
                table[key],
                f"unknown key; allowed keys are {sorted(allowed)}",
            )
    missing = sorted((allowed if required is None else required) - set(table))
    if missing and where == "file":
        raise ParameterError(
            "file",
            None,
            f"has no [{'], ['.join(missing)}] table(s); a parameter file needs "
            f"[{'], ['.join(sorted(required if required is not None else allowed))}]"
            " (ski-pin params --dump FILE writes a complete one to edit)",
        )
    for key in missing:
        raise ParameterError(f"{where}.{key}", None, "is missing")


def number(table: Mapping[str, Any], key: str, where: str) -> float:
    """The number at ``key``; refused when it is not one."""
    value = table[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f"{where}.{key}", value, "must be a number")
    return float(value)


def numbers(
    table: Mapping[str, Any], key: str, where: str, n: int
) -> tuple[float, ...]:
    """The list of ``n`` numbers at ``key``; refused otherwise."""
    value = table[key]
    if (
        not isinstance(value, list)
        or len(value) != n
        or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value)
    ):
        raise ParameterError(f"{where}.{key}", value, f"must be a list of {n} numbers")
    return tuple(float(v) for v in value)


def inertia_matrix(six: tuple[float, ...]) -> NDArray[np.float64]:
    """``(3, 3)`` of ``(Ixx, Iyy, Izz, Ixy, Ixz, Iyz)`` [kg m^2]."""
    ixx, iyy, izz, ixy, ixz, iyz = six
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


def check_inertia(field: str, six: tuple[float, ...]) -> None:
    """A physical inertia: 6 finite numbers, positive definite, triangle inequality."""
    if len(six) != 6 or not all(math.isfinite(x) for x in six):
        raise ParameterError(
            field, six, "needs 6 finite numbers Ixx, Iyy, Izz, Ixy, Ixz, Iyz"
        )
    principal = np.linalg.eigvalsh(inertia_matrix(six))
    if principal.min() <= 0:
        raise ParameterError(
            field, six, f"must be positive definite (principal moments {principal})"
        )
    a, b, c = principal
    if c > a + b + 1e-12 * c:
        raise ParameterError(
            field, six, f"violates the triangle inequality (principal {principal})"
        )


class Problems:
    """Every parameter error of a file, collected section by section."""

    def __init__(self) -> None:
        self.errors: list[ParameterError] = []

    @contextlib.contextmanager
    def section(self) -> Iterator[None]:
        """A block whose ParameterError is recorded, not raised."""
        try:
            yield
        except ParameterError as exc:
            self.errors.append(exc)

    def raise_if_any(self) -> None:
        """Raise the one error recorded, or one that lists them all."""
        if len(self.errors) == 1:
            raise self.errors[0]
        if self.errors:
            raise ParameterError(
                "file",
                None,
                f"{len(self.errors)} problems: "
                + "; ".join(str(e) for e in self.errors),
            )
