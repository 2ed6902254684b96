"""Tables: reading and writing time-series CSV files, checking time series.

Every CSV that ski_pin reads has a header line naming its columns; every CSV
it writes names the unit of each column in the header (``pinocchio_L1[N]``),
see ``docs/formats.md``. Reading errors name the file, the line and the
column; time-series errors name the array, the sample and its time.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ski_pin.exceptions import InputError, TrajectoryFormatError

#: SI units a column header may name in brackets (``t[s]``, ``L1[N]``).
SI_UNITS = {"s", "m", "rad", "N", "N m", "N*m", "N·m", "Nm", "m/s", "rad/s"}
#: Units that are likely slips, with the factor to SI and the SI unit.
_SLIPS = {"mm": (1e-3, "m"), "cm": (1e-2, "m"), "deg": (math.pi / 180, "rad"),
          "ms": (1e-3, "s"), "kN": (1e3, "N"), "N mm": (1e-3, "N m")}  # fmt: skip


def split_unit(header: str) -> tuple[str, str | None]:
    """``"L1[N]"`` -> ``("L1", "N")``; ``"x"`` -> ``("x", None)``."""
    h = header.strip()
    if h.endswith("]") and "[" in h:
        name, unit = h[:-1].split("[", 1)
        return name.strip(), unit.strip()
    return h, None


def check_unit(path: str | Path, header: str) -> None:
    """Refuse a header unit that is not SI, with the conversion it needs."""
    name, unit = split_unit(header)
    if unit is None or unit in SI_UNITS:
        return
    if unit in _SLIPS:
        factor, si = _SLIPS[unit]
        raise TrajectoryFormatError(
            str(path),
            1,
            name,
            f"is in {unit}; ski-pin reads SI units: give {name}[{si}] "
            f"(multiply by {factor:g})",
        )
    raise TrajectoryFormatError(
        str(path), 1, name, f"unit {unit!r} is not one of {sorted(SI_UNITS)}"
    )


def read_series(
    path: str | Path,
    columns: Sequence[str],
    min_samples: int = 4,
    time_first: bool = True,
) -> NDArray[np.float64]:
    """Read a CSV of numbers with exactly ``columns`` as header, time first.

    Returns ``(N, len(columns))``. Blank lines are skipped; the first column
    must increase strictly. Raises :class:`TrajectoryFormatError` naming the
    file, line and column of the first problem.
    """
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
    names = [split_unit(h)[0] for h in header]
    if names != [split_unit(c)[0] for c in columns]:
        raise TrajectoryFormatError(
            str(path),
            1,
            None,
            f"header must be {','.join(columns)} (SI units in brackets allowed, "
            f"t[s],x[m],...), got {','.join(header)}",
        )
    for h in header:
        check_unit(path, h)
    values: list[list[float]] = []
    for lineno, row in enumerate(rows[1:], start=2):
        if not row or all(not c.strip() for c in row):
            continue
        if len(row) != len(columns):
            raise TrajectoryFormatError(
                str(path),
                lineno,
                None,
                f"expected {len(columns)} fields, got {len(row)}",
            )
        rec = []
        for col, cell in zip(columns, row):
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
        if time_first and values and rec[0] <= values[-1][0]:
            raise TrajectoryFormatError(
                str(path),
                lineno,
                columns[0],
                f"time {rec[0]!r} is not after the previous {values[-1][0]!r}",
            )
        values.append(rec)
    if len(values) < min_samples:
        raise TrajectoryFormatError(
            str(path),
            None,
            None,
            f"needs at least {min_samples} samples, got {len(values)}",
        )
    return np.array(values)


def write_table(
    path: str | Path,
    columns: Sequence[str],
    table: NDArray[np.float64],
    overwrite: bool = True,
) -> Path:
    """Write ``table (N, len(columns))`` as CSV with full precision.

    ``columns`` should carry units (``t[s]``, ``L1[N]``). With
    ``overwrite=False`` an existing file raises ``FileExistsError``.
    """
    path = Path(path)
    if path.exists() and not overwrite:
        raise FileExistsError(f"{path} exists; pass overwrite=True to replace it")
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savetxt(
        path,
        np.asarray(table, dtype=float),
        delimiter=",",
        header=",".join(columns),
        comments="",
        fmt="%.17g",
    )
    return path


def checked_series(
    time: ArrayLike,
    series: Mapping[str, object],
    width: int,
    min_samples: int = 1,
) -> tuple[NDArray[np.float64], dict[str, NDArray[np.float64]]]:
    """Validate a time series: ``time (N,)`` and each array ``(N, width)``.

    Returns the arrays as float. Raises :class:`InputError` naming the array,
    the first bad sample and its time: wrong shape, non-finite values, or
    times that do not increase strictly.
    """
    t = np.asarray(time, dtype=float)
    if t.ndim != 1 or t.size < min_samples:
        raise InputError(
            f"time must have shape (N,), N >= {min_samples}; got {np.shape(time)}"
        )
    out = {}
    for name, value in series.items():
        a = np.asarray(value, dtype=float)
        if a.shape != (t.size, width):
            raise InputError(
                f"{name} must have shape ({t.size}, {width}) to match time; "
                f"got {a.shape}"
            )
        out[name] = a
    if not np.isfinite(np.concatenate([t, *(a.ravel() for a in out.values())])).all():
        for name, a in (("time", t[:, None]), *out.items()):
            bad = ~np.isfinite(a.reshape(t.size, -1)).all(axis=1)
            if np.any(bad):
                i = int(np.argmax(bad))
                raise InputError(f"{name} is not finite at sample {i} (t = {t[i]!r})")
    if t.size > 1:
        dt = np.diff(t)
        if not (dt > 0).all():
            i = int(np.argmax(dt <= 0)) + 1
            raise InputError(
                f"time must be strictly increasing; sample {i} has "
                f"t = {float(t[i])!r} s after {float(t[i - 1])!r} s"
            )
    return t, out


def text_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    """Aligned plain-text lines: every column as wide as its widest cell.

    Columns are separated by two spaces, so no two numbers ever run together
    (``7.394e-19 5.833e-20``); the first column is left-aligned, the others
    right-aligned.
    """
    width = [max(len(str(r[k])) for r in [header, *rows]) for k in range(len(header))]

    def line(cells):
        return "  ".join(
            str(c).ljust(w) if k == 0 else str(c).rjust(w)
            for k, (c, w) in enumerate(zip(cells, width))
        ).rstrip()

    return [line(header), *(line(r) for r in rows)]
