"""The ``identify``, ``excite`` and ``calibrate`` subcommands."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

__all__ = ["add_parsers", "cmd_calibrate", "cmd_excite", "cmd_identify"]


def add_parsers(sub) -> None:
    """Register the three subcommands on ``sub``."""
    s = sub.add_parser(
        "identify",
        help="identify a leg's masses, inertias and friction from measured forces",
    )
    s.add_argument("measured", metavar="MEASURED.csv",
                   help="t,x,y,z,alpha,beta,gamma and a force column per actuator "
                   "(docs/formats.md)")  # fmt: skip
    s.add_argument("--leg", choices=("left", "right"), default="left", help="which leg")
    s.add_argument("--no-friction", action="store_true", help="no friction terms")
    s.add_argument(
        "--smoothing",
        type=float,
        default=None,
        help="pose spline smoothing lam [s^3] (default 1e-9; 0: interpolate)",
    )
    s.add_argument("--out", default="out/identification", help="output folder")
    s = sub.add_parser("excite", help="an optimised excitation motion to measure")
    s.add_argument("--leg", choices=("left", "right"), default="left", help="which leg")
    s.add_argument("--duration", type=float, default=20.0, help="[s]")
    s.add_argument("--harmonics", type=int, default=5, help="Fourier harmonics")
    s.add_argument("--seed", type=int, default=0, help="seed of the random start")
    s.add_argument("--out", required=True, help="trajectory CSV to write")
    s = sub.add_parser(
        "calibrate", help="calibrate a leg's seven lengths from poses and actuators"
    )
    s.add_argument("measured", metavar="MEASURED.csv",
                   help="x,y,z,alpha,beta,gamma and the actuator positions L1...steer "
                   "[m, rad] (docs/formats.md)")  # fmt: skip
    s.add_argument("--leg", choices=("left", "right"), default="left", help="which leg")
    s.add_argument("--out", default="out/calibration", help="output folder")


def _progress(args, text: str) -> None:
    print(text, file=sys.stderr, flush=True)


def cmd_identify(args: argparse.Namespace, params) -> int:
    """``ski-pin identify``: the TOML, a Markdown table, two figures."""
    from ski_pin.identification import Measurements, identify
    from ski_pin.identification.report import identification_markdown
    from ski_pin.machines.ski.leg import Leg
    from ski_pin.viz.identification_plots import fit_plot, residual_histogram

    leg = Leg(args.leg, params)
    smoothing = 1e-9 if args.smoothing is None else (args.smoothing or None)
    m = Measurements.from_csv(args.measured, leg.actuator_names, smoothing=smoothing)
    folder = args.outputs.folder(Path(args.out))
    _progress(
        args,
        f"identify: {len(m)} samples of the {args.leg} leg "
        f"({m.time[-1] - m.time[0]:.3g} s)",
    )
    idf = identify(leg, m, friction=not args.no_friction)
    _progress(
        args,
        f"identify: {len(idf.beta)} base parameters, condition number "
        f"{idf.condition_number:.3g}",
    )
    idf.to_toml(folder / "identified.toml")
    fitted = m.forces - idf.residuals
    units = [u.replace("*", " ") for u in leg.actuator_units]
    title = f"{Path(args.measured).name}: measured and identified forces"
    fit_plot(folder / "identification_fit.png", title, m.time, m.forces, fitted,
             leg.actuator_names, units)  # fmt: skip
    residual_histogram(folder / "identification_residuals.png", "fit residuals",
                       idf.residuals, leg.actuator_names, units)  # fmt: skip
    (folder / "identification.md").write_text(identification_markdown(idf, m))
    worst = np.max(
        idf.fit_residual / np.maximum(np.sqrt(np.mean(m.forces**2, axis=0)), 1e-12)
    )
    print(
        f"identified {len(idf.beta)} base parameters (condition number "
        f"{idf.condition_number:.3g}); fit residual at most {100 * worst:.3g} % of "
        f"an actuator's RMS force; {args.out}/identified.toml, identification.md"
    )
    return 0


def cmd_excite(args: argparse.Namespace, params) -> int:
    """``ski-pin excite``: the excitation trajectory CSV."""
    from ski_pin.identification import condition_number, excitation
    from ski_pin.machines.ski.leg import Leg

    leg = Leg(args.leg, params)
    _progress(args, "excite: optimising the Fourier coefficients (about 10 s)")
    traj = excitation(
        leg, duration=args.duration, harmonics=args.harmonics, seed=args.seed
    )
    out = args.outputs.file(Path(args.out))
    traj.to_csv(out, overwrite=True)
    print(
        f"wrote {args.out}: {len(traj)} samples, {traj.duration:g} s; base-regressor "
        f"condition number {condition_number(leg, traj):.3g}"
    )
    return 0


def cmd_calibrate(args: argparse.Namespace, params) -> int:
    """``ski-pin calibrate``: calibrated TOML and the identifiability report."""
    from ski_pin._tables import read_series
    from ski_pin.identification import calibrate
    from ski_pin.identification.report import calibration_markdown
    from ski_pin.machines.ski.leg import Leg

    leg = Leg(args.leg, params)
    cols = ["x", "y", "z", "alpha", "beta", "gamma", *leg.actuator_names]
    header = _header_or(args.measured, cols)
    has_t = len(header) == len(cols) + 1
    data = read_series(args.measured, header, min_samples=7, time_first=has_t)
    poses = data[:, 1:7] if has_t else data[:, :6]
    act = data[:, 7:] if has_t else data[:, 6:]
    folder = args.outputs.folder(Path(args.out))
    cal = calibrate(leg, poses, act)
    cal.to_toml(folder / "calibrated.toml")
    (folder / "calibration.md").write_text(calibration_markdown(cal))
    print(
        f"calibrated {len(cal.geometry)} lengths from {len(poses)} poses: rank "
        f"{cal.rank}, RMS residual {1e6 * cal.rms_residual_m:.3g} um; "
        f"{args.out}/calibrated.toml, calibration.md"
    )
    return 0


def _header_or(path, cols):
    """The file's own header if it is ``[t,] cols`` (units allowed), else ``cols``."""
    import csv

    from ski_pin._tables import split_unit

    try:
        with open(path, newline="") as f:
            header = next(csv.reader(f), [])
    except OSError:
        return cols
    names = [split_unit(h)[0] for h in header]
    if names in (cols, ["t", *cols]):
        return [h.strip() for h in header]
    return cols
