"""``ski-pin study`` and ``ski-pin tolerance`` from the shell."""

import pandas as pd

from ski_pin.cli import main

STUDY = """
[study]
sampler = "{sampler}"
n = {n}
seed = 1
metrics = ["coverage", "peak_force_N", "first_frequency_hz"]
duration_s = 0.2
box_points = 3
pareto = ["peak_force_N", "first_frequency_hz"]

[study.parameters]
"geometry.rod_length" = [0.75, 0.90]
"members.piston_rod.outer_diameter" = [0.020, 0.030]
"""


def _config(tmp_path, sampler="latin_hypercube", n=4):
    path = tmp_path / "study.toml"
    path.write_text(STUDY.format(sampler=sampler, n=n))
    return str(path)


def test_a_study_runs_writes_its_plots_and_resumes(tmp_path, capsys):
    out = tmp_path / "r" / "results.parquet"
    args = ["study", "--config", _config(tmp_path), "--scheduler", "serial",
            "--out", str(out), "--no-progress"]  # fmt: skip
    assert main(args) == 0
    df = pd.read_parquet(out)
    assert len(df) == 4 and (df["error_class"] == "").all()
    for suffix in ("_pareto.png", "_parallel.png"):
        assert (tmp_path / "r" / f"results{suffix}").stat().st_size > 10_000
    text = capsys.readouterr().out
    assert "mean cost per design" in text and "compliance" in text
    assert main(args) == 0
    assert "resuming" in capsys.readouterr().err
    # Plotting into figures that exist is refused without --force...
    plot = ["study", "--plot", str(out), "--pareto", "coverage,peak_force_N"]
    before = (tmp_path / "r" / "results_pareto.png").read_bytes()
    assert main(plot) == 2
    assert "--force" in capsys.readouterr().err
    assert (tmp_path / "r" / "results_pareto.png").read_bytes() == before
    assert main(plot + ["--force"]) == 0
    # ...and an unknown metric is named, with the closest one.
    assert (
        main(
            ["study", "--plot", str(out), "--pareto", "peak_force,coverage", "--force"]
        )
        == 2
    )
    assert "did you mean 'peak_force_N'" in capsys.readouterr().err
    # A resume whose study file changed is refused (two studies would mix).
    changed = tmp_path / "changed.toml"
    changed.write_text(STUDY.format(sampler="latin_hypercube", n=6))
    other = ["study", "--config", str(changed), "--scheduler", "serial",
             "--out", str(out), "--no-progress"]  # fmt: skip
    assert main(other) == 2
    err = capsys.readouterr().err
    assert "another study" in err and "n" in err
    assert len(pd.read_parquet(out)) == 4


def test_a_saltelli_study_writes_sobol_indices(tmp_path):
    out = tmp_path / "s.parquet"
    cfg = _config(tmp_path, "saltelli", 4)
    args = ["study", "--config", cfg, "--scheduler", "serial", "--out", str(out)]
    assert main(args + ["--no-progress"]) == 0
    idx = pd.read_csv(tmp_path / "s_sobol.csv")
    assert set(idx["metric"]) == {"coverage", "peak_force_N", "first_frequency_hz"}
    assert idx[["S1", "ST"]].notna().all().all()  # constant metrics say so, not NaN
    assert (idx.loc[idx["metric"] == "coverage", "note"].str.contains("constant")).all()


def test_bad_study_files_are_named(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(STUDY.format(sampler="sobolish", n=4))
    assert main(["study", "--config", str(bad), "--scheduler", "serial"]) == 2
    assert "bad.toml" in capsys.readouterr().err
    assert main(["study", "--config", _config(tmp_path), "--scheduler", "udp://x",
                 "--out", str(tmp_path / "x.parquet")]) == 2  # fmt: skip
    assert "--scheduler" in capsys.readouterr().err
    assert main(["study", "--config", _config(tmp_path), "--out", "x.csv"]) == 2
    assert ".parquet" in capsys.readouterr().err


def test_tolerance_writes_the_histograms(tmp_path, capsys):
    out = tmp_path / "tol.parquet"
    args = ["tolerance", "--sigma", "0.05mm", "--n", "3", "--samples", "3"]
    args += ["--scheduler", "serial", "--out", str(out), "--no-progress"]
    assert main(args) == 0
    df = pd.read_parquet(out)
    assert len(df) == 3 and df["pose_error_z_mm"].gt(0).all()
    assert out.with_suffix(".png").stat().st_size > 10_000
    assert "95th percentile" in capsys.readouterr().out


def test_the_shipped_example_study_reads():
    from pathlib import Path

    from ski_pin.studies.config import read_study

    cfg = read_study(Path(__file__).resolve().parents[2] / "examples" / "study.toml")
    assert cfg.n == 64 and cfg.sampler == "latin_hypercube"
    assert "first_frequency_hz" in cfg.metrics
