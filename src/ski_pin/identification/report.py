"""Markdown reports of an identification and of a calibration."""

from __future__ import annotations

import numpy as np

from ski_pin.identification.calibration import Calibration
from ski_pin.identification.fit import Identification
from ski_pin.identification.measurements import Measurements

__all__ = ["calibration_markdown", "identification_markdown"]


def identification_markdown(idf: Identification, m: Measurements) -> str:
    """``identification.md``: fit quality, base parameters, friction, bodies."""
    rms = np.sqrt(np.mean(m.forces**2, axis=0))
    lines = [
        f"# Identification: {m.name}",
        "",
        f"{len(m)} samples over {m.time[-1] - m.time[0]:.4g} s; "
        f"{len(idf.beta)} base parameters (of {idf.base.n_full} inertial "
        f"parameters); condition number {idf.condition_number:.4g} of the weighted, "
        "column-normalised regression matrix.",
        "",
        "| actuator | RMS force | fit residual (RMS) | share |",
        "|---|---|---|---|",
    ]
    for k, a in enumerate(idf.actuators):
        lines.append(
            f"| {a} | {rms[k]:.4g} | {idf.fit_residual[k]:.4g} | "
            f"{100 * idf.fit_residual[k] / max(rms[k], 1e-300):.3g} % |"
        )
    if idf.physical_mismatch is not None:
        lines += [
            "",
            "The physically consistent full set reproduces the base parameters to "
            f"{idf.physical_mismatch:.3g} standard deviations (RMS, correlations "
            "included); `identified.toml` carries it.",
        ]
    lines += ["", "## Base parameters", "", "| name | value | std | relative std |"]
    lines.append("|---|---|---|---|")
    for _, r in idf.base_parameters.iterrows():
        lines.append(
            f"| `{r['name']}` | {r['value']:.6g} | {r['std']:.3g} | "
            f"{100 * r['relative_std']:.3g} % |"
        )
    fr = idf.friction
    if fr is not None:
        lines += [
            "",
            "## Friction (viscous [N s/m, N m s/rad], Coulomb and offset [N, N m])",
            "",
            "| actuator | viscous | Coulomb | offset |",
            "|---|---|---|---|",
        ]
        for _, r in fr.iterrows():
            lines.append(
                f"| {r['actuator']} | {r['viscous']:.4g} +/- {r['viscous_std']:.2g} | "
                f"{r['coulomb']:.4g} +/- {r['coulomb_std']:.2g} | "
                f"{r['offset']:.4g} +/- {r['offset_std']:.2g} |"
            )
    lines += [
        "",
        "Parameters outside the base set do not move the actuators on this motion "
        "(or only in the combinations above): the physical set keeps them near "
        "the nominal values. Figures: `identification_fit.png`, "
        "`identification_residuals.png`.",
        "",
    ]
    return "\n".join(lines)


def calibration_markdown(cal: Calibration) -> str:
    """``calibration.md``: the lengths, their spread and the identifiability."""
    lines = [
        "# Geometric calibration",
        "",
        f"{len(cal.residual)} poses; RMS residual of L1-L4 "
        f"{1e6 * cal.rms_residual_m:.3g} um; Jacobian rank {cal.rank} of "
        f"{len(cal.geometry)} (singular values "
        + ", ".join(f"{x:.3g}" for x in cal.singular_values)
        + ").",
        "",
        "| length | start (drawing) [m] | calibrated [m] | change [mm] | std [mm] |",
        "|---|---|---|---|---|",
    ]
    for k, v in cal.geometry.items():
        d = cal.start[k]
        lines.append(
            f"| {k} | {d:.6g} | {v:.6g} | {1e3 * (v - d):+.4g} | "
            f"{1e3 * cal.std[k]:.3g} |"
        )
    if cal.unidentifiable:
        lines += [
            "",
            "These combinations cannot be told apart on these poses (they stay at "
            "the drawing's values): " + "; ".join(f"`{u}`" for u in cal.unidentifiable),
        ]
    lines += [
        "",
        "Poses that would add most to the weakest direction (x, y, z [m], alpha, "
        "beta, gamma [rad]):",
        "",
        *[f"- {np.array2string(p, precision=4)}" for p in cal.suggested_poses],
        "",
    ]
    return "\n".join(lines)
