"""Figures of an identification: measured against predicted, residuals."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from ski_pin.viz.plots import pyplot, save_figure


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
    plt = pyplot()
    n = len(names)
    fig, axes = plt.subplots(
        (n + 2) // 3, 3, figsize=(14, 3.2 * ((n + 2) // 3)), squeeze=False
    )
    for k, ax in enumerate(axes.ravel()):
        if k >= n:
            ax.set_visible(False)
            continue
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
    plt = pyplot()
    n = len(names)
    fig, axes = plt.subplots(
        (n + 2) // 3, 3, figsize=(14, 3.0 * ((n + 2) // 3)), squeeze=False
    )
    for k, ax in enumerate(axes.ravel()):
        if k >= n:
            ax.set_visible(False)
            continue
        ax.hist(residuals[:, k], bins=50)
        ax.set_title(
            f"{names[k]}: RMS {np.sqrt(np.mean(residuals[:, k] ** 2)):.3g} {units[k]}"
        )
        ax.set_xlabel(f"measured - fitted [{units[k]}]")
        ax.set_ylabel("samples")
        ax.grid(alpha=0.3)
    return save_figure(fig, path, title)
