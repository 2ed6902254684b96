"""The validation study: Pinocchio against MuJoCo, ablation, co-simulation.

:func:`run_validation` is the main job (``ski-pin validate``). For each
motion and leg it compares the actuator forces of our rigid model with
MuJoCo's (built independently from the same parameters), runs the term
ablation, forward-simulates both engines with our forces plus a PD, and
writes ``summary.json``, ``report.md``, PNG figures and CSV series.
"""

from __future__ import annotations

import json
import time as _time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Sequence

import numpy as np
from numpy.typing import NDArray

from ski_pin.compliance import compliant_inverse_dynamics
from ski_pin.crosscheck import (
    TIGHT_SOLIMP,
    TIGHT_SOLREF,
    build_mujoco_model,
    mujoco_inverse_dynamics,
    mujoco_tracking,
    rms,
)
from ski_pin.dynamics import (
    ABLATIONS,
    SEED_FIGURES,
    inverse_dynamics,
    member_axial_forces,
    peak_normalised_error,
    tracking_controller,
)
from ski_pin.leg import Leg
from ski_pin.parameters import ACTUATOR_NAMES, MechanismParameters
from ski_pin.plots import (
    deflection_plot,
    engine_comparison,
    member_forces_plot,
    tracking_plot,
)
from ski_pin.trajectory import Load, Trajectory

#: The seed's claims (MECHANISM.md section 7), quoted beside our figures.
SEED_CLAIMS = {
    **SEED_FIGURES,
    "after_compensation_moment_error": "<= 0.98%",
    "after_compensation_force_error": "<= 0.12%",
    "matlab_adams_rms_error": "< 0.15%",
    "compute_speed": "10 kHz control for 12-DOF",
}

#: A softer MuJoCo weld (impedance 0.999 instead of 0.9999), run to separate
#: MuJoCo's constraint softness from the model in the tracking error.
SOFT_SOLIMP = (0.999, 0.999, 0.001, 0.5, 2.0)


@dataclass(frozen=True)
class Motion:
    """One motion of the study.

    Attributes
    ----------
    name
        File-safe name, e.g. ``paper_s0.01``.
    trajectory
        ``side -> Trajectory``.
    load
        ``Trajectory -> Load | None``.
    simulate
        Whether to forward-simulate it (both engines).
    kp, kd
        PD gains of the co-simulation [N/m or N m/rad, N s/m or N m s/rad].
    """

    name: str
    trajectory: Callable[[str], Trajectory]
    load: Callable[[Trajectory], Load | None] = lambda traj: None
    simulate: bool = False
    kp: float = 2000.0
    kd: float = 100.0
    note: str = ""
    title: str = ""
    compliance: bool = False

    @property
    def label(self) -> str:
        """Human title: motion, time scale and load."""
        return self.title or self.name


def _truncate(traj: Trajectory, duration: float) -> Trajectory:
    k = int(np.searchsorted(traj.time, traj.time[0] + duration, side="right"))
    return Trajectory(
        traj.time[:k], traj.pose[:k], traj.twist[:k], traj.accel[:k], name=traj.name
    )


def default_motions(quick: bool = False, gravity: float = 9.81) -> list[Motion]:
    """``paper`` at s = 1 and 0.01, and ``carving`` with the skier load.

    ``quick`` shortens every motion to its first 0.3 s (for tests).
    """

    def shorten(fn):
        if not quick:
            return fn
        return lambda side: _truncate(fn(side), 0.3)

    rate = 1000.0  # the co-simulation step: the 2e4 PD needs <= 1 ms
    return [
        Motion(
            "paper_s1",
            shorten(lambda side: Trajectory.paper(1.0, 100.0, side=side)),
            note="quasi-static (200 s at 100 Hz); no co-simulation",
            title="paper, time scale s = 1, no load",
        ),
        Motion(
            "paper_s0.01",
            shorten(lambda side: Trajectory.paper(0.01, rate, side=side)),
            simulate=True,
            compliance=True,
            kp=2000.0,
            kd=100.0,
            note="dynamic (periods 2 s and 1.2 s); light PD 2000 / 100",
            title="paper, time scale s = 0.01, no load",
        ),
        Motion(
            "carving_skier",
            shorten(lambda side: Trajectory.carving(rate, side=side)),
            load=lambda traj: Load.carving_skier(traj, gravity),
            simulate=True,
            compliance=True,
            kp=2.0e4,
            kd=300.0,
            note="skier load; PD 2e4 / 300 (the light 2000 / 100 PD is unstable "
            "under the 392 N load in both engines)",
            title="carving (T = 2.5 s), skier load 40 kg per ski",
        ),
    ]


def csv_motion(path: str | Path) -> Motion:
    """A motion from a trajectory CSV (left leg; the right leg mirrors it)."""
    left = Trajectory.from_csv(path)

    def traj(side: str) -> Trajectory:
        return left if side == "left" else left.for_right_leg()

    dt = np.diff(left.time)
    even = bool(np.allclose(dt, dt[0], rtol=1e-9)) and left.duration <= 10.0
    return Motion(
        Path(path).stem,
        traj,
        simulate=even,
        note=f"from {path}",
        title=f"{Path(path).name}, no load",
    )


@dataclass
class _Collected:
    summary: dict = field(default_factory=dict)
    figures: dict = field(default_factory=dict)


def _write_csv(path: Path, columns: Sequence[str], table: NDArray[np.float64]) -> None:
    np.savetxt(
        path, table, delimiter=",", header=",".join(columns), comments="", fmt="%.12g"
    )


def _units(name: str) -> str:
    return "N*m" if name in ("pitch", "steer") else "N"


def run_validation(
    out_dir: str | Path = "out/validation",
    params: MechanismParameters | None = None,
    motions: Sequence[Motion] | None = None,
    sides: Sequence[str] = ("left", "right"),
    progress: bool = True,
) -> dict:
    """Run the whole validation study and write its files into ``out_dir``.

    Returns the summary (also written as ``summary.json``).
    """
    from tqdm import tqdm

    t_start = _time.perf_counter()
    params = MechanismParameters.default() if params is None else params
    motions = (
        default_motions(gravity=params.gravity) if motions is None else list(motions)
    )
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    legs = {side: Leg(side, params) for side in sides}
    mj_tight = {side: build_mujoco_model(params, side) for side in sides}
    mj_soft = {
        side: build_mujoco_model(params, side, solimp=SOFT_SOLIMP) for side in sides
    }
    col = _Collected()
    col.summary = {
        "machine": "2(P-(2PRU-PRPR)-2R) ski simulator (MECHANISM.md)",
        "error_measure": "peak-normalised: max_t |a - b| / max_t |b| per actuator "
        "(MECHANISM.md section 7); rms: sqrt(mean((a - b)^2)) in N or N*m",
        "mujoco_weld": {
            "solref": list(TIGHT_SOLREF),
            "solimp": list(TIGHT_SOLIMP),
            "timestep_s": 5e-4,
            "integrator": "RK4",
            "soft_variant_solimp": list(SOFT_SOLIMP),
        },
        "seed_claims": SEED_CLAIMS,
        "motions": {},
    }
    tasks = [(m, side) for m in motions for side in sides]
    bar = tqdm(
        total=sum(2 + int(m.compliance) + int(m.simulate) for m, _ in tasks),
        disable=not progress,
        desc="validate",
        unit="step",
    )
    series: dict[str, dict[str, tuple]] = {}
    results: dict[str, dict[str, tuple]] = {}
    compliant: dict[str, dict[str, tuple]] = {}
    labels = {m.name: m.label for m in motions}
    tracks: dict[str, dict[str, tuple]] = {}
    rigid_samples, rigid_seconds = 0, 0.0
    for motion, side in tasks:
        leg = legs[side]
        traj = motion.trajectory(side)
        load = motion.load(traj)
        bar.set_postfix_str(f"{motion.name} {side}: dynamics")
        t_rigid = _time.perf_counter()
        state = leg.kinematic_state(traj)
        ours = inverse_dynamics(leg, state, leg.plate_frame, traj.pose, load)
        rigid_seconds += _time.perf_counter() - t_rigid
        rigid_samples += len(traj)
        theirs = mujoco_inverse_dynamics(
            mj_tight[side], traj, load, leg=leg, state=state
        )
        u, v = ours.actuator_forces, theirs.actuator_forces
        diff = u - v
        entry = col.summary["motions"].setdefault(
            motion.name,
            {
                "note": motion.note,
                "samples": len(traj),
                "duration_s": traj.duration,
                "legs": {},
            },
        )
        leg_entry = {
            "pinocchio_vs_mujoco": {
                "peak_normalised_error": dict(
                    zip(ACTUATOR_NAMES, peak_normalised_error(u, v).tolist())
                ),
                "rms_error": dict(zip(ACTUATOR_NAMES, rms(diff).tolist())),
                "rms_error_units": {n: _units(n) for n in ACTUATOR_NAMES},
                "peak_force": dict(zip(ACTUATOR_NAMES, np.abs(v).max(axis=0).tolist())),
            },
            "residuals": {
                "pinocchio_equation": float(ours.equation_residual.max()),
                "mujoco_equation": float(theirs.residual.max()),
                "closure_velocity": float(ours.closure_velocity_error.max()),
                "closure_acceleration": float(ours.closure_acceleration_error.max()),
            },
        }
        bar.update()
        bar.set_postfix_str(f"{motion.name} {side}: ablation")
        leg_entry["ablation"] = {
            label: dict(
                zip(
                    ACTUATOR_NAMES,
                    peak_normalised_error(
                        inverse_dynamics(
                            leg, state, leg.plate_frame, traj.pose, load, terms
                        ).actuator_forces,
                        u,
                    ).tolist(),
                )
            )
            for label, terms in ABLATIONS.items()
        }
        bar.update()
        cols = (
            ["t[s]"]
            + [f"pinocchio_{n}[{_units(n)}]" for n in ACTUATOR_NAMES]
            + [f"mujoco_{n}[{_units(n)}]" for n in ACTUATOR_NAMES]
            + [f"difference_{n}[{_units(n)}]" for n in ACTUATOR_NAMES]
        )
        _write_csv(
            out / f"{motion.name}_{side}_forces.csv",
            cols,
            np.column_stack([traj.time, u, v, diff]),
        )
        series.setdefault(motion.name, {})[side] = (traj.time, u, v)
        results.setdefault(motion.name, {})[side] = (traj, ours)
        if motion.compliance:
            bar.set_postfix_str(f"{motion.name} {side}: compliance")
            comp = compliant_inverse_dynamics(leg, state, traj.pose, load, rigid=ours)
            leg_entry["compliance"] = _compliance_summary(leg, traj, load, ours, comp)
            compliant.setdefault(motion.name, {})[side] = (traj, comp)
            bar.update()
        if motion.simulate:
            bar.set_postfix_str(f"{motion.name} {side}: co-simulation")
            leg_entry["forward_simulation"] = _cosimulate(
                leg,
                traj,
                load,
                ours,
                motion,
                mj_tight[side],
                mj_soft[side],
                out,
                side,
                tracks.setdefault(motion.name, {}),
            )
            bar.update()
        entry["legs"][side] = leg_entry
    bar.close()
    for name, by_leg in series.items():
        t = next(iter(by_leg.values()))[0]
        png = out / f"{name}_forces.png"
        col.figures[png.name] = engine_comparison(
            png,
            f"{labels[name]}: actuator forces, Pinocchio vs MuJoCo",
            t,
            {side: (u, v) for side, (_, u, v) in by_leg.items()},
            ACTUATOR_NAMES,
        )
    for name, by_side in results.items():
        png = out / f"{name}_members.png"
        t = next(iter(by_side.values()))[0].time
        if name in compliant:  # compression positive, at each member's known end
            forces = {
                side: {
                    m: -r.members[m].axial_force[:, 0 if m != "piston_rod" else -1]
                    for m in r.members
                }
                for side, (_, r) in compliant[name].items()
            }
            what = "compliant split"
        else:
            forces = {side: member_axial_forces(r) for side, (_, r) in by_side.items()}
            what = "rigid model, min-norm split"
        col.figures[png.name] = member_forces_plot(
            png, f"{labels[name]}: member axial forces ({what})", t, forces
        )
    for name, by_side in compliant.items():
        png = out / f"{name}_deflection.png"
        t = next(iter(by_side.values()))[0].time
        col.figures[png.name] = deflection_plot(
            png,
            f"{labels[name]}: ski-plate deflection (compliant bars)",
            t,
            {side: r.plate_deflection for side, (_, r) in by_side.items()},
        )
    for name, runs in tracks.items():
        png = out / f"{name}_tracking.png"
        col.figures[png.name] = tracking_plot(
            png,
            f"{labels[name]}: forward co-simulation, inverse-dynamics forces + PD",
            {
                f"{side} {label}": r
                for side, by in runs.items()
                for label, r in dict(by).items()
            },
        )
    col.summary["workspace"] = _workspace_section(out, legs, col.figures)
    col.summary["sizing"] = {
        f"{name} {side}": _sizing_entry(legs[side], r, params)
        for name, by_side in results.items()
        if name.startswith("carving")
        for side, (_, r) in by_side.items()
    }
    col.summary["headline"] = _headline(col.summary)
    col.summary["figures"] = col.figures
    col.summary["replay"] = _replay(out, params, results, sides)
    col.summary["throughput"] = {
        "rigid_inverse_dynamics_leg_samples_per_s": rigid_samples / rigid_seconds,
        "note": (
            "kinematic state, actuator forces and every reaction, all motions of "
            "this run, first calls included; scripts/bench.py is the benchmark"
        ),
    }
    col.summary["elapsed_s"] = _time.perf_counter() - t_start
    (out / "summary.json").write_text(json.dumps(col.summary, indent=2) + "\n")
    (out / "report.md").write_text(_report_md(col.summary))
    return col.summary


def _workspace_section(out: Path, legs, figures) -> dict:
    """x-z maps at alpha = 0 and 20 deg (first leg): reachability, conditioning."""
    from ski_pin.analysis import workspace_map
    from ski_pin.plots import workspace_plot

    leg = next(iter(legs.values()))
    y = 0.32 if leg.side == "left" else -0.32
    entry = {}
    for deg in (0, 20):
        alpha = np.radians(deg) * (1 if leg.side == "left" else -1)
        wm = workspace_map(
            leg,
            {"x": np.linspace(-0.4, 0.4, 33), "z": np.linspace(0.55, 1.15, 31)},
            np.array([0.0, y, 0.92, alpha, 0.0, 0.0]),
        )
        png = out / f"workspace_xz_alpha{deg}.png"
        figures[png.name] = workspace_plot(
            png,
            f"{leg.side} leg workspace, x-z at alpha = {deg} deg "
            "(beta = gamma = 0); static skier load 392 N",
            wm,
        )
        poses = wm.poses().reshape(-1, 6)
        _write_csv(
            out / f"workspace_xz_alpha{deg}.csv",
            ["x[m]", "z[m]", "reachable", "condition_number", "peak_force[N]"],
            np.column_stack(
                [
                    poses[:, 0],
                    poses[:, 2],
                    wm.reachable.ravel(),
                    wm.condition_number.ravel(),
                    wm.peak_force.ravel(),
                ]
            ),
        )
        entry[f"alpha_{deg}deg"] = {
            "reachable_fraction": float(wm.reachable.mean()),
            "max_condition_number": float(np.nanmax(wm.condition_number)),
            "max_static_force_N": float(np.nanmax(wm.peak_force)),
        }
    return entry


def _sizing_entry(leg, result, params) -> dict:
    from ski_pin.analysis import actuator_report

    rep = actuator_report(result, params.ratings, leg=leg)
    return {
        a.actuator: {k: v for k, v in a.__dict__.items() if v is not None}
        for a in rep.actuators
    }


def _compliance_summary(leg, traj, load, rigid, comp) -> dict:
    """Redundant reactions (min-norm vs compliant), deflection, geometric iteration."""
    from ski_pin.compliance import geometric_iteration

    comps = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
    units = ("N", "N", "N", "N*m", "N*m", "N*m")
    react = {}
    for c in leg.closures:
        a, b = rigid.reaction(c.name).joint, comp.reaction(c.name).joint
        react[c.name] = {
            f"{k}[{u}]": {
                "min_norm_peak": float(np.abs(a[:, i]).max()),
                "compliant_peak": float(np.abs(b[:, i]).max()),
                "max_change": float(np.abs(a[:, i] - b[:, i]).max()),
            }
            for i, (k, u) in enumerate(zip(comps, units))
        }
    d = comp.plate_deflection
    # The geometric iteration on at most ~250 samples of the motion (cost).
    stride = max(1, len(traj) // 250)
    sub = Trajectory(
        traj.time[::stride],
        traj.pose[::stride],
        traj.twist[::stride],
        traj.accel[::stride],
        name=traj.name,
    )
    sub_load = None
    if load is not None:
        f, m = load.samples(len(traj))
        sub_load = Load(f[::stride], m[::stride])
    geo = leg.inverse_dynamics(
        sub, load=sub_load, reaction_split="compliant", geometric_correction=True
    )
    del geometric_iteration
    return {
        "redundant_reactions": react,
        "plate_deflection_peak": {
            "x_mm": float(np.abs(d[:, 0]).max() * 1e3),
            "y_mm": float(np.abs(d[:, 1]).max() * 1e3),
            "z_mm": float(np.abs(d[:, 2]).max() * 1e3),
            "rx_mrad": float(np.abs(d[:, 3]).max() * 1e3),
            "ry_mrad": float(np.abs(d[:, 4]).max() * 1e3),
            "rz_mrad": float(np.abs(d[:, 5]).max() * 1e3),
        },
        "member_peak_axial_force_N": {
            m: float(np.abs(r.axial_force).max()) for m, r in comp.members.items()
        },
        "geometric_correction": {
            "samples": len(sub),
            "iterations": geo.geometric_iterations,
            "force_correction_peak_normalised": dict(
                zip(ACTUATOR_NAMES, geo.force_correction.tolist())
            ),
            "seed_claim": "9.61% (conventional) -> 0.98% (after compensation)",
        },
    }


def _cosimulate(leg, traj, load, ours, motion, mj_tight, mj_soft, out, side, runs):
    from ski_pin.exceptions import SkiPinError

    result: dict = {"pd_gains": {"kp": motion.kp, "kd": motion.kd}}
    try:
        sim = leg.simulate(
            traj, tracking_controller(leg, ours, motion.kp, motion.kd), load=load
        )
        import pinocchio as pin
        from scipy.spatial.transform import Rotation

        poses = np.array([leg.plate_pose(q) for q in sim.q])
        pos = np.linalg.norm(poses[:, :3] - traj.pose[:, :3], axis=1)
        R_sim = Rotation.from_euler("XYZ", poses[:, 3:]).as_matrix()
        R_ref = Rotation.from_euler("XYZ", traj.pose[:, 3:]).as_matrix()
        ang = np.array(
            [np.linalg.norm(pin.log3(a.T @ b)) for a, b in zip(R_ref, R_sim)]
        )
        result["pinocchio_rk4"] = {
            "max_position_error_m": float(pos.max()),
            "max_angle_error_deg": float(np.degrees(ang.max())),
            "max_closure_drift_m": float(sim.closure_error.max()),
        }
        runs.setdefault(side, {})["Pinocchio RK4"] = (traj.time, pos, ang)
    except (FloatingPointError, ValueError, SkiPinError) as exc:
        result["pinocchio_rk4"] = {"failed": str(exc)}
    for label, model in (("mujoco_tight", mj_tight), ("mujoco_soft", mj_soft)):
        tk = mujoco_tracking(model, leg, traj, ours, load, motion.kp, motion.kd)
        ok = bool(np.all(np.isfinite(tk.plate_position_error)))
        result[label] = {
            "max_position_error_m": float(np.nanmax(tk.plate_position_error)),
            "max_angle_error_deg": float(np.degrees(np.nanmax(tk.plate_angle_error))),
            "max_weld_gap_m": float(np.nanmax(tk.closure_gap)),
            "finite": ok,
        }
        if label == "mujoco_tight":
            runs.setdefault(side, {})["MuJoCo (tight welds)"] = (
                tk.time,
                tk.plate_position_error,
                tk.plate_angle_error,
            )
            _write_csv(
                out / f"{motion.name}_{side}_tracking.csv",
                [
                    "t[s]",
                    "mujoco_position_error[m]",
                    "mujoco_angle_error[rad]",
                    "mujoco_weld_gap[m]",
                ],
                np.column_stack(
                    [
                        tk.time,
                        tk.plate_position_error,
                        tk.plate_angle_error,
                        tk.closure_gap,
                    ]
                ),
            )
    # Where MuJoCo's error comes from: the same forces and PD on the exact
    # (hard-constraint) model give the model/controller part; MuJoCo's excess
    # over it is constraint softness, which scales with 1 - impedance.
    e_t = result["mujoco_tight"]["max_position_error_m"]
    e_s = result["mujoco_soft"]["max_position_error_m"]
    p = result["pinocchio_rk4"]
    e_model = p.get("max_position_error_m", float("nan"))
    result["mujoco_error_split"] = {
        "model_and_controller_part_m": e_model,
        "softness_part_m": e_t - e_model,
        "soft_to_tight_error_ratio": e_s / e_t if e_t > 0 else float("nan"),
        "soft_to_tight_leak_ratio": (1 - SOFT_SOLIMP[0]) / (1 - TIGHT_SOLIMP[0]),
    }
    return result


def _replay(out: Path, params, results, sides) -> str | None:
    """HTML replay of the dynamic paper motion (else the first), with forces."""
    from ski_pin.machine import SkiSimulator
    from ski_pin.replay import record_html

    if not results:
        return None
    name = "paper_s0.01" if "paper_s0.01" in results else next(iter(results))
    by_side = results[name]
    path = out / f"{name}_replay.html"
    if set(by_side) >= {"left", "right"}:
        sim = SkiSimulator(params)
        record_html(
            sim,
            by_side["left"][0],
            path,
            right_trajectory=by_side["right"][0],
            forces={s: r for s, (_, r) in by_side.items()},
            overwrite=True,
        )
    else:
        side = next(iter(by_side))
        traj, res = by_side[side]
        record_html(Leg(side, params), traj, path, forces=res, overwrite=True)
    return path.name


def _headline(summary: dict) -> dict:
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


def _fmt(x: float) -> str:
    return f"{100 * x:.2e}%" if x < 1e-3 else f"{100 * x:.3g}%"


def _report_md(s: dict) -> str:
    h = s["headline"]
    lines = [
        "# ski_pin validation report",
        "",
        f"Machine: {s['machine']}. Error measure: {s['error_measure']}.",
        "",
        "## Headline",
        "",
        "| figure | ski_pin (Pinocchio vs MuJoCo) | seed (MATLAB vs Adams) |",
        "|---|---|---|",
        "| force error, peak-normalised | "
        f"{_fmt(h['max_peak_normalised_force_error_vs_mujoco'])} "
        f"| {h['seed_force_error_vs_adams']} |",
        "| moment error, peak-normalised | "
        f"{_fmt(h['max_peak_normalised_moment_error_vs_mujoco'])} "
        f"| {h['seed_moment_error_vs_adams']} |",
        "",
        "## Pinocchio against MuJoCo, per motion and actuator",
        "",
        "| motion | leg | " + " | ".join(ACTUATOR_NAMES) + " |",
        "|---|---|" + "---|" * len(ACTUATOR_NAMES),
    ]
    for name, m in s["motions"].items():
        for side, leg in m["legs"].items():
            e = leg["pinocchio_vs_mujoco"]["peak_normalised_error"]
            lines.append(
                f"| {name} | {side} | "
                + " | ".join(_fmt(e[n]) for n in ACTUATOR_NAMES)
                + " |"
            )
    lines += [
        "",
        "## Term ablation (error of each reduced model against the full one)",
        "",
        "The seed blames its 9.25-9.61% deviation on the missing angular-momentum "
        "balance of the end-effector subsystem (`no_end_effector_rotation`).",
        "",
        "| motion | leg | variant | " + " | ".join(ACTUATOR_NAMES) + " |",
        "|---|---|---|" + "---|" * len(ACTUATOR_NAMES),
    ]
    for name, m in s["motions"].items():
        for side, leg in m["legs"].items():
            for label, e in leg["ablation"].items():
                lines.append(
                    f"| {name} | {side} | {label} | "
                    + " | ".join(_fmt(e[n]) for n in ACTUATOR_NAMES)
                    + " |"
                )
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
        "| motion | leg | engine | max position error | max angle error | closure |",
        "|---|---|---|---|---|---|",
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
                "| weld | component | min-norm peak | compliant peak | max change |",
                "|---|---|---|---|---|",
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
            "| motion | actuator | peak F | RMS F | peak speed | peak power [W] "
            "| positive work [J] |",
            "|---|---|---|---|---|---|---|",
        ]
        for key, rows in s["sizing"].items():
            for name, a in rows.items():
                unit = "N*m" if name in ("pitch", "steer") else "N"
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
    lines += ["", "## The seed's claims (MECHANISM.md section 7)", ""]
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


def run_stewart_validation(
    out_dir: str | Path = "out/validation_stewart",
    quick: bool = False,
    progress: bool = True,
) -> dict:
    """The Stewart platform's validation: ours against MuJoCo, power balance.

    The test motion is :func:`ski_pin.stewart.surge_pitch_step` (a filtered
    surge and pitch step); MuJoCo's model comes from the generic converter.
    """
    import pinocchio as pin
    from tqdm import tqdm

    from ski_pin.crosscheck import (
        mujoco_model_from_mechanism,
        projected_inverse_dynamics,
    )
    from ski_pin.dynamics import plate_velocity
    from ski_pin.replay import record_html
    from ski_pin.stewart import StewartPlatform, surge_pitch_step

    t_start = _time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    machine = StewartPlatform()
    traj = surge_pitch_step(
        rate_hz=200.0 if quick else 1000.0, duration=0.5 if quick else 4.0
    )
    steps = tqdm(total=4, disable=not progress, desc="validate stewart", unit="step")
    ours = machine.inverse_dynamics(traj)
    steps.update()
    model = mujoco_model_from_mechanism(machine)
    theirs = projected_inverse_dynamics(
        model,
        machine,
        ours.state,
        None,
        joint_names=machine.joint_names,
        actuated=machine.actuated_joints,
        equalities=[c.name for c in machine.closures],
        plate_site="",
    )
    steps.update()
    u, v = ours.actuator_forces, theirs.actuator_forces
    names = machine.actuator_names
    data = machine.model.createData()
    E = np.array(
        [
            pin.computeKineticEnergy(machine.model, data, q, qd)
            + pin.computePotentialEnergy(machine.model, data, q)
            for q, qd in zip(ours.state.q, ours.state.v)
        ]
    )
    h = traj.time[1] - traj.time[0]
    dE = (E[:-4] - 8 * E[1:-3] + 8 * E[3:-1] - E[4:]) / (12 * h)
    power = np.sum(u * ours.state.actuator_velocities, axis=1)[2:-2]
    del plate_velocity
    steps.update()
    units = {n: "N" for n in names}
    figures = {
        "stewart_forces.png": engine_comparison(
            out / "stewart_forces.png",
            "Stewart platform, filtered surge + pitch step, no "
            "load: leg forces, Pinocchio vs MuJoCo",
            traj.time,
            {"stewart": (u, v)},
            names,
            units=units,
        )
    }
    _write_csv(
        out / "stewart_forces.csv",
        ["t[s]"]
        + [f"pinocchio_{n}[N]" for n in names]
        + [f"mujoco_{n}[N]" for n in names],
        np.column_stack([traj.time, u, v]),
    )
    record_html(machine, traj, out / "stewart_replay.html", overwrite=True)
    steps.update()
    steps.close()
    summary = {
        "machine": "Stewart-Gough 6-UPS (ski_pin/data/stewart.toml)",
        "motion": traj.name,
        "samples": len(traj),
        "pinocchio_vs_mujoco": {
            "peak_normalised_error": dict(
                zip(names, peak_normalised_error(u, v).tolist())
            ),
            "rms_error_N": dict(zip(names, rms(u - v).tolist())),
            "peak_force_N": dict(zip(names, np.abs(v).max(axis=0).tolist())),
        },
        "power_balance_relative_error": float(
            np.max(np.abs(power - dE)) / np.max(np.abs(dE))
        ),
        "closure_error": ours.max_residual,
        "figures": figures,
        "replay": "stewart_replay.html",
        "elapsed_s": _time.perf_counter() - t_start,
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    e = summary["pinocchio_vs_mujoco"]["peak_normalised_error"]
    lines = [
        "# ski_pin validation: Stewart platform",
        "",
        f"Motion: {traj.name}, {len(traj)} samples.",
        "",
        "| leg | peak force [N] | peak-normalised error vs MuJoCo |",
        "|---|---|---|",
    ]
    lines += [
        f"| {n} | {summary['pinocchio_vs_mujoco']['peak_force_N'][n]:.4g} | "
        f"{e[n]:.2e} |"
        for n in names
    ]
    lines += [
        "",
        f"Power balance: relative error {summary['power_balance_relative_error']:.2e}.",
        "",
        "![stewart_forces.png](stewart_forces.png)",
        "",
        "Replay: [stewart_replay.html](stewart_replay.html)",
        "",
    ]
    (out / "report.md").write_text("\n".join(lines))
    return summary
