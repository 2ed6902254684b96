"""The ``replay`` and ``workspace`` subcommands (views of motions and maps)."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from ski_pin.exceptions import InputError

__all__ = ["ANGLES", "cmd_check", "cmd_replay", "cmd_workspace"]


def cmd_replay(args: argparse.Namespace, params, trajectory) -> int:
    """``ski-pin replay``: a self-contained HTML replay."""
    from ski_pin.machines.ski.leg import Leg
    from ski_pin.machines.ski.machine import SkiSimulator
    from ski_pin.viz.replay import record_html

    out = Path(args.out)
    if args.machine == "stewart":
        from ski_pin.engine.trajectory import Trajectory
        from ski_pin.machines.stewart.platform import StewartPlatform, surge_pitch_step

        for flag, given in (
            ("--forces", args.forces),
            ("--leg", args.leg != "both"),
            ("--load", args.load != "none"),
        ):
            if given:
                raise InputError(
                    f"replay --machine stewart: {flag} is for the ski legs"
                )
        if args.trajectory in ("paper", "carving") and args.trajectory_given:
            raise InputError(
                f"replay --machine stewart: {args.trajectory!r} is a ski motion; give "
                "FILE.csv of platform poses, or nothing for the surge + pitch step"
            )
        custom = args.trajectory not in ("paper", "carving")
        traj = (
            Trajectory.from_csv(args.trajectory)
            if custom
            else surge_pitch_step(rate_hz=100.0)
        )
        staged = record_html(
            StewartPlatform(),
            traj,
            args.outputs.file(out),
            fps=args.fps,
            overwrite=True,
        )
        what = Path(args.trajectory).name if custom else "its surge + pitch step"
        print(
            f"wrote {out} ({staged.stat().st_size / 1e6:.2f} MB); the Stewart "
            f"platform on {what}"
        )
        return 0
    left = trajectory(args, "left" if args.leg != "right" else "right")
    staged = args.outputs.file(out)
    if args.leg == "both":
        sim = SkiSimulator(params)
        right = trajectory(args, "right")
        forces = None
        if args.forces:
            forces = {
                side: leg.inverse_dynamics(t, load=_replay_load(args, t, params))
                for side, leg, t in (
                    ("left", sim.left, left),
                    ("right", sim.right, right),
                )
            }
        record_html(
            sim, left, staged, right_trajectory=right, fps=args.fps, forces=forces,
            overwrite=True, forces_note=_load_note(args),
        )  # fmt: skip
    else:
        leg = Leg(args.leg, params)
        leg_forces = (
            leg.inverse_dynamics(left, load=_replay_load(args, left, params))
            if args.forces
            else None
        )
        record_html(leg, left, staged, fps=args.fps, forces=leg_forces, overwrite=True,
                    forces_note=_load_note(args))  # fmt: skip
    print(
        f"wrote {out} ({staged.stat().st_size / 1e6:.2f} MB); open it in a browser "
        "(no server needed)"
    )
    return 0


def _replay_load(args, traj, params):
    from ski_pin.machines.ski.motions import carving_skier

    return carving_skier(traj, params.gravity) if args.load == "skier" else None


def _load_note(args) -> str:
    load = "the skier load" if args.load == "skier" else "no load"
    return f"rigid inverse dynamics, {load}"


def cmd_workspace(args: argparse.Namespace, params, quantity) -> int:
    """``ski-pin workspace``: heatmaps and the CSV of a workspace map."""
    from ski_pin.machines.ski.leg import Leg
    from ski_pin.machines.ski.workspace import POSE_AXES, SWEEP_RANGES, workspace_map
    from ski_pin.viz.design_plots import workspace_plot

    leg = Leg(args.leg, params)
    axes = [a.strip() for a in args.axes.split(",")]
    fixed = np.array([0.0, 0.32 if args.leg == "left" else -0.32, 0.92, 0.0, 0.0, 0.0])
    for item in args.fix or []:
        name, _, value = item.partition("=")
        if name not in POSE_AXES or not value:
            raise InputError(
                f"--fix {item!r}: expected NAME=VALUE with NAME in {POSE_AXES}"
            )
        fixed[POSE_AXES.index(name)] = quantity(f"--fix {item!r}", value)
        angle = name in ("alpha", "beta", "gamma")
        bare = not value.strip().endswith(("deg", "rad"))
        if angle and bare and abs(fixed[POSE_AXES.index(name)]) > np.pi:
            raise InputError(
                f"--fix {item!r}: {value} rad is more than half a turn; for degrees "
                f"write {name}={value}deg (a bare number is radians)"
            )
        if name in axes:
            raise InputError(
                f"--fix {item!r}: {name} is one of the --axes, swept on the grid; "
                "fix another coordinate"
            )
    for a in axes:
        if a not in POSE_AXES:
            raise InputError(f"--axes: unknown axis {a!r}; use 2 or 3 of {POSE_AXES}")
    grid = {a: np.linspace(*SWEEP_RANGES[a], args.points) for a in axes}
    wm = workspace_map(leg, grid, fixed)
    out = Path(args.out)
    csv_path = args.outputs.file(out.with_suffix(".csv"))

    def shown(n, v):
        return f"{n} = {np.degrees(v):.3g} deg" if n in ANGLES else f"{n} = {v:.3g} m"

    fix_txt = ", ".join(shown(n, v) for n, v in zip(POSE_AXES, fixed) if n not in axes)
    if len(axes) == 2:
        workspace_plot(
            args.outputs.file(out), f"{args.leg} leg workspace ({fix_txt})", wm
        )
    wm.to_csv(csv_path)
    csv = out.with_suffix(".csv")
    if len(axes) == 2:
        print(f"wrote {out} {csv}: {wm.reachable.mean():.0%} of {wm.reachable.size} "
              "poses reachable")  # fmt: skip
    else:
        print(f"wrote {csv}: {wm.reachable.mean():.0%} of {wm.reachable.size} poses "
              f"reachable; no figure: heatmaps need 2 axes ({len(axes)} given), the "
              "CSV holds the 3-D map")  # fmt: skip
    return 0


ANGLES = ("alpha", "beta", "gamma")


def cmd_check(args: argparse.Namespace) -> int:
    """``ski-pin check``: any description, assembled, classified and swung."""
    import json

    from ski_pin.validation.description_check import (
        check_description,
        load_description,
        name_of,
    )
    from ski_pin.viz.replay import record_html

    mech = load_description(args.description, args.closures, args.end_effector)
    check, state, res = check_description(
        mech, args.amplitude, args.duration, mujoco=not args.no_mujoco
    )
    out = Path(args.out or Path("out") / "check" / name_of(args.description))
    summary = args.outputs.file(out / "summary.json")
    summary.write_text(json.dumps(check.to_json(), indent=2) + "\n")
    names = [f"{n}[{u}]" for n, u in zip(check.actuators, check.units)]
    np.savetxt(
        args.outputs.file(out / "forces.csv"),
        np.column_stack([state.time, res.actuator_forces]),
        delimiter=",", header=",".join(["t[s]", *names]), comments="",
    )  # fmt: skip
    record_html(mech, state, args.outputs.file(out / "replay.html"), overwrite=True)
    for line in check.lines():
        print(line)
    print(f"wrote {out}/summary.json, forces.csv and replay.html")
    return 0
