"""The Stewart platform's validation: ours against MuJoCo, power balance."""

from __future__ import annotations

import json
import time as _time
from pathlib import Path

import numpy as np
import pinocchio as pin
from tqdm import tqdm

from ski_pin._tables import write_table
from ski_pin.machines.stewart.platform import StewartPlatform, surge_pitch_step
from ski_pin.validation.metrics import peak_normalised_error, rms
from ski_pin.validation.mujoco import projected_inverse_dynamics
from ski_pin.validation.mujoco_generic import mujoco_model_from_mechanism
from ski_pin.viz.plots import engine_comparison
from ski_pin.viz.replay import record_html

__all__ = ["run_stewart_validation"]


def run_stewart_validation(
    out_dir: str | Path = "out/validation_stewart",
    quick: bool = False,
    progress: bool = True,
) -> dict:
    """The Stewart platform's validation: ours against MuJoCo, power balance.

    The test motion is
    :func:`ski_pin.machines.stewart.platform.surge_pitch_step` (a filtered
    surge and pitch step); MuJoCo's model comes from the generic converter.
    """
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
    write_table(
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
        "machine": "Stewart-Gough 6-UPS (ski_pin/machines/stewart/data/stewart.toml)",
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
        "| leg | peak force [N] | peak-normalised error vs MuJoCo [%] |",
        "|---|---|---|",
    ]
    lines += [
        f"| {n} | {summary['pinocchio_vs_mujoco']['peak_force_N'][n]:.4g} | "
        f"{100 * e[n]:.2e} % |"
        for n in names
    ]
    lines += [
        "",
        "Power balance (d(kinetic + potential energy)/dt against the actuator "
        "power): relative error "
        f"{100 * summary['power_balance_relative_error']:.2e} %.",
        "",
        "![stewart_forces.png](stewart_forces.png)",
        "",
        "Replay: [stewart_replay.html](stewart_replay.html)",
        "",
    ]
    (out / "report.md").write_text("\n".join(lines))
    return summary
