"""The ``ski-pin`` argument parser: options, help texts and their defaults."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

__all__ = ["DESCRIPTION", "build_parser", "name_list", "positive", "positive_list"]

DESCRIPTION = """\
Kinematics, dynamics and compliance of the 12-DOF 2(P-(2PRU-PRPR)-2R) ski
simulator (and a 6-UPS Stewart platform), on Pinocchio. Units are SI
(m, rad, N, N*m); poses are [x, y, z, alpha, beta, gamma] of the ski plate.
The machine, the file formats and the checks are described in docs/ of the
repository (machine.md, formats.md, validation.md).

Outputs appear only when a command succeeds; an existing output is refused
unless --force is given. Errors print one line and exit with status 2.
"""


def positive(text: str) -> float:
    """An argparse type: a finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (np.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number > 0")
    return value


def positive_list(text: str) -> tuple[float, ...]:
    """An argparse type: comma-separated finite numbers > 0 (``1,0.1,0.01``)."""
    parts = [p for p in text.split(",") if p.strip()]
    if not parts:
        raise argparse.ArgumentTypeError(f"{text!r}: give numbers like 1,0.1,0.01")
    return tuple(positive(p) for p in parts)


def name_list(choices: tuple[str, ...]):
    """An argparse type: comma-separated names from ``choices`` (closest suggested)."""
    import difflib

    def parse(text: str) -> tuple[str, ...]:
        names = tuple(p.strip() for p in text.split(",") if p.strip())
        for n in names:
            if n not in choices:
                near = difflib.get_close_matches(n, choices, n=1)
                hint = f" (did you mean {near[0]!r}?)" if near else ""
                raise argparse.ArgumentTypeError(
                    f"unknown {n!r}{hint}; choose from {', '.join(choices)}"
                )
        if not names:
            raise argparse.ArgumentTypeError("give at least one name")
        return names

    return parse


def _add_trajectory_args(s: argparse.ArgumentParser) -> None:
    s.add_argument(
        "--trajectory",
        default="paper",
        help="paper (the seed's eq. 27), carving (a 2.5 s carving turn) or "
        "FILE.csv with columns t,x,y,z,alpha,beta,gamma [s, m, rad] of the left "
        "ski plate (docs/formats.md)",
    )
    s.add_argument(
        "--time-scale",
        type=positive,
        default=1.0,
        help="time scale s: paper at s = 1 is the seed's 200 s quasi-static "
        "motion, s = 0.01 the 2 s dynamic one; carving and CSV motions are "
        "played s times slower",
    )
    s.add_argument(
        "--rate",
        type=positive,
        default=None,
        help="sample rate [Hz] (default: paper 100, carving 1000)",
    )


class _DefaultsFormatter(argparse.HelpFormatter):
    """Help that shows each option's default, where it has a telling one."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        if (
            "%(default)" in text
            or default in (None, False, argparse.SUPPRESS)
            or not action.option_strings
        ):
            return text
        return text + " (default: %(default)s)"


def _add_common(p: argparse.ArgumentParser, defaults: bool) -> None:
    """``--params``, ``--force``, ``--debug``; without defaults after a subcommand."""
    none: dict[str, Any] = {} if defaults else {"default": argparse.SUPPRESS}
    p.add_argument(
        "--params",
        metavar="FILE.toml",
        help="mechanism parameters (default: the machine of docs/machine.md; "
        "layout in docs/formats.md)",
        **none,
    )
    p.add_argument(
        "--force", action="store_true", help="replace existing output files", **none
    )
    p.add_argument(
        "--debug", action="store_true", help="show the traceback of an error", **none
    )


def _add_load(s: argparse.ArgumentParser) -> None:
    s.add_argument(
        "--load",
        choices=("skier", "none"),
        default="none",
        help="skier: the carving skier load of docs/machine.md",
    )


def _add_leg(s: argparse.ArgumentParser, both: bool = False, default="left") -> None:
    choices = ("left", "right", "both") if both else ("left", "right")
    s.add_argument("--leg", choices=choices, default=default, help="which leg")


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors suggest the closest option or command."""

    def error(self, message: str):  # type: ignore[override]
        import difflib
        import re

        m = re.search(r"unrecognized arguments: (\S+)", message)
        if m:
            known = [o for a in self._subcommand_actions() for o in a.option_strings]
            near = difflib.get_close_matches(m.group(1).split("=")[0], known, n=1)
            if near:
                message += f" (did you mean {near[0]}?)"
        return super().error(message)

    def _subcommand_actions(self):
        """Every action of the top level and of every subcommand."""
        acts = list(self._actions)
        for a in self._actions:
            if isinstance(a, argparse._SubParsersAction):
                for sub in a.choices.values():
                    acts += list(sub._actions)
        return acts


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``ski-pin``."""
    fmt = _DefaultsFormatter
    p = _Parser(
        prog="ski-pin",
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    _add_common(p, defaults=True)
    # After the subcommand they must not reset what was given before it.
    sub_common = _Parser(add_help=False)
    _add_common(sub_common, defaults=False)
    sub = p.add_subparsers(dest="command", required=True)
    _add = sub.add_parser

    def add_parser(name: str, **kw):
        return _add(name, parents=[sub_common], formatter_class=fmt, **kw)

    sub.add_parser = add_parser  # type: ignore[method-assign]

    s = sub.add_parser("urdf", help="write the URDF legs, machine and closure sidecars")
    s.add_argument("--out", default="urdf", help="output folder")

    s = sub.add_parser(
        "mobility", help="print the mobility summary (DOF, redundancy, 2T1R)"
    )
    s.add_argument("--samples", type=int, default=100, help="configurations per leg")
    s.add_argument("--seed", type=int, default=0, help="random seed of the poses")

    s = sub.add_parser(
        "ik",
        help="closed-form inverse kinematics of a trajectory to CSV",
        description="Actuator coordinates of a ski-plate trajectory. Input "
        "CSV: t,x,y,z,alpha,beta,gamma [s, m, rad] (docs/formats.md); output: "
        "t[s] and SIDE_L1[m] ... SIDE_L4[m], SIDE_pitch[rad], SIDE_steer[rad].",
    )
    _add_trajectory_args(s)
    _add_leg(s, both=True, default="left")
    s.add_argument("--out", default="out/ik.csv", help="output CSV")

    s = sub.add_parser("dynamics", help="rigid inverse dynamics of a trajectory to CSV")
    _add_trajectory_args(s)
    _add_load(s)
    _add_leg(s, both=True, default="left")
    s.add_argument(
        "--reaction-split",
        choices=("min_norm", "compliant"),
        default="min_norm",
        help="split of the redundant reactions: rigid minimum-norm, or the "
        "compatible split of the elastic bars (adds member forces and the "
        "plate deflection to the CSV)",
    )
    s.add_argument(
        "--reactions",
        action="store_true",
        help="also write every joint's reaction wrench (joint and world axes)",
    )
    s.add_argument("--out", default="out/forces.csv", help="output CSV")

    s = sub.add_parser("replay", help="self-contained HTML replay of a motion")
    _add_trajectory_args(s)
    _add_leg(s, both=True, default="both")
    s.add_argument(
        "--forces",
        action="store_true",
        help="show the actuator forces as bars (rigid inverse dynamics)",
    )
    _add_load(s)
    s.add_argument(
        "--fps", type=positive, default=30.0, help="animation frames per second"
    )
    s.add_argument(
        "--machine", choices=("ski", "stewart"), default="ski", help="which machine"
    )
    s.add_argument("--out", default="out/replay.html", help="output HTML page")

    s = sub.add_parser(
        "workspace", help="workspace map: reachability, conditioning, force"
    )
    s.add_argument("--axes", default="x,z", help="2 or 3 of x,y,z,alpha,beta,gamma")
    s.add_argument(
        "--fix",
        action="append",
        help="NAME=VALUE for another pose coordinate, SI (m, rad) or with a "
        "unit: alpha=20deg, z=920mm; repeatable",
    )
    s.add_argument("--points", type=int, default=41, help="grid points per axis")
    _add_leg(s)
    s.add_argument(
        "--out", default="out/workspace.png", help="PNG (the CSV goes beside)"
    )

    s = sub.add_parser("size", help="actuator sizing over a motion")
    _add_trajectory_args(s)
    _add_load(s)
    _add_leg(s)
    s.add_argument(
        "--ratings",
        metavar="FILE.toml|example",
        help="actuator ratings ([ratings.ACTUATOR] tables, docs/formats.md), or "
        "'example' for the shipped example drives (default: the parameters')",
    )
    s.add_argument(
        "--plot", metavar="FILE.png", help="also plot force against speed per actuator"
    )

    s = sub.add_parser("cue", help="motion cueing: washout of a simulated motion")
    s.add_argument(
        "--input",
        default="ski_run",
        help="ski_run or FILE.csv "
        "(t,fx,fy,fz,wx,wy,wz: specific force [m/s^2], rates [rad/s])",
    )
    s.add_argument("--out", default="out/platform.csv", help="output CSV (PNG beside)")
    s.add_argument("--cue-params", default=None, help="TOML with a [washout] table")
    s.add_argument("--replay", default=None, help="also write an HTML replay here")
    s.add_argument(
        "--dynamics",
        action="store_true",
        help="also run the inverse dynamics and the actuator sizing",
    )

    s = sub.add_parser("validate", help="the validation study (the main job)")
    s.add_argument("--out", default="out/validation", help="report folder")
    s.add_argument(
        "--trajectory",
        default=None,
        help="paper, carving or FILE.csv (default: paper s=1, 0.01 and carving)",
    )
    s.add_argument(
        "--quick", action="store_true", help="0.3 s of each motion (smoke test)"
    )
    s.add_argument("--no-progress", action="store_true", help="no progress bar")
    s.add_argument(
        "--machine",
        choices=("ski", "stewart"),
        default="ski",
        help="the ski simulator (default) or the Stewart platform",
    )

    from ski_pin.validation.controllability import MODELS

    s = sub.add_parser(
        "controllability",
        help="closed-loop tracking with each model's feedforward (the paper's title)",
    )
    s.add_argument(
        "--motion",
        default="paper",
        help="paper (eq. 27), carving (with the skier load) or FILE.csv of the "
        "left ski plate (docs/formats.md)",
    )
    s.add_argument(
        "--time-scales",
        type=positive_list,
        default=None,
        help="comma-separated time scales s (default 1,0.1,0.03,0.01; --quick: 1,0.01)",
    )
    s.add_argument(
        "--models",
        type=name_list(MODELS),
        default=None,
        help=f"comma-separated models (default all: {','.join(MODELS)})",
    )
    s.add_argument("--out", default="out/controllability", help="output folder")
    s.add_argument(
        "--quick",
        action="store_true",
        help="time scales 1 and 0.01, and 5 s of the paper's window at s = 1 "
        "(scaled), instead of its 50 s",
    )
    s.add_argument("--no-progress", action="store_true", help="no progress lines")

    s = sub.add_parser(
        "ablation", help="term-ablation study against the seed's figures"
    )
    _add_leg(s)
    s = sub.add_parser(
        "export", help="export the MuJoCo model (MJCF) built from the parameters"
    )
    s.add_argument("--mjcf", metavar="FILE.xml", required=True, help="output MJCF")
    s.add_argument(
        "--leg", choices=("left", "right", "both"), default="both", help="which leg"
    )

    s = sub.add_parser(
        "check",
        help="check any closed-chain description (URDF + sidecar or robot.yaml, "
        "or MJCF): assembly, freedoms, a motor sweep against Pinocchio and MuJoCo",
    )
    s.add_argument("description", help="FILE.urdf or FILE.xml (MJCF)")
    s.add_argument(
        "--closures",
        metavar="FILE",
        help="the URDF's sidecar (.closures.json) or robot.yaml (default: the "
        "one beside it)",
    )
    s.add_argument("--end-effector", metavar="FRAME", help="end-effector frame")
    s.add_argument(
        "--amplitude", type=float, default=0.1,
        help="each motor's swing about the assembled configuration [rad or m]",
    )  # fmt: skip
    s.add_argument("--duration", type=float, default=1.0, help="of the sweep [s]")
    s.add_argument("--no-mujoco", action="store_true", help="skip the MuJoCo check")
    s.add_argument("--out", default=None, help="output folder (default out/check/NAME)")

    from ski_pin.cli_study import add_parsers

    add_parsers(sub)
    from ski_pin.cli_identify import add_parsers as add_identification

    add_identification(sub)

    s = sub.add_parser("params", help="print or write the parameters in use (TOML)")
    s.add_argument(
        "--dump", metavar="FILE.toml", help="write them here instead of printing"
    )
    return p
