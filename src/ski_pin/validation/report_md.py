"""The validation report in markdown, from the study's summary."""

from __future__ import annotations

import functools

from ski_pin.machines.ski.leg import Leg
from ski_pin.machines.ski.parameters import ACTUATOR_NAMES


@functools.cache
def unit_table() -> dict[str, str]:
    """Actuator name -> force unit (``"N"`` or ``"N*m"``), from the joint types."""
    return dict(zip(ACTUATOR_NAMES, Leg("left").actuator_units))


def headline(summary: dict) -> dict:
    """The headline figures of a summary, beside the seed's."""
    worst_force = worst_moment = 0.0
    for m in summary["motions"].values():
        for leg in m["legs"].values():
            e = leg["pinocchio_vs_mujoco"]["peak_normalised_error"]
            worst_force = max(worst_force, *(e[n] for n in ("L1", "L2", "L3", "L4")))
            worst_moment = max(worst_moment, e["pitch"], e["steer"])
    return {
        "max_peak_normalised_force_error_vs_mujoco": worst_force,
        "max_peak_normalised_moment_error_vs_mujoco": worst_moment,
        "seed_force_error_vs_adams": "0.12% (after compensation), 0.53% (rigid)",
        "seed_moment_error_vs_adams": "0.98% (after compensation)",
    }


def _row(*cells: object) -> str:
    """One markdown table row."""
    return "| " + " | ".join(str(c) for c in cells) + " |"


def _header(*columns: str) -> list[str]:
    """A markdown table's header row and separator."""
    return [_row(*columns), "|" + "---|" * len(columns)]


def _per_actuator(name: str, side: str, *rest: str, errors: dict) -> str:
    """A row of errors per actuator, after its labels."""
    return _row(name, side, *rest, *(_fmt(errors[n]) for n in ACTUATOR_NAMES))


def _fmt(x: float) -> str:
    return f"{100 * x:.2e}%" if x < 1e-3 else f"{100 * x:.3g}%"


def report_markdown(s: dict) -> str:
    """``report.md`` of a validation summary."""
    h = s["headline"]
    lines = [
        "# ski_pin validation report",
        "",
        f"Machine: {s['machine']}. Error measure: {s['error_measure']}.",
        "",
        "## Headline",
        "",
        *_header("figure", "ski_pin (Pinocchio vs MuJoCo)", "seed (MATLAB vs Adams)"),
        _row(
            "force error, peak-normalised",
            _fmt(h["max_peak_normalised_force_error_vs_mujoco"]),
            h["seed_force_error_vs_adams"],
        ),
        _row(
            "moment error, peak-normalised",
            _fmt(h["max_peak_normalised_moment_error_vs_mujoco"]),
            h["seed_moment_error_vs_adams"],
        ),
        "",
        "## Pinocchio against MuJoCo, per motion and actuator",
        "",
        *_header("motion", "leg", *ACTUATOR_NAMES),
    ]
    for name, m in s["motions"].items():
        for side, leg in m["legs"].items():
            e = leg["pinocchio_vs_mujoco"]["peak_normalised_error"]
            lines.append(_per_actuator(name, side, errors=e))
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
            for label, e in leg["ablation"].items():
                lines.append(_per_actuator(name, side, label, errors=e))
    lines += [
        "",
        "## Forward co-simulation (our forces + PD)",
        "",
        "Both engines are driven by ski_pin's inverse-dynamics forces plus a PD on "
        "the actuator errors. Pinocchio RK4 uses exact (Baumgarte-stabilised) "
        "closures, so its error is the model + controller part; MuJoCo's excess "
        "over it is the softness of its welds (impedance 0.9999, the most MuJoCo "
        "allows), confirmed by the softer run (impedance 0.999, 10x the leak).",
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
    for name, m in s["motions"].items():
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
                lines.append(
                    f"| {name} | {side} | {label} | "
                    f"{r['max_position_error_m']:.2e} m | "
                    f"{r['max_angle_error_deg']:.2e} deg | "
                    f"weld gap {r['max_weld_gap_m']:.1e} m |"
                )
            d = fs["mujoco_error_split"]
            lines.append(
                f"| {name} | {side} | MuJoCo error split | softness "
                f"{d['softness_part_m']:.2e} m, model + PD "
                f"{d['model_and_controller_part_m']:.2e} m | soft/tight error "
                f"ratio {d['soft_to_tight_error_ratio']:.3g} (leak ratio "
                f"{d['soft_to_tight_leak_ratio']:.3g}) | |"
            )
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
                + f". Seed: {g['seed_claim']}.",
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
                unit = unit_table()[name]
                vunit = "rad/s" if name in ("pitch", "steer") else "m/s"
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
    lines += ["", "## Figures", ""]
    lines += [f"![{f}]({f})" for f in s["figures"]]
    if s.get("replay"):
        lines += [
            "",
            f"Replay of the motion (open in a browser, no server): "
            f"[{s['replay']}]({s['replay']})",
        ]
    lines += ["", "## The seed's claims (docs/machine.md)", ""]
    lines += [f"- {k}: {v}" for k, v in s["seed_claims"].items()]
    if "throughput" in s:
        rate = s["throughput"]["rigid_inverse_dynamics_leg_samples_per_s"]
        lines += [
            "",
            f"ski_pin in this run: rigid inverse dynamics with every joint reaction "
            f"at {rate / 1e3:.1f} k leg-samples/s, {rate / 2e3:.1f} kHz for the "
            f"12-DOF machine ({s['throughput']['note']}).",
        ]
    lines += ["", f"Elapsed: {s['elapsed_s']:.1f} s.", ""]
    return "\n".join(lines)
