"""The validation report in markdown, from the study's summary."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ski_pin.machines.ski.parameters import ACTUATOR_NAMES
from ski_pin.validation.controllability_report import table_markdown
from ski_pin.validation.metrics import NEGLIGIBLE_PEAK

__all__ = ["cosimulation_lines", "headline", "report_markdown"]


def headline(summary: dict) -> dict:
    """The engine-agreement figures of a summary (worst over motions and legs).

    A column whose reference peak is below :data:`NEGLIGIBLE_PEAK` is left
    out (its relative error measures round-off; the tables print it n/a).
    """
    worst_force = worst_moment = 0.0
    units = summary.get("actuator_units", {})
    for m in summary["motions"].values():
        for leg in m["legs"].values():
            pv = leg["pinocchio_vs_mujoco"]
            e, peaks = pv["peak_normalised_error"], pv.get("peak_force", {})

            def counted(n):
                return peaks.get(n, np.inf) >= NEGLIGIBLE_PEAK[units.get(n, "N")]

            forces = [e[n] for n in ("L1", "L2", "L3", "L4") if counted(n)]
            moments = [e[n] for n in ("pitch", "steer") if counted(n)]
            worst_force = max([worst_force, *forces])
            worst_moment = max([worst_moment, *moments])
    return {
        "max_peak_normalised_force_error_vs_mujoco": worst_force,
        "max_peak_normalised_moment_error_vs_mujoco": worst_moment,
        "comparison": "engine agreement: Pinocchio and MuJoCo on the same model "
        "and kinematic state (checks the equations, not the model)",
    }


#: A column whose reference peak is below this gets no relative error: its
#: percentage would measure round-off [N for forces, N m for torques].


def _row(*cells: object) -> str:
    """One markdown table row."""
    return "| " + " | ".join(str(c) for c in cells) + " |"


def _header(*columns: str) -> list[str]:
    """A markdown table's header row and separator."""
    return [_row(*columns), "|" + "---|" * len(columns)]


def _per_actuator(
    name: str,
    side: str,
    *rest: str,
    errors: dict,
    peaks: dict | None = None,
    units: dict | None = None,
) -> str:
    """A row of errors per actuator, after its labels.

    Where the reference peak is below :data:`NEGLIGIBLE_PEAK` the cell shows
    the peak instead of a percentage of it.
    """
    cells = []
    for n in ACTUATOR_NAMES:
        unit = (units or {}).get(n, "N")
        if peaks is not None and peaks[n] < NEGLIGIBLE_PEAK[unit]:
            cells.append(f"n/a (peak {peaks[n]:.2g} {unit})")
        else:
            cells.append(_fmt(errors[n]))
    return _row(name, side, *rest, *cells)


def _fmt(x: float) -> str:
    if abs(x) < 1e-14:  # round-off: a relative error of 1e-12 % or less
        return "0"
    return f"{100 * x:.2e}%" if x < 1e-3 else f"{100 * x:.3g}%"


def report_markdown(s: dict) -> str:
    """``report.md`` of a validation summary."""
    h = s["headline"]
    units = s["actuator_units"]
    v = s.get("versions", {})
    lines = [
        "# ski_pin validation report",
        "",
        f"Machine: {s['machine']}. Parameters of this run: "
        f"[{s.get('parameters_file', 'parameters.toml')}]"
        f"({s.get('parameters_file', 'parameters.toml')}). Engines: "
        + ", ".join(f"{k} {val}" for k, val in v.items())
        + ".",
        "",
        f"Error measure: {s['error_measure']}. A column whose reference peak is "
        "below 1 N (or 0.01 N*m) gets no percentage: it would measure round-off.",
        "",
        "The report has four parts: (a) engine agreement, (b) independent checks, "
        "(c) the paper's claims with a verdict each, (d) design figures.",
        "",
        "## (a) Engine agreement: Pinocchio against MuJoCo on the same model",
        "",
        "Both engines get the same parameters and ski_pin's own kinematic state. "
        "Their agreement checks the equations of motion, the closures and the "
        "two model builders; it cannot validate the model itself (the "
        "geometry and masses are partly assumed, docs/machine.md), and it is "
        "not comparable with the paper's model-against-Adams errors (part c).",
        "",
        *_header("figure", "Pinocchio against MuJoCo"),
        _row(
            "force error, peak-normalised (worst of L1-L4)",
            _fmt(h["max_peak_normalised_force_error_vs_mujoco"]),
        ),
        _row(
            "moment error, peak-normalised (worst of pitch, steer)",
            _fmt(h["max_peak_normalised_moment_error_vs_mujoco"]),
        ),
        "",
        "## Pinocchio against MuJoCo, per motion and actuator",
        "",
        *_header("motion", "leg", *ACTUATOR_NAMES),
    ]
    for name, m in s["motions"].items():
        for side, leg in m["legs"].items():
            e = leg["pinocchio_vs_mujoco"]["peak_normalised_error"]
            peaks = leg["pinocchio_vs_mujoco"]["peak_force"]
            lines.append(_per_actuator(name, side, errors=e, peaks=peaks, units=units))
    lines += [
        "",
        "## Term ablation (error of each reduced model against the full one)",
        "",
        "The seed blames its 9.25-9.61% deviation on the missing angular-momentum "
        "balance of the end-effector subsystem (`no_end_effector_rotation`).",
        "",
        *_header("motion", "leg", "variant", *ACTUATOR_NAMES),
    ]
    for name, m in s["motions"].items():
        for side, leg in m["legs"].items():
            peaks = leg["pinocchio_vs_mujoco"]["peak_force"]
            for label, e in leg["ablation"].items():
                lines.append(
                    _per_actuator(name, side, label, errors=e, peaks=peaks, units=units)
                )
    lines += [
        "",
        "## Forward co-simulation (our forces + PD)",
        "",
        "Both engines are driven by ski_pin's inverse-dynamics forces plus a PD on "
        "the actuator errors. Pinocchio RK4 uses exact (Baumgarte-stabilised) "
        "closures, so its error is the model + controller part; MuJoCo's excess "
        "over it would be the softness of its welds (impedance 0.9999, the most "
        "MuJoCo allows) if a softer run (impedance 0.999, 10x the leak) shows an "
        "error about 10x larger: the last row of each motion says whether it "
        "does. A run whose plate leaves the reference by more than 5 cm or "
        "10 deg is marked **diverged**, and no conclusion rests on it.",
        "",
        *_header(
            "motion",
            "leg",
            "engine",
            "max position error",
            "max angle error",
            "closure",
        ),
    ]
    lines += cosimulation_lines(s["motions"])
    lines += [
        "",
        "## Compliance: the compatible split of the redundant reactions",
        "",
        "The rigid model leaves 3 closure reactions per leg free (min-norm split). "
        "The elastic bars (PRU rods, cylinder barrel and piston rod, "
        "Euler-Bernoulli) fix them by compatibility.",
        "",
    ]
    for name, m in s["motions"].items():
        for side, leg in m["legs"].items():
            cp = leg.get("compliance")
            if not cp:
                continue
            d = cp["plate_deflection_peak"]
            lines += [
                f"### {name}, {side} leg",
                "",
                f"Peak plate deflection: x {d['x_mm']:.3g} mm, y {d['y_mm']:.3g} mm, "
                f"z {d['z_mm']:.3g} mm; rotations {d['rx_mrad']:.3g}, "
                f"{d['ry_mrad']:.3g}, {d['rz_mrad']:.3g} mrad.",
                "",
                *_header(
                    "weld",
                    "component",
                    "min-norm peak",
                    "compliant peak",
                    "max change",
                ),
            ]
            for weld, comps in cp["redundant_reactions"].items():
                for k, v in comps.items():
                    if v["max_change"] > 1e-9 * max(1.0, v["min_norm_peak"]):
                        lines.append(
                            f"| {weld} | {k} | {v['min_norm_peak']:.4g} | "
                            f"{v['compliant_peak']:.4g} | {v['max_change']:.4g} |"
                        )
            g = cp["geometric_correction"]
            fc = g["force_correction_peak_normalised"]
            lines += [
                "",
                f"Geometric iteration ({g['samples']} samples, "
                f"{g['iterations']} iterations): actuator-force correction "
                + ", ".join(f"{k} {_fmt(v)}" for k, v in fc.items())
                + ".",
                "",
            ]
    lines += ["", "## Workspace (x-z maps, first leg)", ""]
    for key, w in s.get("workspace", {}).items():
        lines.append(
            f"- {key}: {100 * w['reachable_fraction']:.0f}% of the grid reachable, "
            f"max condition number {w['max_condition_number']:.3g}, max static "
            f"actuator force {w['max_static_force_N']:.4g} N"
        )
    if s.get("sizing"):
        lines += [
            "",
            "## Actuator sizing (carving with skier load)",
            "",
            *_header(
                "motion",
                "actuator",
                "peak F",
                "RMS F",
                "peak speed",
                "peak power [W]",
                "positive work [J]",
            ),
        ]
        for key, rows in s["sizing"].items():
            for name, a in rows.items():
                unit = units[name]
                vunit = "rad/s" if unit == "N*m" else "m/s"
                lines.append(
                    f"| {key} | {name} | {a['peak_force']:.4g} {unit} | "
                    f"{a['rms_force']:.4g} {unit} | {a['peak_speed']:.3g} {vunit} | "
                    f"{a['peak_power']:.3g} | {a['positive_work']:.3g} |"
                )
                if "motor_torque_peak" in a:
                    lines.append(
                        f"| {key} | pitch motor (500:1) | "
                        f"{a['motor_torque_peak']:.3g} N*m | | "
                        f"{a['motor_speed_peak']:.3g} rad/s | | |"
                    )
    lines += _design_lines(s.get("design_findings") or {})
    lines += ["", "## Figures", ""]
    lines += [f"![{f}]({f})" for f in s["figures"]]
    if s.get("replay"):
        lines += [
            "",
            f"Replay of the motion (open in a browser, no server): "
            f"[{s['replay']}]({s['replay']})",
        ]
    lines += [
        "",
        "## (b) Independent checks: the equations against physics and a second "
        "implementation (no measured machine)",
        "",
        "Checks of the model against routes that do not share its code: the "
        "power balance of every motion (actuator power + load power = d(energy)"
        "/dt), virtual work at static poses, closed forms (a four-bar, beam "
        "formulas, the Stewart platform's plate compliance J^-1 diag(L/EA) "
        "J^-T), the complementary-energy minimum and Clapeyron's theorem of the "
        "compliant split, and a discretised flexible model of the leg (see "
        "docs/validation.md; the test suite runs them). This run adds a second "
        "implementation of the elastic legs in a finite-element engine, built "
        "from the same description: like part (a) it verifies equations (the "
        "compliance module's, with its quadrature), not the model, whose "
        "assumptions both implementations share:",
        *_exudyn_lines((s.get("model_validation") or {}).get("exudyn")),
        "",
        "## (c) The paper's claims",
        "",
        *_header("claim", "paper", "ours", "verdict", "reason"),
    ]
    lines += [
        _row(c["claim"], c["paper"], c["ours"], f"**{c['verdict']}**", c["reason"])
        for c in s.get("seed_claims", [])
    ]
    lines += _controllability_lines(s.get("controllability"))
    lines += ["", "## This run"]
    if "throughput" in s:
        rate = s["throughput"]["rigid_inverse_dynamics_leg_samples_per_s"]
        lines += [
            "",
            f"ski_pin in this run: rigid inverse dynamics with every joint reaction "
            f"at {rate / 1e3:.1f} k leg-samples/s, {rate / 2e3:.1f} kHz for the "
            f"12-DOF machine ({s['throughput']['note']}).",
        ]
    lines += ["", f"Elapsed: {s['elapsed_s']:.1f} s.", ""]
    return "\n".join(_in_sections(lines))


#: Where each block of the report goes: (section, order, new heading).
_SECTIONS = {
    "## (a) Engine agreement": ("a", 0, None),
    "## Pinocchio against MuJoCo, per motion": ("a", 1, "### Per motion and actuator"),
    "## Forward co-simulation": ("a", 2, "### Forward co-simulation (our forces + PD)"),
    "## (b) Independent checks": ("b", 0, None),
    "## (c) The paper's claims": ("c", 0, None),
    "## Term ablation": (
        "c", 1, "### Term ablation (each reduced model against the full one)"
    ),
    "## Controllability degradation": (
        "c", 2, "### Controllability degradation (closed loop, MuJoCo plant)"
    ),
    "## Design findings": ("d", 0, "### Stiffness, stresses and natural frequencies"),
    "## Compliance": ("d", 1, "### The compatible split of the redundant reactions"),
    "## Workspace": ("d", 2, "### Workspace (x-z maps, first leg)"),
    "## Actuator sizing": ("d", 3, "### Actuator sizing (carving with skier load)"),
    "## Figures": ("e", 0, None),
    "## This run": ("f", 0, None),
}  # fmt: skip


def cosimulation_lines(motions: dict) -> list[str]:
    """The co-simulation table's rows (a diverged split gets no figures)."""
    lines: list[str] = []
    for name, m in motions.items():
        for side, leg in m["legs"].items():
            fs = leg.get("forward_simulation")
            if not fs:
                continue
            p = fs["pinocchio_rk4"]
            if "failed" in p:
                lines.append(
                    f"| {name} | {side} | Pinocchio RK4 | failed: {p['failed']} | | |"
                )
            else:
                lines.append(
                    f"| {name} | {side} | Pinocchio RK4 | "
                    f"{p['max_position_error_m']:.2e} m "
                    f"| {p['max_angle_error_deg']:.2e} deg "
                    f"| drift {p['max_closure_drift_m']:.1e} m |"
                )
            for label in ("mujoco_tight", "mujoco_soft"):
                r = fs[label]
                mark = " **diverged**" if r.get("diverged") else ""
                lines.append(
                    f"| {name} | {side} | {label}{mark} | "
                    f"{r['max_position_error_m']:.2e} m | "
                    f"{r['max_angle_error_deg']:.2e} deg | "
                    f"weld gap {r['max_weld_gap_m']:.1e} m |"
                )
            d = fs["mujoco_error_split"]
            if d.get("conclusion", "").startswith("not concluded"):
                # No figure from a diverged run: the cells say so, no number.
                lines.append(
                    f"| {name} | {side} | MuJoCo error split | - | - | "
                    f"{d['conclusion']} |"
                )
                continue
            lines.append(
                f"| {name} | {side} | MuJoCo error split | softness "
                f"{d['softness_part_m']:.2e} m, model + PD "
                f"{d['model_and_controller_part_m']:.2e} m | soft/tight error "
                f"ratio {d['soft_to_tight_error_ratio']:.3g} (leak ratio "
                f"{d['soft_to_tight_leak_ratio']:.3g}) | "
                f"{d.get('conclusion', '')} |"
            )
    return lines


def _controllability_lines(c: dict | None) -> list[str]:
    """Part (c): the closed-loop table behind the title's claim."""
    if not c:
        return []
    return [
        "",
        "## Controllability degradation",
        "",
        f"Both legs track the paper's motion ({c['variant']} table) in closed loop "
        f"on {c['plant']}: each model's feedforward at the reference plus one PD "
        f"(kp {c['gains']['kp']}, kd {c['gains']['kd']}, the same for every "
        f"model); `mass_error` is the full model with every mass and inertia "
        f"{100 * c['mass_error']:g} % high. Feedback share: RMS of the PD force "
        "over RMS of the total, the largest over the actuators that carry load. "
        "The plant is built from the same parameters, so the models are compared "
        "with each other, not with a machine (docs/validation.md).",
        "",
        table_markdown(pd.DataFrame(c["rows"])),
        "",
        *[f"- {f}" for f in c["findings"]],
        "",
        "Figure: `controllability.png`; series: `controllability.csv`.",
    ]


def _exudyn_lines(x) -> list[str]:
    """Part (b): the compliance module against Exudyn's beams."""
    if not isinstance(x, dict):
        return ["", f"- Exudyn: {x or 'not run'}."]
    m, nl = x["mesh_study"], x["load_nonlinearity"]
    shear = x["shear_effect"]
    worst_shear = max(shear, key=shear.__getitem__)
    lines = [
        "",
        f"**{x['engine']}**, geometrically exact beams ({x['elements_per_member']} "
        "elements a member, Euler-parameter nodes, Euler-Bernoulli sections), "
        "every joint and closure a generic joint, built from the same "
        "description; nothing from the compliance module enters it. It checks "
        "the compliance module's equations, quadrature and split; it cannot "
        "check the model's assumptions that both share (rigid joints, bars as "
        "the only elastic parts, the sections and the steel).",
        "",
        *_header(
            "leg",
            "poses",
            "compliance (worst entry / row max)",
            "reactions (worst / load scale)",
            "rigid actuator forces (relative)",
            "verdict (2 %, 2 %, 1e-6)",
        ),
    ]
    for side in dict.fromkeys(r["side"] for r in x["rows"]):
        rows = [r for r in x["rows"] if r["side"] == side]
        c = max(r["compliance_error"] for r in rows)
        q = max(r["reaction_error"] for r in rows)
        a = max(r["rigid_actuator_error"] for r in rows)
        ok = c < 0.02 and q < 0.02 and a < 1e-6
        lines.append(
            _row(
                side,
                str(len(rows)),
                f"{100 * c:.2g} %",
                f"{100 * q:.2g} %",
                f"{a:.1e}",
                "**agree**" if ok else "**differ**",
            )
        )
    lines += [
        "",
        f"- Mesh study at {m['pose']}: {', '.join(map(str, m['elements']))} "
        f"elements give {', '.join(f'{100 * e:.2g} %' for e in m['error_vs_ours'])} "
        f"against the compliance module; observed order {m['order']:.2f} (linear "
        f"elements: 2); Richardson's estimate of the finest mesh's error "
        f"{100 * m['discretisation_error']:.2g} %, and the extrapolated compliance "
        f"is {100 * m['extrapolated_error_vs_ours']:.2g} % from ours: the "
        "difference is the beams' discretisation.",
        f"- Shear (Timoshenko, kappa G A) against Euler-Bernoulli: at most "
        f"{100 * shear[worst_shear]:.2g} % ({worst_shear}); the compliance "
        "module neglects it by design.",
        f"- Geometric nonlinearity under the load {x['wrench']} (gravity off): "
        f"Exudyn's deflection differs from the linear compliance by "
        f"{100 * nl['relative_change']:.2g} % of its largest component. The "
        "axial force in the slender piston rod changes its bending stiffness "
        "(P-delta), and only that rod's bending holds the plate's pitch; the "
        "compliance module is linear and cannot show it.",
    ]
    return lines


def _design_lines(d: dict) -> list[str]:
    """The design findings: who sets each stiffness, stresses, frequencies."""
    if not d:
        return []
    names = ("x", "y", "z", "rx", "ry", "rz")
    C = d["plate_compliance"]["matrix"]
    units = ("um/N", "um/N", "um/N", "urad/(N*m)", "urad/(N*m)", "urad/(N*m)")
    lines = [
        "",
        "## Design findings",
        "",
        f"At the pose {d['pose']} (gravity off; Euler-Bernoulli bars, rigid "
        "joints): the plate's compliance in each direction, and the member "
        "that stores most of the energy of a unit load there.",
        "",
        *_header("direction", "compliance", "dominant member", "its share"),
    ]
    for k, n in enumerate(names):
        top = d["dominant_member"][n]
        share = max(d["member_share"][m][k] for m in top.split(" + "))
        lines.append(
            _row(n, f"{1e6 * C[k][k]:.3g} {units[k]}", top, f"{100 * share:.0f} %")
        )
    by = d.get("stress_utilisation_by_motion") or {
        "all motions": d["stress_utilisation"]
    }
    motions = list(by)
    lines += [
        "",
        f"Peak von Mises stress over each motion with a compliance run, as a "
        f"fraction of the yield strength {d.get('yield_strength_Pa', 355e6) / 1e6:.0f} "
        "MPa (assumed structural steel S355: the paper gives no material):",
        "",
        *_header("member", *motions),
    ]
    lines += [
        _row(m, *(f"{100 * by[k].get(m, 0.0):.2g} %" for k in motions))
        for m in d["stress_utilisation"]
    ]
    f = d["natural_frequencies_hz"]
    dirs = d.get("mode_plate_direction") or [""] * len(f)
    ee = d.get("natural_frequencies_end_effector_only_hz")
    lines += [
        "",
        "Natural frequencies of the leg on its elastic bars ("
        + d["inertia_note"]
        + "): "
        + ", ".join(f"{x:.3g} Hz ({k})" for x, k in zip(f, dirs))
        + " (in brackets the plate direction each mode moves most)"
        + (
            f"; the end-effector bodies alone: {', '.join(f'{x:.3g}' for x in ee)} Hz"
            if ee
            else ""
        )
        + f". 99 % of the motions' acceleration power lies below "
        f"{d['motion_bandwidth_hz']:.2g} Hz: the first mode is "
        f"{f[0] / max(d['motion_bandwidth_hz'], 1e-9):.0f}x above it.",
    ]
    for key, p in d["peak_deflection"].items():
        lines.append(
            f"- {key}: peak plate deflection {p['translation_mm']:.3g} mm, "
            f"rotation {p['rotation_mrad']:.3g} mrad (gravity and load)"
        )
    return lines


def _in_sections(lines: list[str]) -> list[str]:
    """The report's blocks put in the order (a), (b), (c), (d), then figures."""
    intro, blocks, current = [], [], None
    for line in lines:
        if line.startswith("## "):
            key = next((k for k in _SECTIONS if line.startswith(k)), "")
            section, order, heading = _SECTIONS.get(key, ("e", 9, None))
            current = [heading or line]
            blocks.append(((section, order), current))
        elif current is None:
            intro.append(line)
        else:
            current.append(line)
    out = list(intro)
    seen_d = False
    for (section, _), block in sorted(blocks, key=lambda b: b[0]):
        if section == "d" and not seen_d:
            out += ["## (d) Design figures", ""]
            seen_d = True
        out += block
    return out
