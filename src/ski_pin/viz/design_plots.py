"""Figures of the design studies: workspace, sizing, design sweeps, compliance.

Agg backend, files only; like :mod:`ski_pin.viz.plots`, they read results and
compute nothing.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

import numpy as np
from numpy.typing import NDArray

from ski_pin.exceptions import InputError
from ski_pin.viz.plots import legend_below, pyplot, save_figure

__all__ = [
    "AXIS_LABELS",
    "compliance_plot",
    "design_plot",
    "sizing_plot",
    "workspace_plot",
]


#: Axis labels, with units, of the workspace maps' axes.
AXIS_LABELS = {
    "x": "x [m]",
    "y": "y [m]",
    "z": "z [m]",
    "alpha": "alpha [deg]",
    "beta": "beta [deg]",
    "gamma": "gamma [deg]",
}


def workspace_plot(path: Path, title: str, wm) -> list[dict[str, str]]:
    """Heatmaps of a 2-D workspace map: condition number and static skier force.

    Unreachable cells are blank; contour lines are drawn on both maps.
    """
    plt = pyplot()
    if len(wm.axes) != 2:
        raise InputError("workspace_plot draws 2-D maps; fix a third axis")
    ax_vals = [
        np.degrees(v) if a in ("alpha", "beta", "gamma") else v
        for a, v in zip(wm.axes, wm.values)
    ]
    X, Y = np.meshgrid(ax_vals[0], ax_vals[1], indexing="ij")
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.6))
    for ax, data, label in (
        (
            axes[0],
            np.log10(wm.condition_number),
            "log10 condition number (scaled actuation Jacobian)",
        ),
        (axes[1], wm.peak_force, "peak |u| of L1-L4 under the static skier load [N]"),
    ):
        masked = np.ma.masked_invalid(data)
        mesh = ax.pcolormesh(X, Y, masked, shading="auto", cmap="viridis")
        if np.ma.count(masked) > 3:
            cs = ax.contour(X, Y, masked, colors="white", linewidths=0.7)
            # Every other level labelled: neighbours' labels overlapped.
            ax.clabel(cs, cs.levels[::2], fontsize=7)
        fig.colorbar(mesh, ax=ax, label=label)
        ax.set_xlabel(AXIS_LABELS[wm.axes[0]])
        ax.set_ylabel(AXIS_LABELS[wm.axes[1]])
        ax.set_title(label.split(" (")[0].split(" under")[0])
    return save_figure(fig, path, title)


def sizing_plot(
    path: Path,
    title: str,
    result,
    ratings=None,
) -> list[dict[str, str]]:
    """Force against speed of each actuator over a motion, with its ratings.

    ``result`` is an inverse-dynamics result; ``ratings`` per actuator (peak
    force, continuous force, speed and power) draw the envelope: the peak
    force and speed limits, the power hyperbola F v = P and the continuous
    force; points outside it are over the rating.
    """
    plt = pyplot()
    u = np.abs(result.actuator_forces)
    v = np.abs(result.state.actuator_velocities)
    names = result.actuator_names
    units = result.actuator_units or ("N",) * len(names)
    fig, axes = plt.subplots(2, 3, figsize=(13, 7), squeeze=False)
    for k, ax in enumerate(axes.ravel()[: len(names)]):
        unit = units[k].replace("*", "·")
        vunit = "rad/s" if units[k] == "N*m" else "m/s"
        ax.plot(v[:, k], u[:, k], ".", ms=2, color="tab:blue", label="the motion")
        if ratings is not None:
            r = ratings[k]
            vs = np.linspace(1e-6, r.speed, 200)
            envelope = np.minimum(r.force, r.power / vs)
            ax.plot(vs, envelope, color="tab:red", label="rating: peak F, P = F v")
            ax.vlines(r.speed, 0, envelope[-1], color="tab:red")
            if r.continuous_force is not None:
                ax.axhline(
                    r.continuous_force,
                    color="tab:orange",
                    ls="--",
                    label="continuous F",
                )
            ax.set_xlim(0, 1.1 * max(r.speed, v[:, k].max()))
            ax.set_ylim(0, 1.1 * max(r.force, u[:, k].max()))
        ax.set_title(names[k])
        ax.set_xlabel(f"|speed| [{vunit}]")
        ax.set_ylabel(f"|{'torque' if unit != 'N' else 'force'}| [{unit}]")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7, loc="upper right")
    return save_figure(fig, path, title)


def design_plot(
    path: Path,
    title: str,
    member_share: Mapping[str, NDArray[np.float64]],
    utilisation_time: NDArray[np.float64],
    utilisation: Mapping[str, NDArray[np.float64]],
    frequencies_hz: NDArray[np.float64],
    spectrum: tuple[NDArray[np.float64], NDArray[np.float64]],
) -> list[dict[str, str]]:
    """Three panels: who sets the plate's compliance, member stresses, frequencies.

    ``member_share`` maps a member to ``(6,)`` fractions per direction (x, y,
    z, rx, ry, rz); ``utilisation`` a member to ``(N,)`` stress / yield over
    ``utilisation_time`` [s]; ``spectrum`` is (frequency [Hz], power) of the
    motion's pose accelerations, drawn against the natural frequencies.
    """
    plt = pyplot()
    fig, (a1, a2, a3) = plt.subplots(1, 3, figsize=(16, 4.5))
    names = ("x", "y", "z", "rx", "ry", "rz")
    bottom = np.zeros(6)
    for member, share in member_share.items():
        a1.bar(names, share * 100.0, bottom=bottom, label=member)
        bottom += share * 100.0
    a1.set_title("share of each member in the plate's compliance")
    a1.set_ylabel("share of the complementary energy [%]")
    a1.set_xlabel("direction of the unit load at E")
    a1.set_ylim(0, 100)
    a1.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2)
    for member, u in utilisation.items():
        a2.plot(utilisation_time, 100.0 * u, label=member)
    a2.set_title("member stress over the motion (von Mises)")
    a2.set_ylabel("stress / yield strength [%]")
    a2.set_xlabel("time [s]")
    a2.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2)
    freq, power = spectrum
    top = max(float(np.max(frequencies_hz)) * 1.3, float(freq[-1]) if len(freq) else 1)
    a3.semilogy(
        freq[1:], np.maximum(power[1:], 1e-300), label="motion (acceleration power)"
    )
    for k, f in enumerate(frequencies_hz):
        a3.axvline(
            f, color="tab:red", ls="--", lw=1, label="natural" if k == 0 else None
        )
    a3.set_xscale("log")
    a3.set_xlim(max(float(freq[1]) if len(freq) > 1 else 0.1, 0.05), top)
    a3.set_title("natural frequencies of the leg on its bars")
    a3.set_xlabel("frequency [Hz]")
    # Each pose axis's power divided by its own total, then summed: m/s^2
    # and rad/s^2 are never added.
    a3.set_ylabel("pose-acceleration power, each axis / its total [1]")
    a3.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2)
    for a in (a1, a2, a3):
        a.grid(alpha=0.3)
    return save_figure(fig, path, title)


def compliance_plot(
    path: Path,
    title: str,
    compliance: NDArray[np.float64],
    reference: NDArray[np.float64] | None = None,
    reference_label: str = "Exudyn beams",
) -> list[dict[str, str]]:
    """The plate's compliance ellipses: translation and rotation, three planes.

    Each ellipse is the displacement of frame E under a unit force (or
    moment) turning in that plane: the image of the unit circle under the
    2x2 block of the ``(6, 6)`` compliance. ``reference`` is drawn dashed
    over it (another model's compliance).
    """
    plt = pyplot()
    fig, axes = plt.subplots(2, 3, figsize=(13, 8))
    t = np.linspace(0.0, 2.0 * np.pi, 181)
    circle = np.array([np.cos(t), np.sin(t)])
    blocks = (
        (0, 1e9, "translation under 1 kN", "um"),
        (3, 1e6, "rotation under 1 N m", "urad"),
    )
    planes = ((0, 1), (0, 2), (1, 2))
    names = ("x", "y", "z")
    handles: list = []
    for row, (start, scale, what, unit) in enumerate(blocks):
        for col, (i, j) in enumerate(planes):
            ax = axes[row, col]
            idx = [start + i, start + j]
            for C, style, label in (
                (compliance, "-", "compliance module"),
                (reference, "--", reference_label),
            ):
                if C is None:
                    continue
                e = scale * np.asarray(C)[np.ix_(idx, idx)] @ circle
                (h,) = ax.plot(e[0], e[1], style, lw=1.6, label=label)
                if row == 0 and col == 0:
                    handles.append(h)
            ax.set_aspect("equal", adjustable="datalim")
            ax.set_xlabel(f"{'r' if start else ''}{names[i]} [{unit}]")
            ax.set_ylabel(f"{'r' if start else ''}{names[j]} [{unit}]")
            ax.set_title(f"{what}, {names[i]}{names[j]} plane", fontsize=9)
            ax.grid(alpha=0.3)
    legend_below(fig, handles, [h.get_label() for h in handles], ncol=2)
    return save_figure(fig, path, title)
