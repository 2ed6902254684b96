"""Plots of design studies: Pareto front, parallel coordinates, Sobol, tolerances."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from ski_pin.viz.plots import pyplot, save_figure

__all__ = [
    "MAXIMISED",
    "parallel_plot",
    "pareto_mask",
    "pareto_plot",
    "sobol_plot",
    "tolerance_plot",
]

#: Metrics where more is better (the rest are minimised).
MAXIMISED = frozenset({"coverage", "first_frequency_hz", "rating_margin"})


def pareto_mask(values: np.ndarray, maximise: Sequence[bool]) -> np.ndarray:
    """Which rows of ``values (n, k)`` no other row dominates."""
    v = np.where(np.asarray(maximise), -values, values)  # all minimised
    n = v.shape[0]
    keep = np.ones(n, dtype=bool)
    for i in range(n):
        dominated = np.all(v <= v[i], axis=1) & np.any(v < v[i], axis=1)
        keep[i] = not dominated.any()
    return keep


def _valid(df, columns: Sequence[str]):
    ok = (df["error_class"] == "").to_numpy().copy()
    for c in columns:
        ok = ok & np.isfinite(df[c].to_numpy(dtype=float))
    return df[ok]


def pareto_plot(path: Path, title: str, df, x: str, y: str) -> list[dict[str, str]]:
    """Every design in the plane of two metrics, its Pareto front marked."""
    plt = pyplot()
    good = _valid(df, (x, y))
    fig, ax = plt.subplots(figsize=(7, 5.5))
    vals = good[[x, y]].to_numpy(dtype=float)
    front = pareto_mask(vals, [x in MAXIMISED, y in MAXIMISED])
    ax.scatter(vals[:, 0], vals[:, 1], s=14, c="tab:gray", label="design")
    f = vals[front]
    order = np.argsort(f[:, 0])
    ax.plot(f[order, 0], f[order, 1], "o-", color="tab:red", label="Pareto front")
    ax.set_xlabel(f"{x} ({'max' if x in MAXIMISED else 'min'})")
    ax.set_ylabel(f"{y} ({'max' if y in MAXIMISED else 'min'})")
    failed = len(df) - len(good)
    ax.set_title(f"{len(good)} designs ({failed} without a value)", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return save_figure(fig, path, title)


def parallel_plot(
    path: Path, title: str, df, columns: Sequence[str], colour: str
) -> list[dict[str, str]]:
    """Parallel coordinates: each design a line over its parameters and metrics.

    Each axis runs from its column's minimum (0) to its maximum (1), printed
    under it; the lines are coloured by ``colour``.
    """
    plt = pyplot()
    good = _valid(df, list(columns) + [colour])
    fig, ax = plt.subplots(figsize=(max(8, 1.6 * len(columns)), 5))
    data = good[list(columns)].to_numpy(dtype=float)
    lo, hi = data.min(axis=0), data.max(axis=0)
    norm = (data - lo) / np.where(hi > lo, hi - lo, 1.0)
    c = good[colour].to_numpy(dtype=float)
    cmap = plt.get_cmap("viridis")
    cn = (c - c.min()) / (c.max() - c.min()) if c.max() > c.min() else c * 0
    for row, k in zip(norm, cn):
        ax.plot(range(len(columns)), row, color=cmap(k), alpha=0.6, lw=1)
    ax.set_xticks(range(len(columns)))
    # Long keys (geometry.rod_length) split at their dots and turned, so
    # that neighbouring labels do not overlap.
    ax.set_xticklabels(
        [
            f"{n.replace('.', chr(10))}\n[{a:.3g}, {b:.3g}]"
            for n, a, b in zip(columns, lo, hi)
        ],
        fontsize=7,
        rotation=30,
        ha="right",
    )
    ax.set_ylabel("position in the column's range (0 = min, 1 = max)")
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(c.min(), c.max()))
    fig.colorbar(sm, ax=ax, label=colour)
    ax.grid(alpha=0.3)
    return save_figure(fig, path, title)


def sobol_plot(path: Path, title: str, indices) -> list[dict[str, str]]:
    """First-order and total Sobol indices, one panel a metric."""
    plt = pyplot()
    metrics = list(dict.fromkeys(indices["metric"]))
    fig, axes = plt.subplots(1, len(metrics), figsize=(4.5 * len(metrics), 4.5))
    axes = np.atleast_1d(axes)
    for ax, m in zip(axes, metrics):
        sub = indices[indices["metric"] == m]
        x = np.arange(len(sub))
        ax.bar(x - 0.2, sub["S1"], 0.4, yerr=sub["S1_conf"], label="S1 (first order)")
        ax.bar(x + 0.2, sub["ST"], 0.4, yerr=sub["ST_conf"], label="ST (total)")
        ax.set_xticks(x)
        ax.set_xticklabels(sub["parameter"], rotation=30, ha="right", fontsize=7)
        ax.set_title(m, fontsize=9)
        ax.set_ylabel("Sobol index [-]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    return save_figure(fig, path, title)


def tolerance_plot(path: Path, title: str, df) -> list[dict[str, str]]:
    """The pose error's histogram per axis over the Monte Carlo samples."""
    plt = pyplot()
    cols = [c for c in df.columns if c.startswith("pose_error_")]
    good = _valid(df, cols)
    fig, axes = plt.subplots(2, 3, figsize=(12, 6.5))
    scale = max((float(good[c].abs().max()) for c in cols), default=0.0)
    for ax, c in zip(axes.ravel(), cols):
        v = good[c].to_numpy(dtype=float)
        if len(v) and np.abs(v).max() <= 1e-9 * max(scale, 1e-300):
            # Round-off of a coordinate the errors do not move: no histogram
            # of 1e-13 noise, and no offset label to overlap.
            ax.text(0.5, 0.5, "not moved by these errors\n(round-off only)",
                    ha="center", va="center", transform=ax.transAxes)  # fmt: skip
            ax.set_xticks([])
            ax.set_title(c.replace("pose_error_", "").rsplit("_", 1)[0], fontsize=9)
            continue
        ax.hist(v, bins=max(5, min(40, len(v) // 5)), color="tab:blue", alpha=0.8)
        p95 = float(np.percentile(v, 95)) if len(v) else 0.0
        ax.axvline(p95, color="tab:red", ls="--", label=f"95 %: {p95:.3g}")
        unit = c.rsplit("_", 1)[1]
        ax.set_xlabel(f"worst |error| over the motion [{unit}]")
        ax.set_ylabel("samples")
        ax.set_title(c.replace("pose_error_", "").rsplit("_", 1)[0], fontsize=9)
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    return save_figure(fig, path, title)
