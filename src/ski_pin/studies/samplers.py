"""Designs to evaluate: grids, Latin hypercubes, tolerance Monte Carlo, Saltelli.

A sampler returns a list of designs, each a mapping from TOML key to value
(:func:`ski_pin.machines.ski.variation.vary` applies it). Ranges are
``{key: (low, high)}`` in the key's own unit (m, kg, rad, ...).
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

from ski_pin.exceptions import InputError

__all__ = [
    "TOLERANCE_KEYS",
    "check_ranges",
    "grid",
    "keys_of",
    "latin_hypercube",
    "salib_problem",
    "saltelli",
    "tolerances",
]

Ranges = Mapping[str, tuple[float, float]]
Design = dict[str, float]

#: The keys a tolerance study perturbs by default: every joint position and
#: length of the leg's geometry [m].
TOLERANCE_KEYS: tuple[str, ...] = (
    "geometry.rod_length",
    "geometry.platform_half_size",
    "geometry.cylinder_top_offset",
    "geometry.rail_height",
    "geometry.cylinder_base_y",
    "geometry.cylinder_base_z",
    "geometry.plate_height",
)


def check_ranges(ranges: Ranges) -> list[tuple[str, float, float]]:
    """``[(key, low, high)]``, or a clear error for an empty or reversed range."""
    if not ranges:
        raise InputError("a study needs at least one parameter range")
    out = []
    for key, bounds in ranges.items():
        try:
            lo, hi = (float(b) for b in bounds)
        except (TypeError, ValueError) as exc:
            raise InputError(
                f"parameter {key!r}: the range must be (low, high), got {bounds!r}"
            ) from exc
        if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
            raise InputError(
                f"parameter {key!r}: the range ({lo}, {hi}) needs finite low < high"
            )
        out.append((key, lo, hi))
    return out


def grid(ranges: Ranges, levels: int | Mapping[str, int] = 3) -> list[Design]:
    """Every combination of ``levels`` evenly spaced values per parameter."""
    rs = check_ranges(ranges)
    counts = [
        int(levels[k]) if isinstance(levels, Mapping) else int(levels) for k, *_ in rs
    ]
    if any(c < 2 for c in counts):
        raise InputError(f"grid levels must be >= 2 per parameter, got {counts}")
    axes = [np.linspace(lo, hi, c) for (_, lo, hi), c in zip(rs, counts)]
    mesh = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(rs))
    return [{k: float(v) for (k, *_), v in zip(rs, row)} for row in mesh]


def latin_hypercube(ranges: Ranges, n: int, seed: int = 0) -> list[Design]:
    """``n`` designs of a Latin hypercube over the ranges (scipy's ``qmc``)."""
    from scipy.stats import qmc

    rs = check_ranges(ranges)
    if int(n) < 1:
        raise InputError(f"latin_hypercube needs n >= 1, got {n}")
    unit = qmc.LatinHypercube(d=len(rs), seed=seed).random(int(n))
    lo = np.array([r[1] for r in rs])
    hi = np.array([r[2] for r in rs])
    values = qmc.scale(unit, lo, hi)
    return [{k: float(v) for (k, *_), v in zip(rs, row)} for row in values]


def tolerances(
    nominal: Mapping[str, float],
    sigma: float | Mapping[str, float],
    n: int,
    seed: int = 0,
) -> list[Design]:
    """``n`` Monte Carlo samples of manufacturing errors about ``nominal``.

    ``nominal`` maps each perturbed key to its nominal value; ``sigma`` is one
    standard deviation for all of them or one per key (same unit as the key,
    m for the geometry). Errors are normal and independent.
    """
    if int(n) < 1:
        raise InputError(f"tolerances needs n >= 1, got {n}")
    keys = list(nominal)
    s = np.array(
        [float(sigma[k]) if isinstance(sigma, Mapping) else float(sigma) for k in keys]
    )
    if np.any(~np.isfinite(s)) or np.any(s < 0):
        raise InputError(f"sigma must be finite and >= 0, got {sigma!r}")
    rng = np.random.default_rng(seed)
    base = np.array([float(nominal[k]) for k in keys])
    draws = base + rng.standard_normal((int(n), len(keys))) * s
    return [dict(zip(keys, map(float, row))) for row in draws]


def saltelli(ranges: Ranges, n: int, seed: int = 0) -> list[Design]:
    """Saltelli's designs for Sobol indices (SALib), ``n (d + 2)`` of them.

    Keep their order: :func:`ski_pin.studies.sensitivity.sobol_indices` needs
    the results in the order of these designs (the ``sample_index`` column).
    """
    from SALib.sample import sobol as sobol_sample

    rs = check_ranges(ranges)
    if int(n) < 2 or int(n) & (int(n) - 1):
        raise InputError(f"saltelli needs n a power of 2 (>= 2), got {n}")
    problem = salib_problem(ranges)
    values = sobol_sample.sample(problem, int(n), calc_second_order=False, seed=seed)
    return [{k: float(v) for (k, *_), v in zip(rs, row)} for row in values]


def salib_problem(ranges: Ranges) -> dict:
    """SALib's problem description of the ranges."""
    rs = check_ranges(ranges)
    return {
        "num_vars": len(rs),
        "names": [k for k, *_ in rs],
        "bounds": [[lo, hi] for _, lo, hi in rs],
    }


def keys_of(designs: Sequence[Design]) -> list[str]:
    """The keys the designs vary, in first-seen order."""
    seen: dict[str, None] = {}
    for d in designs:
        seen.update(dict.fromkeys(d))
    return list(seen)
