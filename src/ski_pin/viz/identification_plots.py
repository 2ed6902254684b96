"""Figures of an identification: measured against predicted, residuals."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from ski_pin.viz.plots import pyplot, save_figure

__all__ = ["fit_plot", "residual_histogram"]


def _panels(n: int, height: float):
    """A figure of three panels a row for ``n`` actuators (spares hidden)."""
    plt = pyplot()
    rows = (n + 2) // 3
    fig, axes = plt.subplots(rows, 3, figsize=(14, height * rows), squeeze=False)
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    return fig, axes.ravel()[:n]


def fit_plot(
    path: Path,
    title: str,
    time: NDArray[np.float64],
    measured: NDArray[np.float64],
    predicted: NDArray[np.float64],
    names: Sequence[str],
    units: Sequence[str],
) -> list[dict[str, str]]:
    """One panel per actuator: the measured force and the identified model's."""
    fig, axes = _panels(len(names), 3.2)
    for k, ax in enumerate(axes):
        ax.plot(time, measured[:, k], lw=0.8, label="measured")
        ax.plot(time, predicted[:, k], lw=0.8, ls="--", label="identified model")
        ax.set_title(names[k])
        ax.set_xlabel("time [s]")
        ax.set_ylabel(f"force [{units[k]}]")
        ax.grid(alpha=0.3)
        if k == 0:
            ax.legend(fontsize=8)
    return save_figure(fig, path, title)


def residual_histogram(
    path: Path,
    title: str,
    residuals: NDArray[np.float64],
    names: Sequence[str],
    units: Sequence[str],
) -> list[dict[str, str]]:
    """Histograms of measured minus fitted force, per actuator."""
    fig, axes = _panels(len(names), 3.0)
    for k, ax in enumerate(axes):
        ax.hist(residuals[:, k], bins=50)
        ax.set_title(
            f"{names[k]}: RMS {np.sqrt(np.mean(residuals[:, k] ** 2)):.3g} {units[k]}"
        )
        ax.set_xlabel(f"measured - fitted [{units[k]}]")
        ax.set_ylabel("samples")
        ax.grid(alpha=0.3)
    return save_figure(fig, path, title)
