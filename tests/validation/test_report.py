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
    assert "9.25%" in s["seed_claims"]["conventional_newton_euler_moment_deviation"]
    assert s["workspace"]["alpha_20deg"]["reachable_fraction"] > 0.3
    assert s["sizing"]["carving_skier left"]["pitch"]["motor_torque_peak"] > 0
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
    assert np.isfinite(rate) and rate > 0  # measured, never asserted against
    report = (out / "report.md").read_text()
    assert "| carving_skier | right |" in report and "![paper_s1_forces.png]" in report
    assert "kHz for the 12-DOF machine" in report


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
    assert [a["ylabel"] for a in members] == ["axial force [N] (+ = compression)"] * 2
    defl = s["figures"]["carving_skier_deflection.png"]
    assert [a["ylabel"] for a in defl] == ["deflection [mm]", "rotation [mrad]"]
    import matplotlib.image as mpimg

    img = mpimg.imread(out / "carving_skier_forces.png")
    assert img.shape[0] > 400 and img.shape[1] > 800
    assert np.std(img[..., :3]) > 0.05  # not a blank canvas
    data = np.loadtxt(out / "carving_skier_left_forces.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(data[:, 13:19], data[:, 1:7] - data[:, 7:13], atol=1e-9)
