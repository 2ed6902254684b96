"""``ski-pin study`` and ``ski-pin tolerance``: design studies from the shell.

The results file is the study's own: it is written as designs finish, and a
rerun with the same ``--out`` resumes it (``--force`` starts it anew). The
plots beside it are derived from it and rewritten on every run (each one
printed).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
from pathlib import Path
from typing import Any, Iterator

from ski_pin.exceptions import InputError, choices_hint

__all__ = ["add_parsers", "cmd_study", "cmd_tolerance"]


@contextlib.contextmanager
def _executor(args: argparse.Namespace) -> Iterator[Any]:
    """The executor the options name; a local cluster lives only inside."""
    from ski_pin.studies import local_cluster

    where = args.scheduler
    if where == "serial":
        yield None
    elif where == "processes":
        yield "processes"
    elif where == "local":
        with local_cluster(args.workers, dashboard=args.dashboard) as client:
            if args.dashboard:
                print(f"dashboard: {client.dashboard_link}")
            yield client
    elif where.startswith("tcp://") or where.startswith("tls://"):
        from distributed import Client

        print(f"connecting to the scheduler the user named: {where}")
        with Client(where) as client:
            yield client
    else:
        raise InputError(
            f"--scheduler {where!r}: use local, processes, serial or tcp://HOST:PORT"
        )


def _results_path(args: argparse.Namespace) -> Path:
    out = Path(args.out)
    if out.suffix != ".parquet":
        raise InputError(f"--out {out}: the results file must end in .parquet")
    out.parent.mkdir(parents=True, exist_ok=True)
    if out.exists():
        if args.force:
            out.unlink()
            print(f"--force: starting {out} anew (the earlier results are removed)",
                  file=sys.stderr)  # fmt: skip
        else:
            print(f"resuming {out}: its finished designs are kept and not rerun",
                  file=sys.stderr)  # fmt: skip
    return out


class _Redraw:
    """Outputs that a study run owns: its figures are redrawn in place."""

    @staticmethod
    def file(path: Path) -> Path:
        return Path(path)


def _write_plots(results: Path, config: dict, df, outputs) -> None:
    import numpy as np

    from ski_pin.studies.sensitivity import sobol_indices
    from ski_pin.viz.study_plots import parallel_plot, pareto_plot, sobol_plot

    stem = results.with_suffix("")
    x, y = config["pareto"]
    for m in (x, y):
        if m not in df.columns or m in ("error_class", "error"):
            metrics = [c for c in config["metrics"] if c in df.columns]
            raise InputError(
                f"--pareto: no metric {m!r} in {results.name}"
                + choices_hint(m, metrics)
            )
    png = Path(f"{stem}_pareto.png")
    pareto_plot(
        outputs.file(png), f"{results.name}: Pareto front of {x} and {y}", df, x, y
    )
    print(f"wrote {png}")
    cols = list(config["parameters"]) + list(config["metrics"])
    png = Path(f"{stem}_parallel.png")
    parallel_plot(
        outputs.file(png), f"{results.name}: parallel coordinates", df, cols, y
    )
    print(f"wrote {png}")
    if config["sampler"] == "saltelli":
        idx = sobol_indices(
            {k: tuple(v) for k, v in config["parameters"].items()},
            df,
            config["metrics"],
        )
        csv = Path(f"{stem}_sobol.csv")
        idx.to_csv(outputs.file(csv), index=False)
        png = Path(f"{stem}_sobol.png")
        sobol_plot(outputs.file(png), f"{results.name}: Sobol indices (SALib)", idx)
        print(f"wrote {csv} {png}")
    ok = int(np.sum(df["error_class"] == ""))
    print(f"{results}: {len(df)} designs, {ok} evaluated, {len(df) - ok} with errors")


def cmd_study(args: argparse.Namespace, params) -> int:
    """``ski-pin study``: run a study file, or plot a results file."""
    import pandas as pd

    from ski_pin.studies import Study
    from ski_pin.studies.config import read_study

    if args.plot:
        results = Path(args.plot)
        side = Path(f"{results}.study.json")
        if not results.exists():
            raise InputError(f"--plot {results}: no such results file")
        if not side.exists():
            raise InputError(f"--plot {results}: no {side.name} beside it (the study)")
        config = json.loads(side.read_text())
        if args.pareto:
            config["pareto"] = [m.strip() for m in args.pareto.split(",")]
            if len(config["pareto"]) != 2:
                raise InputError("--pareto needs two metrics: M1,M2")
        _write_plots(results, config, pd.read_parquet(results), args.outputs)
        return 0
    if not args.config:
        raise InputError("study: give --config STUDY.toml (or --plot RESULTS.parquet)")
    cfg = read_study(args.config)
    study = Study(
        cfg.parameters,
        metrics=cfg.metrics,
        motions=cfg.motions,
        required_box=cfg.required_box or None,
        nominal=params,
        duration_s=cfg.duration_s,
        box_points=cfg.box_points,
    )
    if cfg.sampler == "grid":
        designs = study.grid(cfg.n)
    elif cfg.sampler == "saltelli":
        designs = study.saltelli(cfg.n, cfg.seed)
    else:
        designs = study.latin_hypercube(cfg.n, cfg.seed)
    side = Path(f"{args.out}.study.json")
    if Path(args.out).exists() and side.exists() and not args.force:
        earlier = json.loads(side.read_text())
        now = json.loads(json.dumps(cfg.to_json()))
        changed = sorted(
            k for k in set(earlier) | set(now) if earlier.get(k) != now.get(k)
        )
        if changed:
            raise InputError(
                f"{args.out} holds the results of another study ({side.name} differs "
                f"in {', '.join(changed)}): resuming would mix two studies; pass "
                "--force to start anew, or --out another file (nothing was written)"
            )
    out = _results_path(args)
    side.write_text(json.dumps(cfg.to_json(), indent=1))
    print(
        f"{len(designs)} designs ({cfg.sampler}) on {args.scheduler}", file=sys.stderr
    )
    with _executor(args) as ex:
        df = study.run(
            designs, executor=ex, workers=args.workers,
            progress=not args.no_progress, resume=out,
        )  # fmt: skip
    # A run (or a resume) redraws its own results' figures beside them.
    _write_plots(out, cfg.to_json(), df, _Redraw())
    cost = [c for c in df.columns if c.startswith("seconds_")]
    if cost:
        print("mean cost per design [s]: " + ", ".join(
            f"{c.removeprefix('seconds_')} {df[c].mean():.3g}" for c in cost
        ) + " (the first group of a design also builds its two legs, about 0.4 s; "
            "with N workers on shared cores each takes longer)")  # fmt: skip
    return 0


def _length(text: str) -> float:
    """A length [m], or with a ``mm`` or ``um`` suffix."""
    t = text.strip()
    for suffix, scale in (("mm", 1e-3), ("um", 1e-6), ("m", 1.0)):
        if t.endswith(suffix):
            t, factor = t[: -len(suffix)], scale
            break
    else:
        factor = 1.0
    try:
        return float(t) * factor
    except ValueError as exc:
        raise InputError(f"--sigma {text!r}: not a length (e.g. 0.1mm)") from exc


def cmd_tolerance(args: argparse.Namespace, params) -> int:
    """``ski-pin tolerance``: Monte Carlo of manufacturing errors."""
    from ski_pin.studies import tolerance_study
    from ski_pin.viz.study_plots import tolerance_plot

    sigma = _length(args.sigma)
    out = _results_path(args)
    with _executor(args) as ex:
        df = tolerance_study(
            sigma, args.n, args.seed, nominal=params, motion=args.motion,
            samples=args.samples, executor=ex, workers=args.workers,
            progress=not args.no_progress, resume=str(out),
        )  # fmt: skip
    png = out.with_suffix(".png")
    failed = df[df["error_class"] != ""] if "error_class" in df.columns else df.iloc[:0]
    ok = df.drop(failed.index)
    if ok.empty:
        raise InputError(
            f"tolerance: all {len(df)} samples failed "
            f"({failed['error_class'].iloc[0]}: {failed['error'].iloc[0]}); sigma = "
            f"{sigma * 1e3:.3g} mm is likely too large for the geometry to assemble"
        )
    tolerance_plot(
        png,
        f"pose error of the plate with geometry errors of sigma = {sigma * 1e3:.3g} mm "
        f"({len(ok)} samples, {args.motion}, the nominal controller's commands)",
        ok,
    )
    cols = [c for c in df.columns if c.startswith("pose_error_")]
    print(f"wrote {out} {png}")
    if len(failed):
        kinds = ", ".join(sorted(set(failed["error_class"])))
        print(
            f"  {len(failed)} of {len(df)} samples failed ({kinds}; see the error "
            f"column of {out.name}): the figures below are of the {len(ok)} others"
        )
    for c in cols:
        print(
            f"  {c}: 95th percentile {ok[c].quantile(0.95):.3g}, max {ok[c].max():.3g}"
        )
    return 0


def add_parsers(sub) -> None:
    """The ``study`` and ``tolerance`` subcommands."""
    for name, helptext in (
        ("study", "a design study (sweep, Latin hypercube, Sobol) on Dask"),
        ("tolerance", "Monte Carlo of manufacturing errors: the plate's pose error"),
    ):
        s = sub.add_parser(name, help=helptext)
        s.add_argument(
            "--scheduler", default="local",
            help="local (a LocalCluster on 127.0.0.1, default), processes, serial, "
            "or tcp://HOST:PORT of a running Dask scheduler",
        )  # fmt: skip
        s.add_argument("--workers", type=int, default=None, help="worker processes")
        s.add_argument(
            "--dashboard", action="store_true",
            help="serve the local cluster's dashboard on 127.0.0.1:8787",
        )  # fmt: skip
        s.add_argument("--no-progress", action="store_true", help="no progress bar")
        if name == "study":
            s.add_argument("--config", help="the study file (TOML, docs/formats.md)")
            s.add_argument(
                "--out", default="out/study/results.parquet",
                help="results (Parquet; resumed when it exists, --force starts anew)",
            )  # fmt: skip
            s.add_argument("--plot", metavar="RESULTS.parquet", help="only plot these")
            s.add_argument("--pareto", metavar="M1,M2", help="the two Pareto metrics")
        else:
            s.add_argument(
                "--sigma", required=True,
                help="standard deviation of every joint position and length "
                "(m, or with mm / um)",
            )  # fmt: skip
            s.add_argument("--n", type=int, default=200, help="Monte Carlo samples")
            s.add_argument("--seed", type=int, default=0)
            s.add_argument(
                "--samples", type=int, default=12, help="poses of the motion"
            )
            s.add_argument(
                "--motion", default="carving_skier",
                help="the motion: paper_s1, paper_s0.01 or carving_skier",
            )  # fmt: skip
            s.add_argument(
                "--out", default="out/tolerance/tolerance.parquet",
                help="results (Parquet; resumed when it exists)",
            )  # fmt: skip
