"""The day-of-use slips: each reproduced, each with the message a user needs."""

import pytest

from ski_pin import Leg, Mechanism, StewartPlatform, carving
from ski_pin.cli import main
from ski_pin.engine.simulation import tracking_controller
from ski_pin.exceptions import InputError, SimulationDivergedError, StrokeLimitError


def test_a_failed_run_claims_no_file(tmp_path, capsys):
    out = tmp_path / "urdf"
    out.mkdir()
    (out / "left_leg.urdf").write_text("mine")
    assert main(["urdf", "--out", str(out)]) == 2
    captured = capsys.readouterr()
    assert "wrote" not in captured.out and "--force" in captured.err
    assert (out / "left_leg.urdf").read_text() == "mine"  # the user's file kept
    assert main(["ik", "--trajectory", "carving", "--out", str(tmp_path)]) == 2
    assert "is a folder" in capsys.readouterr().err
    assert main(["urdf", "--out", str(tmp_path / "new")]) == 0
    assert capsys.readouterr().out.count("wrote") >= 4  # after the files exist


def test_ctrl_c_prints_one_line_and_exits_130(monkeypatch, capsys, tmp_path):
    import ski_pin.cli as cli

    def interrupted(args):
        print(f"wrote {tmp_path / 'x.csv'}")
        raise KeyboardInterrupt

    monkeypatch.setitem(cli.HANDLERS, "ik", interrupted)
    assert (
        main(["ik", "--trajectory", "carving", "--out", str(tmp_path / "x.csv")]) == 130
    )
    captured = capsys.readouterr()
    assert captured.err.strip() == "ski-pin ik: interrupted; nothing was written"
    assert "wrote" not in captured.out and not (tmp_path / "x.csv").exists()


def test_typos_get_the_closest_name(capsys):
    with pytest.raises(SystemExit):
        main(["ik", "--trajectroy", "carving", "--out", "x.csv"])
    assert "did you mean --trajectory?" in capsys.readouterr().err
    assert main(["ik", "--trajectory", "carvng", "--out", "x.csv"]) == 2
    assert "did you mean 'carving'" in capsys.readouterr().err
    assert (
        main(["tolerance", "--sigma", "0.1mm", "--motion", "carving", "--n", "2"]) == 2
    )
    assert "did you mean 'carving_skier'" in capsys.readouterr().err


def test_a_coarse_step_diverges_with_a_hint_on_every_integrator():
    leg = Leg("left")
    traj = carving(200.0)
    ref = leg.inverse_dynamics(traj)
    for integrator in ("rk4", "midpoint", "euler"):
        with pytest.raises(SimulationDivergedError, match="finer"):
            leg.simulate(
                traj, tracking_controller(leg, ref, 2e4, 300), integrator=integrator
            )


def test_stroke_errors_say_what_to_do():
    generic = Mechanism.from_files("urdf/left_leg.urdf")
    with pytest.raises(StrokeLimitError, match="q_guess"):
        generic.inverse_kinematics([0, 0.32, 0.92, 0, 0.05, 0.1])
    with pytest.raises(StrokeLimitError, match="for_right_leg"):
        Leg("right").inverse_dynamics(carving(100.0))


def test_python_errors_do_not_leak(tmp_path, capsys):
    assert main(["mobility", "--samples", "0"]) == 2
    assert "--samples >= 1" in capsys.readouterr().err
    partial = tmp_path / "p.toml"
    partial.write_text("[geometry]\nrod_length = 0.8\n")
    assert main(["params", "--params", str(partial)]) == 2
    assert "params --dump" in capsys.readouterr().err
    with pytest.raises(InputError, match=r"\(6,\)"):
        StewartPlatform().inverse_kinematics([0, 0, 1.0])


def test_the_stewart_replay_refuses_ski_options_and_the_legend_names_the_load(
    tmp_path, capsys
):
    assert main(["replay", "--machine", "stewart", "--trajectory", "carving",
                 "--out", str(tmp_path / "s.html")]) == 2  # fmt: skip
    assert "ski motion" in capsys.readouterr().err
    assert (
        main(
            [
                "replay",
                "--machine",
                "stewart",
                "--forces",
                "--out",
                str(tmp_path / "s.html"),
            ]
        )
        == 2
    )
    page = tmp_path / "c.html"
    assert main(["replay", "--trajectory", "carving", "--rate", "50", "--leg", "left",
                 "--forces", "--load", "skier", "--out", str(page)]) == 0  # fmt: skip
    assert "rigid inverse dynamics, the skier load" in page.read_text()


def test_tables_never_run_numbers_together():
    from ski_pin._tables import text_table

    lines = text_table(["channel", "a", "b"], [["pitch", "7.394e-19", "5.833e-20"]])
    assert "7.394e-19  5.833e-20" in lines[1]
    assert len(lines[0]) == len(lines[1])


def test_a_three_axis_workspace_says_why_it_draws_no_figure(tmp_path, capsys):
    out = tmp_path / "m3.png"
    args = ["workspace", "--axes", "x,z,alpha", "--points", "3", "--out", str(out)]
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "no figure: heatmaps need 2 axes" in text and not out.exists()
    assert (tmp_path / "m3.csv").exists()


def test_a_study_on_two_workers_ends_quietly(tmp_path, capsys):
    study = tmp_path / "s.toml"
    study.write_text(
        '[study]\nsampler = "latin_hypercube"\nn = 2\nseed = 1\n'
        'metrics = ["coverage", "peak_force_N"]\nduration_s = 0.1\nbox_points = 3\n'
        'pareto = ["coverage", "peak_force_N"]\n\n[study.parameters]\n'
        '"geometry.rod_length" = [0.75, 0.9]\n'
    )
    out = tmp_path / "r.parquet"
    args = ["study", "--config", str(study), "--workers", "2", "--out", str(out),
            "--no-progress"]  # fmt: skip
    assert main(args) == 0
    assert main(args) == 0  # the resume that once ended in heartbeat errors
    err = capsys.readouterr().err
    assert "heartbeat" not in err and "Traceback" not in err
    assert len(err.splitlines()) <= 6, err


def test_ctrl_c_during_a_two_worker_study_prints_one_line_and_keeps_the_results(
    tmp_path,
):
    # The terminal sends SIGINT to the whole process group, Dask's workers
    # included: the run must still end with ski-pin's one line, exit 130, and
    # a results file that a rerun resumes. The run starts with SIGINT at its
    # default, as from a terminal: a process started with SIGINT ignored (a
    # background job of a script, nohup) keeps it ignored, and Python then
    # installs no KeyboardInterrupt; this test once failed for that alone
    # when the suite itself ran as such a job.
    import os
    import signal
    import subprocess
    import sys
    import time

    import pandas as pd

    study = tmp_path / "s.toml"
    study.write_text(
        '[study]\nsampler = "latin_hypercube"\nn = 4000\nseed = 1\n'
        'metrics = ["coverage", "peak_force_N"]\nduration_s = 0.1\nbox_points = 3\n'
        'pareto = ["coverage", "peak_force_N"]\n\n[study.parameters]\n'
        '"geometry.rod_length" = [0.75, 0.9]\n'
    )
    out = tmp_path / "r.parquet"
    proc = subprocess.Popen(
        [sys.executable, "-m", "ski_pin.cli", "study", "--config", str(study),
         "--workers", "2", "--out", str(out), "--no-progress"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )  # fmt: skip
    deadline = time.time() + 120
    while not out.exists() and time.time() < deadline:  # some designs done
        time.sleep(0.5)
    # 4000 designs take minutes: the run is surely still going (with 400 a
    # loaded machine once finished them before the signal arrived).
    assert proc.poll() is None, "the study ended before it could be interrupted"
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert lines[-1].startswith("ski-pin study: interrupted; the designs"), err
    assert "Traceback" not in err and len(lines) <= 3, err
    done = pd.read_parquet(out)
    assert 0 < len(done) < 4000
