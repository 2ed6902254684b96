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
