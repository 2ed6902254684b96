"""The controllability table read out: crossover, findings, Markdown, files.

Every sentence and number here is read from
:func:`ski_pin.validation.controllability.degradation`'s table.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ski_pin.exceptions import InputError
from ski_pin.validation.controllability import (
    CONVENTIONAL,
    LOADED_RMS_LINEAR_N,
    LOADED_RMS_ROTARY_NM,
    MASS_ERROR,
)
from ski_pin.viz.plots import controllability_plot

__all__ = [
    "Crossover",
    "crossover",
    "findings",
    "report_section",
    "summary_markdown",
    "table_markdown",
    "write_outputs",
]


@dataclass(frozen=True)
class Crossover:
    """Where the conventional model's degradation passes the mass error's.

    Attributes
    ----------
    measure
        The column compared (``pose_error_rms_m`` or ``feedback_share``).
    time_scale
        The slowest time scale (largest ``s``) at which the conventional
        model's increase over the full model exceeds the ``mass_error``
        model's, or ``None`` if it never does in the table.
    increases
        Time scale -> (conventional increase, mass-error increase).
    """

    measure: str
    time_scale: float | None
    increases: dict[float, tuple[float, float]]


def crossover(table: pd.DataFrame, measure: str = "pose_error_rms_m") -> Crossover:
    """The time scale above whose speed the paper's effect beats mass error.

    Compares, at each time scale where neither run diverged, the increase of
    ``measure`` over the full model's for the conventional model and for
    ``mass_error``; returns the slowest time scale at which the
    conventional one is larger.
    """
    need = {"full", CONVENTIONAL, "mass_error"}
    if not need <= set(table["model"]):
        raise InputError(f"crossover needs the models {sorted(need)} in the table")
    inc: dict[float, tuple[float, float]] = {}
    for s, grp in table.groupby("time_scale"):
        by = grp.set_index("model")
        if by.loc[list(need), "diverged"].any():
            continue
        base = float(by.loc["full", measure])
        inc[float(s)] = (
            float(by.loc[CONVENTIONAL, measure]) - base,
            float(by.loc["mass_error", measure]) - base,
        )
    hits = [s for s, (c, m) in inc.items() if c > m]
    return Crossover(measure, max(hits) if hits else None, dict(sorted(inc.items())))


def write_outputs(
    table: pd.DataFrame, out: Path, motion_name: str, figure: bool = True
) -> list[Path]:
    """``controllability.csv``, ``.png`` and ``.md`` into the folder ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    written = [out / "controllability.csv"]
    table.to_csv(written[0], index=False)
    if figure:
        controllability_plot(
            out / "controllability.png",
            f"Controllability degradation: {motion_name}",
            table,
        )
        written.append(out / "controllability.png")
    (out / "controllability.md").write_text(summary_markdown(table, motion_name))
    written.append(out / "controllability.md")
    return written


def _fmt_share(x: float) -> str:
    return "n/a" if not np.isfinite(x) else f"{100 * x:.3g} %"


def table_markdown(table: pd.DataFrame) -> str:
    """The table as Markdown: errors [mm, deg], the feedback share [%]."""
    lines = [
        "| model | s | plate error max [mm] | RMS [mm] | angle max [deg] | "
        "feedback share (actuator) | peak force [N] | peak moment [N m] | run |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for _, r in table.iterrows():
        run = f"diverged: {r['diverged_reason']}" if r["diverged"] else "complete"
        lines.append(
            f"| {r['model']} | {r['time_scale']:g} | "
            f"{1e3 * r['pose_error_max_m']:.3g} | {1e3 * r['pose_error_rms_m']:.3g} | "
            f"{math.degrees(r['angle_error_max_rad']):.3g} | "
            f"{_fmt_share(r['feedback_share'])} ({r['feedback_share_actuator']}) | "
            f"{r['peak_force_N']:.4g} | {r['peak_moment_Nm']:.4g} | {run} |"
        )
    return "\n".join(lines)


def findings(table: pd.DataFrame) -> list[str]:
    """The analysis in sentences, each number read from ``table``."""
    out: list[str] = []
    ok = table[~table["diverged"]]
    by = {(r["model"], r["time_scale"]): r for _, r in table.iterrows()}
    scales = sorted(table["time_scale"].unique(), reverse=True)
    if "full" in set(table["model"]):
        full = ok[ok["model"] == "full"]
        if len(full):
            out.append(
                f"The full model's plate error stays at or below "
                f"{1e3 * full['pose_error_max_m'].max():.3g} mm over time scales "
                f"{', '.join(f'{s:g}' for s in full['time_scale'])}."
            )
    if {"full", "pd_only"} <= set(table["model"]):
        parts = []
        for s in scales:
            f, p = by.get(("full", s)), by.get(("pd_only", s))
            if f is None or p is None:
                continue
            tag = " (diverged)" if p["diverged"] else ""
            parts.append(
                f"s = {s:g}: {1e3 * p['pose_error_max_m']:.3g} mm{tag} against "
                f"{1e3 * f['pose_error_max_m']:.3g} mm"
            )
        out.append(
            "PD alone (no feedforward), plate error max: " + "; ".join(parts) + "."
        )
    if {"full", CONVENTIONAL} <= set(table["model"]):
        parts = []
        for s in scales:
            f, c = by.get(("full", s)), by.get((CONVENTIONAL, s))
            if f is None or c is None:
                continue
            parts.append(
                f"s = {s:g}: error RMS {1e3 * c['pose_error_rms_m']:.3g} mm against "
                f"{1e3 * f['pose_error_rms_m']:.3g} mm, feedback share "
                f"{_fmt_share(c['feedback_share'])} against "
                f"{_fmt_share(f['feedback_share'])}"
            )
        out.append(
            "The conventional model against the full one: " + "; ".join(parts) + "."
        )
    if {"full", CONVENTIONAL, "mass_error"} <= set(table["model"]):
        for measure, what in (
            ("pose_error_rms_m", "the plate's RMS error"),
            ("feedback_share", "the feedback share"),
        ):
            c = crossover(table, measure)
            if c.time_scale is None:
                out.append(
                    f"On {what}, the conventional model's degradation never exceeds "
                    f"that of a {100 * MASS_ERROR:g} % mass error at the time scales "
                    "run: the paper's effect is smaller than ordinary parameter "
                    "uncertainty there."
                )
            else:
                out.append(
                    f"On {what}, the conventional model's degradation first exceeds "
                    f"a {100 * MASS_ERROR:g} % mass error's at s = {c.time_scale:g} "
                    f"(motion {1 / c.time_scale:g} times faster than the paper's "
                    "200 s one)."
                )
    return out


def summary_markdown(table: pd.DataFrame, motion_name: str) -> str:
    """``controllability.md``: the table, the findings and what it cannot show."""
    return "\n".join(
        [
            f"# Controllability degradation: {motion_name}",
            "",
            "Both legs in closed loop on the MuJoCo plant (1 kHz control, plant "
            "at 2 kHz): feedforward from each model at the reference plus the "
            "same PD on the actuator errors. Feedback share: RMS of the PD force "
            "over RMS of the total, the largest over the actuators that carry "
            f"load (RMS above {LOADED_RMS_LINEAR_N:g} N or "
            f"{LOADED_RMS_ROTARY_NM:g} N m).",
            "",
            table_markdown(table),
            "",
            *[f"- {f}" for f in findings(table)],
            "",
            "The plant is MuJoCo built from the same parameters as the models, "
            "so the full model's residual error is the loop's own (tick hold, "
            "weld softness, the PD); the comparison between models is what this "
            "measures, not a machine's behaviour.",
            "",
        ]
    )


def report_section(
    out: Path, params, quick: bool, progress: bool, figures: dict
) -> dict:
    """The validation report's controllability entry; CSV and PNG into ``out``.

    ``quick``: :data:`~ski_pin.validation.controllability.QUICK_TIME_SCALES`
    and the shortened window; otherwise the default table.
    """
    from ski_pin.validation import controllability as ctl

    table = ctl.degradation(
        "paper",
        ctl.QUICK_TIME_SCALES if quick else ctl.DEFAULT_TIME_SCALES,
        window=ctl.QUICK_WINDOW_S if quick else None,
        params=params,
        progress=progress,
    )
    table.to_csv(out / "controllability.csv", index=False)
    png = out / "controllability.png"
    figures[png.name] = controllability_plot(
        png, "Controllability degradation: paper motion, both legs, MuJoCo plant", table
    )
    return {
        "variant": "quick" if quick else "default",
        "motion": "paper",
        "plant": "MuJoCo from the same parameters, RK4, "
        f"{ctl.PLANT_STEPS_PER_TICK} steps a {1e3 / ctl.CONTROL_RATE_HZ:g} ms tick, "
        f"welds solref {list(ctl.PLANT_SOLREF)}",
        "gains": {"kp": list(ctl.DEFAULT_GAINS.kp), "kd": list(ctl.DEFAULT_GAINS.kd)},
        "mass_error": ctl.MASS_ERROR,
        "rows": table.to_dict("records"),
        "crossover": {
            m: crossover(table, m).time_scale
            for m in ("pose_error_rms_m", "feedback_share")
        },
        "findings": findings(table),
    }
