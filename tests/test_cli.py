"""The command line as a new user meets it: errors, outputs, options."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ski_pin.cli import main
from ski_pin.machines.ski.motions import carving, paper


def run(*argv, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "ski_pin.cli", *argv],
        capture_output=True,
        text=True,
        cwd=cwd,
    )


@pytest.mark.parametrize(
    "argv, option",
    [
        (["workspace", "--fix", "alpha=20degs", "--points", "3"], "--fix"),
        (["dynamics", "--time-scale", "0"], "--time-scale"),
        (["dynamics", "--time-scale", "-1"], "--time-scale"),
        (["workspace", "--axes", "x,q"], "--axes"),
        (["ik", "--trajectory", "no_such_file.csv"], "no_such_file.csv"),
    ],
)
def test_bad_input_is_one_error_line_with_exit_status_2(tmp_path, argv, option):
    r = run(*argv, "--out", str(tmp_path / "o.csv"), cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if "error:" in ln]
    assert len(lines) == 1 and option in lines[0], r.stderr
    assert "Traceback" not in r.stderr
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_debug_shows_the_traceback(tmp_path):
    r = run("workspace", "--axes", "x,q", "--debug", cwd=tmp_path)
    assert r.returncode != 0 and "Traceback" in r.stderr


def test_a_unit_suffix_is_understood_on_fix(tmp_path):
    a, b = tmp_path / "a.png", tmp_path / "b.png"
    assert (
        main(["workspace", "--fix", "alpha=20deg", "--points", "3", "--out", str(a)])
        == 0
    )
    assert main(["workspace", "--fix", f"alpha={np.radians(20)}", "--points", "3",
                 "--out", str(b)]) == 0  # fmt: skip
    assert a.with_suffix(".csv").read_text() == b.with_suffix(".csv").read_text()


def test_time_scale_is_honoured_for_carving_and_csv(tmp_path):
    for traj_arg in ("carving", None):
        if traj_arg is None:
            f = tmp_path / "turn.csv"
            carving(200.0).to_csv(f)
            traj_arg = str(f)
        outs = []
        for s in ("1", "0.5"):
            out = tmp_path / f"ik_{s}_{len(outs)}_{traj_arg[-5:]}.csv"
            r = run(
                "ik", "--trajectory", traj_arg, "--time-scale", s, "--out", str(out)
            )
            assert r.returncode == 0, r.stderr
            outs.append(np.loadtxt(out, delimiter=",", skiprows=1))
        # The same path, played twice as fast: times halve, positions stay.
        np.testing.assert_allclose(outs[1][:, 0], 0.5 * outs[0][:, 0], rtol=1e-12)
        np.testing.assert_allclose(outs[1][:, 1:], outs[0][:, 1:], atol=1e-12)


def test_params_works_before_and_after_the_subcommand(tmp_path):
    from ski_pin import MechanismParameters

    toml = tmp_path / "long_rods.toml"
    text = (
        __import__("importlib.resources", fromlist=["files"])
        .files("ski_pin.machines.ski")
        .joinpath("data/default.toml")
        .read_text()
    )
    toml.write_text(text.replace("gravity = 9.81", "gravity = 3.71"))  # Mars
    assert MechanismParameters.from_toml(toml).gravity == 3.71
    before, after, default = (tmp_path / n for n in ("b.csv", "a.csv", "d.csv"))
    assert main(["--params", str(toml), "dynamics", "--out", str(before)]) == 0
    assert main(["dynamics", "--params", str(toml), "--out", str(after)]) == 0
    assert main(["dynamics", "--out", str(default)]) == 0
    assert before.read_text() == after.read_text()
    b = np.loadtxt(before, delimiter=",", skiprows=1)
    d = np.loadtxt(default, delimiter=",", skiprows=1)
    # Quasi-static paper motion: the gravity-borne L2 force scales with g.
    np.testing.assert_allclose(b[:, 2], d[:, 2] * 3.71 / 9.81, rtol=1e-3)


def test_an_existing_output_is_refused_unless_forced(tmp_path):
    out = tmp_path / "ik.csv"
    out.write_text("mine\n")
    r = run("ik", "--out", str(out))
    assert r.returncode == 2 and "--force" in r.stderr
    assert out.read_text() == "mine\n"  # untouched
    assert run("ik", "--out", str(out), "--force").returncode == 0
    assert out.read_text().startswith("t[s],left_L1[m]")


def test_output_folders_are_created_only_when_the_run_succeeds(tmp_path):
    bad = paper(literal_pitch=True, rate_hz=1.0)  # leaves the pitch stroke
    f = tmp_path / "lit.csv"
    bad.to_csv(f)
    out = tmp_path / "new" / "sub" / "ik.csv"
    r = run("ik", "--trajectory", str(f), "--out", str(out))
    assert r.returncode == 2 and "pitch" in r.stderr
    assert not (tmp_path / "new").exists()
    assert run("ik", "--out", str(out)).returncode == 0
    assert out.exists()
    # No partial file is ever left beside the output.
    assert sorted(p.name for p in out.parent.iterdir()) == ["ik.csv"]


@pytest.mark.slow
def test_validate_replaces_only_its_own_earlier_outputs(tmp_path):
    out = tmp_path / "report"
    out.mkdir()
    (out / "notes.txt").write_text("the user's own file\n")
    first = run("validate", "--quick", "--no-progress", "--out", str(out))
    assert first.returncode == 0, first.stderr
    manifest = json.loads((out / ".ski-pin-manifest.json").read_text())
    assert "paper_s1_left_forces.csv" in manifest["files"]
    # Again without --force: refused, the report untouched.
    again = run("validate", "--quick", "--no-progress", "--out", str(out),
                "--trajectory", "carving")  # fmt: skip
    assert again.returncode == 2 and "--force" in again.stderr
    assert (out / "paper_s1_left_forces.csv").exists()
    # With --force and only carving: the earlier paper files go, the user's stay.
    forced = run("validate", "--quick", "--no-progress", "--out", str(out),
                 "--trajectory", "carving", "--force")  # fmt: skip
    assert forced.returncode == 0, forced.stderr
    names = {p.name for p in out.iterdir()}
    assert "notes.txt" in names
    assert not any(n.startswith("paper_") for n in names)
    assert "carving_skier_left_forces.csv" in names


def test_a_failed_validate_leaves_no_folder(tmp_path):
    f = tmp_path / "lit.csv"
    paper(literal_pitch=True, rate_hz=1.0).to_csv(f)
    out = tmp_path / "D"
    r = run("validate", "--quick", "--no-progress", "--trajectory", str(f),
            "--out", str(out))  # fmt: skip
    assert r.returncode == 2 and "stroke" in r.stderr
    assert not out.exists()


def test_help_shows_defaults_and_the_trajectory_columns():
    r = run("ik", "--help")
    assert "t,x,y,z,alpha,beta,gamma" in r.stdout
    assert "(default: out/ik.csv)" in r.stdout
    assert "s = 0.01 the 2 s" in " ".join(r.stdout.split())
    top = run("--help").stdout
    assert "docs/" in top and "--force" in top


def test_export_mjcf_loads_and_is_the_cross_check_model(tmp_path):
    import mujoco

    from ski_pin.validation.mujoco import build_mujoco_model

    out = tmp_path / "machine.xml"
    assert main(["export", "--mjcf", str(out)]) == 0
    loaded = mujoco.MjModel.from_xml_path(str(out))
    built = build_mujoco_model(side="both")
    assert (loaded.nbody, loaded.njnt, loaded.neq) == (
        built.nbody,
        built.njnt,
        built.neq,
    )
    # MuJoCo's XML writer keeps 6 significant digits (the CLI says so).
    np.testing.assert_allclose(loaded.body_mass, built.body_mass, rtol=5e-6)
    np.testing.assert_allclose(loaded.body_inertia, built.body_inertia, rtol=5e-6)
    np.testing.assert_allclose(loaded.opt.gravity, built.opt.gravity)
    assert loaded.opt.timestep == built.opt.timestep


def test_params_dump_round_trips(tmp_path):
    from ski_pin import MechanismParameters
    from ski_pin.machines.ski.ratings import example_ratings_path, read_ratings

    out = tmp_path / "in_use.toml"
    assert main(["params", "--dump", str(out)]) == 0
    assert MechanismParameters.from_toml(out) == MechanismParameters.default()
    # With ratings, and from a file given with --params.
    rated = MechanismParameters.default().replace(
        ratings=read_ratings(example_ratings_path())
    )
    from ski_pin.machines.ski.parameter_file import to_toml

    again = tmp_path / "rated.toml"
    again.write_text(to_toml(rated))
    twice = tmp_path / "twice.toml"
    assert main(["params", "--params", str(again), "--dump", str(twice)]) == 0
    assert MechanismParameters.from_toml(twice) == rated


def test_size_shows_units_and_the_margins_of_the_example_ratings(tmp_path, capsys):
    png = tmp_path / "size.png"
    argv = ["size", "--trajectory", "carving", "--rate", "100", "--load", "skier"]
    assert main(argv + ["--ratings", "example", "--plot", str(png)]) == 0
    text = capsys.readouterr().out
    # Each value carries its unit; no two columns run together.
    assert (
        "peak P [W]" in text and " N m" in text and " m/s" in text and "rad/s" in text
    )
    assert "margins: rating / peak" in text
    assert "fastest playable time scale" in text
    # The L1 force margin is the example rating over the peak force.
    from ski_pin.machines.ski.ratings import example_ratings_path, read_ratings

    l1 = next(ln for ln in text.splitlines() if ln.startswith("L1 "))
    peak = float(l1.split()[1])  # "L1  519.2 N  ..."
    margin = float(l1.split()[-1].split("/")[0])
    rated = read_ratings(example_ratings_path())[0].force
    assert margin == pytest.approx(rated / peak, abs=0.006)
    assert png.stat().st_size > 10_000


def test_a_length_in_millimetres_gets_a_units_hint():
    from importlib import resources

    from ski_pin import MechanismParameters, ParameterError

    text = resources.files("ski_pin.machines.ski").joinpath("data/default.toml")
    bad = text.read_text().replace("rod_length = 0.80", "rod_length = 800")
    with pytest.raises(ParameterError, match="in millimetres this would be 0.8 m"):
        MechanismParameters.from_toml_string(bad)
    degrees = text.read_text().replace(
        "pitch = [-0.5235987755982988, 0.5235987755982988]", "pitch = [-30, 30]"
    )
    with pytest.raises(ParameterError, match="look like degrees"):
        MechanismParameters.from_toml_string(degrees)


def test_api_misuse_raises_the_packages_errors():
    from ski_pin import InputError, Leg

    with pytest.raises(InputError, match="unknown side 'up'"):
        Leg("up")
    leg = Leg("left")
    with pytest.raises(InputError, match=r"shape \(6,\)"):
        leg.inverse_kinematics([0.0, 0.32, 0.92, 0.0, 0.05])
    with pytest.raises(InputError, match="sample 0 is not finite"):
        leg.inverse_kinematics([0.0, 0.32, np.nan, 0.0, 0.05, 0.1])


def test_readme_says_what_ik_takes_and_where_the_formats_are():
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    ik_line = next(ln for ln in text.splitlines() if "leg.inverse_kinematics(" in ln)
    assert "pose x, y, z [m], alpha, beta, gamma [rad]" in ik_line
    assert "docs/formats.md" in text and "--params" in text and "--force" in text


def test_check_any_description_prints_what_the_objects_give(tmp_path, capsys):
    """``ski-pin check`` on the collection's Cassie-like leg: every printed
    figure recomputed from the mechanism, its outputs and the physics."""
    import json

    from ski_pin import Mechanism
    from ski_pin.cli import main

    root = Path(__file__).resolve().parents[1]
    urdf = root / "tests/data/example_parallel_robots/cassie_like/robot.urdf"
    out = tmp_path / "check"
    assert main(["check", str(urdf), "--out", str(out), "--duration", "0.5"]) == 0
    text = capsys.readouterr().out
    doc = json.loads((out / "summary.json").read_text())
    mech = Mechanism.from_urdf(str(urdf), "robot.yaml")
    a = mech.assemble()
    m = mech.mobility(a.q)
    assert (doc["dof"], doc["redundant"], doc["actuated"], doc["idle"]) == (
        m.dof, m.redundant, m.actuated, m.idle,
    )  # fmt: skip
    assert f"dof {m.dof}, redundant closure rows {m.redundant}" in text
    assert doc["assembly_residual"] == a.residual and doc["assembly_start"] == "neutral"
    forces = np.loadtxt(out / "forces.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(doc["peak_forces"], np.abs(forces[:, 1:]).max(axis=0))
    for name, peak in zip(doc["actuators"], doc["peak_forces"]):
        assert f"{name} {peak:.4g} N·m" in text
    # The sweep's figures again, from the CSV's forces and its own motion: the
    # forward check, MuJoCo's forces and the actuation residual.
    from ski_pin.engine.simulation import ConstraintForward
    from ski_pin.validation.description_check import motor_sweep
    from ski_pin.validation.mujoco_generic import projected_actuator_forces

    t, drive = motor_sweep(mech, a.q, 0.1, 0.5, 100.0)
    np.testing.assert_allclose(forces[:, 0], t, atol=1e-12)
    state = mech.state_from_actuators(*drive, a.q, t)
    u = forces[:, 1:]
    act = mech.actuated_v
    forward = ConstraintForward(mech)
    err = (
        max(
            np.abs(forward(q, v, ui)[act] - acc[act]).max()
            for q, v, acc, ui in zip(state.q, state.v, state.a, u)
        )
        / np.abs(state.a[:, act]).max()
    )
    assert err == pytest.approx(doc["forward_error"], rel=1e-3, abs=1e-15)
    mj = np.abs(projected_actuator_forces(mech, state) - u).max() / np.abs(u).max()
    assert mj == pytest.approx(doc["mujoco_error"], rel=1e-3, abs=1e-15)
    residual = mech.inverse_dynamics(state).equation_residual.max()
    assert residual == pytest.approx(doc["equation_residual"], rel=1e-6, abs=1e-13)
    assert f"Pinocchio forward dynamics {doc['forward_error']:.2e}" in text
    assert f"MuJoCo {doc['mujoco_error']:.2e} of the peak force" in text
    assert f"actuation equation residual {doc['equation_residual']:.2e}" in text
    assert f"in {a.iterations} iterations" in text
    # And the physics: both checks agree, the equation balances.
    assert doc["forward_error"] < 1e-8 and doc["mujoco_error"] < 1e-6
    assert doc["equation_residual"] < 1e-9 * max(doc["peak_forces"])
    assert (out / "replay.html").stat().st_size > 800_000
    # A second run into the same folder is refused, not overwritten.
    assert main(["check", str(urdf), "--out", str(out)]) == 2
    assert "exists" in capsys.readouterr().err


def test_check_refuses_what_it_cannot_read(tmp_path, capsys):
    from ski_pin.cli import main

    root = Path(__file__).resolve().parents[1]
    lone = tmp_path / "lone.urdf"
    lone.write_text(
        (
            root / "tests/data/example_parallel_robots/5bar_linkage/robot.urdf"
        ).read_text()
    )
    delta = root / "tests/data/mjcf/delta.xml"
    for argv, match in (
        ([str(lone)], "neither lone.closures.json nor robot.yaml beside it"),
        ([str(delta), "--closures", "x.json"], "an MJCF holds its closures"),
        ([str(delta), "--amplitude", "20"], "degrees for radians"),
    ):
        assert main(["check", *argv, "--out", str(tmp_path / "o")]) == 2
        assert match in capsys.readouterr().err
    assert not (tmp_path / "o").exists()
