import json
import subprocess
import sys

import numpy as np
import pytest


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("validation")
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "ski_pin.cli",
            "validate",
            "--quick",
            "--no-progress",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    return out, run.stdout


def test_validate_writes_every_file(quick_report):
    out, stdout = quick_report
    assert f"report: {out / 'report.md'}" in stdout
    names = {p.name for p in out.iterdir()}
    for motion in ("paper_s1", "paper_s0.01", "carving_skier"):
        assert f"{motion}_forces.png" in names
        assert f"{motion}_members.png" in names
        for side in ("left", "right"):
            assert f"{motion}_{side}_forces.csv" in names
    for motion in ("paper_s0.01", "carving_skier"):
        assert f"{motion}_tracking.png" in names
        assert f"{motion}_deflection.png" in names
    assert {
        "summary.json",
        "report.md",
        "paper_s0.01_replay.html",
        "workspace_xz_alpha0.png",
        "workspace_xz_alpha20.png",
        "workspace_xz_alpha20.csv",
    } <= names


def test_summary_holds_agreement_ablation_tracking_and_seed_figures(quick_report):
    out, _ = quick_report
    s = json.loads((out / "summary.json").read_text())
    leg = s["motions"]["carving_skier"]["legs"]["right"]
    errors = leg["pinocchio_vs_mujoco"]["peak_normalised_error"]
    assert set(errors) == {"L1", "L2", "L3", "L4", "pitch", "steer"}
    assert max(errors.values()) < 1e-6
    assert set(leg["pinocchio_vs_mujoco"]["rms_error"]) == set(errors)
    assert set(leg["ablation"]) == {
        "no_velocity_products",
        "no_end_effector_rotation",
        "quasi_static",
    }
    fs = leg["forward_simulation"]
    assert fs["pinocchio_rk4"]["max_closure_drift_m"] < 1e-6
    assert "softness_part_m" in fs["mujoco_error_split"]
    claims = s["seed_claims"]
    assert all(
        set(c) == {"claim", "paper", "ours", "verdict", "reason"} for c in claims
    )
    assert {c["verdict"] for c in claims} <= {
        "reproduced",
        "not reproduced",
        "not comparable",
    }
    assert any("9.25 %" in c["paper"] for c in claims)
    assert s["workspace"]["alpha_20deg"]["reachable_fraction"] > 0.3
    # The pitch motor's peak torque is the joint's over the 500:1 reducer.
    forces = np.loadtxt(
        out / "carving_skier_left_forces.csv", delimiter=",", skiprows=1
    )
    pitch_peak = np.abs(forces[:, 5]).max()  # pinocchio_pitch[N*m]
    sizing = s["sizing"]["carving_skier left"]["pitch"]
    assert sizing["peak_force"] == pytest.approx(pitch_peak, rel=1e-9)
    assert sizing["motor_torque_peak"] == pytest.approx(pitch_peak / 500.0, rel=1e-9)
    cp = leg["compliance"]
    assert set(cp["plate_deflection_peak"]) == {
        "x_mm",
        "y_mm",
        "z_mm",
        "rx_mrad",
        "ry_mrad",
        "rz_mrad",
    }
    assert cp["geometric_correction"]["iterations"] >= 1
    assert "Fy[N]" in cp["redundant_reactions"]["closure_rear_u"]
    rate = s["throughput"]["rigid_inverse_dynamics_leg_samples_per_s"]
    report = (out / "report.md").read_text()
    assert "| carving_skier | right |" in report and "![paper_s1_forces.png]" in report
    # A measured rate, never bounded here (timings belong to the benchmark);
    # the report prints the summary's figure for the 12-DOF machine.
    assert f"{rate / 2e3:.1f} kHz for the 12-DOF machine" in report


def test_figures_have_unit_labels_and_content(quick_report):
    out, _ = quick_report
    s = json.loads((out / "summary.json").read_text())
    axes = s["figures"]["paper_s0.01_forces.png"]
    assert len(axes) == 4 * 6  # forces and differences, two legs, six actuators
    assert all(a["xlabel"] in ("", "time [s]") for a in axes)
    assert {a["ylabel"] for a in axes} >= {
        "force [N]",
        "torque [N·m]",
        "difference [N]",
    }
    assert any(a["xlabel"] == "time [s]" for a in axes)
    members = s["figures"]["carving_skier_members.png"]
    assert [a["ylabel"] for a in members] == ["axial force [N] (+ = tension)"] * 2
    defl = s["figures"]["carving_skier_deflection.png"]
    assert [a["ylabel"] for a in defl] == ["deflection [mm]", "rotation [mrad]"]
    # The deflection says its frame and what loads it includes.
    assert all("world axes" in a["title"] and "gravity" in a["title"] for a in defl)
    # The new figures: joint reactions of both splits, actuators in strokes.
    assert "carving_skier_left_reactions.png" in s["figures"]
    strokes = s["figures"]["paper_s1_strokes.png"]
    assert {"position [m]", "position [rad]", "velocity [m/s]"} <= {
        a["ylabel"] for a in strokes
    }
    import matplotlib.image as mpimg

    img = mpimg.imread(out / "carving_skier_forces.png")
    assert img.shape[0] > 400 and img.shape[1] > 800
    assert np.std(img[..., :3]) > 0.05  # not a blank canvas
    data = np.loadtxt(out / "carving_skier_left_forces.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(data[:, 13:19], data[:, 1:7] - data[:, 7:13], atol=1e-9)


def _peak_normalised(a, b):
    return np.abs(a - b).max(axis=0) / np.abs(b).max(axis=0)


def test_report_figures_are_those_of_the_force_series(quick_report):
    # Recomputed from the CSV series the run wrote (ours, MuJoCo's and the
    # difference per actuator), not from the summary's own code.
    out, _ = quick_report
    s = json.loads((out / "summary.json").read_text())
    names = ("L1", "L2", "L3", "L4", "pitch", "steer")
    worst_force = worst_moment = 0.0
    for motion, m in s["motions"].items():
        for side, leg in m["legs"].items():
            data = np.loadtxt(
                out / f"{motion}_{side}_forces.csv", delimiter=",", skiprows=1
            )
            ours, theirs = data[:, 1:7], data[:, 7:13]
            pne = _peak_normalised(ours, theirs)
            rms = np.sqrt(np.mean((ours - theirs) ** 2, axis=0))
            entry = leg["pinocchio_vs_mujoco"]
            for k, n in enumerate(names):
                assert entry["peak_normalised_error"][n] == pytest.approx(
                    pne[k], rel=1e-6, abs=1e-15
                ), (motion, side, n)
                # The RMS of the difference, not of the force itself.
                assert entry["rms_error"][n] == pytest.approx(
                    rms[k], rel=1e-6, abs=1e-12
                ), (motion, side, n)
            # The headline skips round-off columns (reference peak below
            # 1 N or 0.01 N m), as the tables print them n/a.
            floor = np.array([1.0] * 4 + [0.01] * 2)
            counted = np.abs(theirs).max(axis=0) >= floor
            worst_force = max([worst_force, *pne[:4][counted[:4]]])
            worst_moment = max([worst_moment, *pne[4:][counted[4:]]])
    h = s["headline"]
    assert h["max_peak_normalised_force_error_vs_mujoco"] == pytest.approx(
        worst_force, rel=1e-6
    )
    assert h["max_peak_normalised_moment_error_vs_mujoco"] == pytest.approx(
        worst_moment, rel=1e-6
    )


def test_report_deflection_peaks_are_those_of_the_compliant_result(quick_report):
    from ski_pin import Leg
    from ski_pin.validation.cases import default_motions

    out, _ = quick_report
    s = json.loads((out / "summary.json").read_text())
    motion = next(m for m in default_motions(quick=True) if m.name == "carving_skier")
    for side in ("left", "right"):
        traj = motion.trajectory(side)
        res = Leg(side).inverse_dynamics(
            traj, load=motion.load(traj), reaction_split="compliant"
        )
        peak = 1e3 * np.abs(res.end_effector_deflection).max(axis=0)  # mm, mrad
        got = s["motions"]["carving_skier"]["legs"][side]["compliance"][
            "plate_deflection_peak"
        ]
        keys = ("x_mm", "y_mm", "z_mm", "rx_mrad", "ry_mrad", "rz_mrad")
        for k, key in enumerate(keys):
            assert got[key] == pytest.approx(peak[k], rel=1e-9), (side, key)


@pytest.mark.parametrize("worst", ["L1", "L2", "L3", "L4", "pitch", "steer"])
def test_headline_takes_each_kind_of_error_from_its_own_actuators(worst):
    # In a real run one actuator may dominate both kinds of error, which would
    # hide a headline read from the wrong one: here each actuator in turn is
    # the worst, on a summary built by hand.
    from ski_pin.validation.report_md import headline

    names = ("L1", "L2", "L3", "L4", "pitch", "steer")
    errors = {n: 1e-6 * (k + 1) for k, n in enumerate(names)}
    errors[worst] = 1e-2
    summary = {
        "motions": {
            "m": {
                "legs": {
                    "left": {"pinocchio_vs_mujoco": {"peak_normalised_error": errors}}
                }
            }
        }
    }
    h = headline(summary)
    forces = [errors[n] for n in names[:4]]
    moments = [errors[n] for n in names[4:]]
    assert h["max_peak_normalised_force_error_vs_mujoco"] == max(forces)
    assert h["max_peak_normalised_moment_error_vs_mujoco"] == max(moments)


def test_the_report_keeps_unlike_comparisons_apart(quick_report):
    out, stdout = quick_report
    s = json.loads((out / "summary.json").read_text())
    report = (out / "report.md").read_text()
    heads = [ln for ln in report.splitlines() if ln.startswith("## ")]
    assert [h[:6] for h in heads[:4]] == ["## (a)", "## (b)", "## (c)", "## (d)"]
    part_a = report.split("## (a)")[1].split("## (b)")[0]
    # No figure of the paper's model-against-Adams comparison in part (a).
    assert "Adams" not in part_a.split("|---|")[1]
    assert "0.53" not in part_a and "0.98" not in part_a
    # The engine agreement is not compared with the paper's errors...
    rigid = next(c for c in s["seed_claims"] if "against Adams" in c["claim"])
    assert rigid["verdict"] == "not comparable"
    # ...and the paper's ablation claim reads the summary's own figure at s = 1.
    ablation = next(c for c in s["seed_claims"] if "9.25" in c["paper"])
    pitch = max(
        leg["ablation"]["no_end_effector_rotation"]["pitch"]
        for leg in s["motions"]["paper_s1"]["legs"].values()
    )
    assert f"pitch {100 * pitch:.3g} %" in ablation["ours"]
    # Columns whose reference is round-off get no percentage.
    assert "n/a (peak" in report
    assert "engine agreement" in stdout and "paper's claims:" in stdout
    d = s["design_findings"]
    assert {
        "plate_compliance",
        "dominant_member",
        "peak_deflection",
        "stress_utilisation",
        "natural_frequencies_hz",
    } <= set(d)
    assert "### Stiffness, stresses and natural frequencies" in report
    assert "design.png" in s["figures"]


def test_a_diverged_run_is_marked_and_concludes_nothing():
    from ski_pin.validation.cosimulation import diverged as _diverged

    assert _diverged(0.376, 180.0) and _diverged(float("nan"), 0.0)
    assert not _diverged(1e-3, 0.4)


def test_every_claims_figure_is_recomputed_from_the_summary(quick_report):
    import pandas as pd

    from ski_pin.validation.claims import controllability_row, seed_claims
    from ski_pin.validation.controllability_report import crossover, table_markdown

    out, _ = quick_report
    s = json.loads((out / "summary.json").read_text())
    # The claims table is a function of the summary alone: recomputed, equal.
    assert seed_claims(s) == s["seed_claims"]
    # The unlike comparison holds no number of ours beside the paper's.
    rigid = next(c for c in s["seed_claims"] if "against Adams" in c["claim"])
    assert "%" not in rigid["ours"]
    # The conventional row shows pitch and steer at both time scales; the
    # steer column at s = 1 is round-off (peak ~1e-7 N m): n/a, no percentage.
    conv = next(c for c in s["seed_claims"] if "9.25" in c["paper"])
    assert "steer n/a (peak" in conv["ours"].split(";")[0]
    steer = max(
        leg["ablation"]["no_end_effector_rotation"]["steer"]
        for leg in s["motions"]["paper_s0.01"]["legs"].values()
    )
    assert f"steer {100 * steer:.3g} %" in conv["ours"].split(";")[1]
    # The controllability table: the CSV, the summary and the report agree.
    c = s["controllability"]
    table = pd.read_csv(out / "controllability.csv")
    rows = pd.DataFrame(c["rows"])
    assert list(table["model"]) == list(rows["model"])
    np.testing.assert_allclose(table["pose_error_max_m"], rows["pose_error_max_m"])
    report = (out / "report.md").read_text()
    assert table_markdown(rows) in report
    assert (
        c["crossover"]["feedback_share"] == crossover(rows, "feedback_share").time_scale
    )
    title = next(r for r in s["seed_claims"] if "controllability" in r["claim"])
    assert title == controllability_row(s)
    full = rows.set_index(["model", "time_scale"]).loc[("full", 1.0)]
    assert f"(full model {1e3 * full['pose_error_rms_m']:.3g} mm)" in title["ours"]
    # The 10 kHz row quotes the p99 and max timed in this run.
    tp = s["throughput"]
    fast = next(r for r in s["seed_claims"] if r["paper"] == "10 kHz")
    assert f"p99 {1e6 * tp['realtime_call_p99_s']:.0f} us" in fast["ours"]
    mob = next(r for r in s["seed_claims"] if "2T1R" in r["paper"])
    assert mob["verdict"] == "reproduced" and s["mobility"]["machine_dof"] == 12
    assert "controllability.png" in s["figures"]


def test_a_diverged_split_prints_no_softness_figure():
    from ski_pin.validation.report_md import cosimulation_lines

    run = {"max_position_error_m": 0.2, "max_angle_error_deg": 40.0,
           "max_weld_gap_m": 1e-3, "diverged": True}  # fmt: skip
    fs = {
        "pinocchio_rk4": {"max_position_error_m": 1e-4, "max_angle_error_deg": 1e-3,
                          "max_closure_drift_m": 1e-9},
        "mujoco_tight": run,
        "mujoco_soft": run,
        "mujoco_error_split": {
            "softness_part_m": 6.16e-4, "model_and_controller_part_m": 1e-4,
            "soft_to_tight_error_ratio": 1.0, "soft_to_tight_leak_ratio": 10.0,
            "conclusion": "not concluded: a MuJoCo run diverged",
        },
    }  # fmt: skip
    lines = cosimulation_lines({"m": {"legs": {"left": {"forward_simulation": fs}}}})
    split = [ln for ln in lines if "error split" in ln]
    assert split and "6.16e-04" not in split[0] and "not concluded" in split[0]
    assert "**diverged**" in lines[1]


def test_the_design_tables_name_their_motions_and_assumptions(quick_report):
    out, _ = quick_report
    s = json.loads((out / "summary.json").read_text())
    report = (out / "report.md").read_text()
    d = s["design_findings"]
    by = d["stress_utilisation_by_motion"]
    assert set(by) == {"paper_s0.01", "carving_skier"}
    for member, u in d["stress_utilisation"].items():
        assert u == max(b[member] for b in by.values())
        row = next(ln for ln in report.splitlines() if ln.startswith(f"| {member} |"))
        for motion in by:
            assert f"{100 * by[motion][member]:.2g} %" in row
    assert "| member | paper_s0.01 | carving_skier |" in report
    assert "yield strength 355 MPa (assumed" in report
    # The frequencies printed are the flexible model's (every moving body),
    # with the end-effector-only figures beside them, named as such.
    f, dirs = d["natural_frequencies_hz"], d["mode_plate_direction"]
    assert f"{f[0]:.3g} Hz ({dirs[0]})" in report
    ee = d["natural_frequencies_end_effector_only_hz"]
    assert f"the end-effector bodies alone: {ee[0]:.3g}" in report
    assert f[0] < ee[0]
    # Only an exact zero reads 0 %, in the claims as in the tables.
    assert "forces 0 %" not in report


def test_a_round_off_column_never_makes_the_headline():
    # L4 and steer at s = 1 carry 2e-4 N and 1e-7 N m: their relative errors
    # are round-off and print n/a in the tables; the headline skips them too.
    from ski_pin.validation.report_md import headline

    errors = {
        "L1": 1e-9,
        "L2": 2e-9,
        "L3": 1e-9,
        "L4": 0.3,
        "pitch": 1e-7,
        "steer": 1.0,
    }
    peaks = {
        "L1": 400.0,
        "L2": 200.0,
        "L3": 400.0,
        "L4": 2e-4,
        "pitch": 2.0,
        "steer": 1e-7,
    }
    summary = {
        "actuator_units": {**{f"L{k}": "N" for k in range(1, 5)},
                           "pitch": "N*m", "steer": "N*m"},
        "motions": {"m": {"legs": {"left": {"pinocchio_vs_mujoco": {
            "peak_normalised_error": errors, "peak_force": peaks}}}}},
    }  # fmt: skip
    h = headline(summary)
    assert h["max_peak_normalised_force_error_vs_mujoco"] == 2e-9
    assert h["max_peak_normalised_moment_error_vs_mujoco"] == 1e-7
