"""The closed-loop controllability analysis: loop, table, crossover, claims row."""

import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from ski_pin.exceptions import InputError
from ski_pin.machines.ski.motions import paper
from ski_pin.machines.ski.parameters import MechanismParameters
from ski_pin.validation import controllability as ctl
from ski_pin.validation.claims import (
    NOT_COMPARABLE,
    NOT_REPRODUCED,
    REPRODUCED,
    controllability_row,
    realtime_row,
)
from ski_pin.validation.controllability_report import (
    crossover,
    findings,
    table_markdown,
)

# 0.5 s of the dynamic paper motion (s = 0.01: 1.2-1.7 s, the default window)
# and 2 s of the quasi-static one (s = 1: 120-122 s).
FAST = dict(time_scales=(0.01,), window=None)
SLOW = dict(time_scales=(1.0,), window=(120.0, 122.0))


@pytest.fixture(scope="module")
def fast_runs():
    runs = []
    table = ctl.degradation(**FAST, runs=runs)
    return table, {r.model: r for r in runs}


def test_the_mass_error_feedforward_is_the_full_one_scaled(fast_runs):
    # Without a load the inverse dynamics is linear in the inertial
    # parameters (gravity and inertia alike): +10 % on every mass and inertia
    # is +10 % on every actuator force. An independent check of the scaled
    # parameters and of the feedforward route.
    params = MechanismParameters.default()
    trajs = [paper(0.01, 1000.0, side=s) for s in ("left", "right")]
    trajs = [ctl._window(t, (1.2, 1.3)) for t in trajs]
    full = ctl.feedforward("full", params, trajs, [None, None])
    mass = ctl.feedforward("mass_error", params, trajs, [None, None])
    assert np.abs(mass - (1 + ctl.MASS_ERROR) * full).max() < 1e-9 * np.abs(full).max()
    assert np.all(ctl.feedforward("pd_only", params, trajs, [None, None]) == 0)


def test_the_applied_force_is_feedforward_plus_pd(fast_runs):
    table, runs = fast_runs
    params = MechanismParameters.default()
    run = runs["full"]
    trajs = [
        ctl._window(paper(0.01, 1000.0, side=s), (1.2, 1.7)) for s in ("left", "right")
    ]
    u_ff = ctl.feedforward("full", params, trajs, [None, None])
    ff_applied = run.total_force - run.feedback_force  # (K, 2, 6)
    assert np.abs(ff_applied - u_ff.transpose(1, 0, 2)).max() < 1e-9
    # PD alone: every newton is the PD's.
    pd = runs["pd_only"]
    assert np.allclose(pd.total_force, pd.feedback_force)
    assert table.set_index("model").loc["pd_only", "feedback_share"] == 1.0


def test_the_table_is_read_from_the_runs(fast_runs):
    table, runs = fast_runs
    for model, run in runs.items():
        row = table.set_index("model").loc[model]
        assert row["pose_error_max_m"] == run.position_error.max()
        assert row["pose_error_rms_m"] == pytest.approx(
            np.sqrt(np.mean(run.position_error**2)), rel=1e-12
        )
        # The feedback share per actuator, recomputed: RMS(PD) / RMS(total),
        # the larger of the two legs.
        for j, name in enumerate(run.actuator_names):
            fb = np.sqrt(np.mean(run.feedback_force[:, :, j] ** 2, axis=0))
            tot = np.sqrt(np.mean(run.total_force[:, :, j] ** 2, axis=0))
            assert row[f"feedback_share_{name}"] == pytest.approx(
                np.max(fb / tot), rel=1e-12
            )
        # The headline share skips actuators that carry no load.
        tot = np.sqrt(np.mean(run.total_force**2, axis=0))
        floor = np.where(run.rotary, 0.1, 1.0)
        shares = np.sqrt(np.mean(run.feedback_force**2, axis=0)) / tot
        assert row["feedback_share"] == pytest.approx(shares[tot > floor].max())
        lin = ~run.rotary
        assert row["peak_force_N"] == np.abs(run.total_force[:, :, lin]).max()


def test_the_physics_of_the_fast_table(fast_runs):
    table, _ = fast_runs
    by = table.set_index("model")
    assert not by["diverged"].any()
    # The exact model tracks to well under a millimetre (0.16 mm measured at
    # s = 0.01 on the 2 ms welds); PD alone is far worse (21 mm measured).
    assert by.loc["full", "pose_error_max_m"] < 1e-3
    assert (
        by.loc["pd_only", "pose_error_max_m"] > 10 * by.loc["full", "pose_error_max_m"]
    )
    # The conventional model leaves the steer moment (purely inertial) to the
    # PD: its share on steer is the whole force, the full model's a fraction.
    assert by.loc[ctl.CONVENTIONAL, "feedback_share_steer"] > 0.9
    assert by.loc["full", "feedback_share_steer"] < 0.2
    # Quasi-static leaves every inertial force to the PD: worse tracking.
    assert (
        by.loc["quasi_static", "pose_error_max_m"]
        > 5 * by.loc["full", "pose_error_max_m"]
    )


def test_at_the_paper_s_own_speed_the_conventional_model_is_the_full_one():
    table = ctl.degradation(**SLOW, models=("full", ctl.CONVENTIONAL, "pd_only"))
    by = table.set_index("model")
    f, c = by.loc["full"], by.loc[ctl.CONVENTIONAL]
    assert abs(c["pose_error_rms_m"] / f["pose_error_rms_m"] - 1) < 0.05
    assert abs(c["feedback_share"] - f["feedback_share"]) < 0.01
    assert by.loc["pd_only", "pose_error_max_m"] > 100 * f["pose_error_max_m"]


def test_a_run_that_leaves_the_bounds_stops_and_is_marked():
    # PD alone with zero gains: nothing holds the machine, which falls.
    runs = []
    table = ctl.degradation(
        time_scales=(1.0,),
        window=(120.0, 125.0),
        models=("pd_only",),
        gains=ctl.Gains(kp=(0.0,) * 6, kd=(0.0,) * 6),
        runs=runs,
    )
    (row,) = table.to_dict("records")
    assert row["diverged"] and row["ticks"] < 5001
    assert "off by" in row["diverged_reason"] or "stroke" in row["diverged_reason"]
    (run,) = runs
    assert len(run.time) == row["ticks"]
    assert "diverged" in table_markdown(table)


def test_bad_arguments_raise_typed_errors():
    with pytest.raises(InputError, match="unknown model 'fulll'"):
        ctl.degradation(models=("fulll",))
    with pytest.raises(InputError, match="time scales"):
        ctl.degradation(time_scales=(0.0,))
    with pytest.raises(InputError, match="plant"):
        ctl.degradation(plant="adams")
    with pytest.raises(InputError, match="window"):
        ctl.degradation(time_scales=(1.0,), window=(300.0, 310.0))
    with pytest.raises(InputError, match="gains kp"):
        ctl.Gains(kp=(1.0,) * 5, kd=(0.0,) * 6)


def _table(rows):
    base = {"diverged": False, "feedback_share_actuator": "pitch"}
    return pd.DataFrame([{**base, **r} for r in rows])


def test_crossover_is_the_slowest_scale_where_the_conventional_increase_wins():
    rows = []
    for s, (full, conv, mass) in {
        1.0: (1.0, 1.0, 2.0),
        0.1: (1.0, 1.5, 2.0),
        0.03: (1.0, 4.0, 2.0),
        0.01: (1.0, 9.0, 2.0),
    }.items():
        for m, e in (("full", full), (ctl.CONVENTIONAL, conv), ("mass_error", mass)):
            rows.append({"model": m, "time_scale": s, "pose_error_rms_m": e})
    c = crossover(_table(rows))
    assert c.time_scale == 0.03
    assert c.increases[0.1] == (0.5, 1.0)
    # A diverged scale is skipped, never read.
    rows[7]["diverged"] = True  # 0.03, conventional
    assert crossover(_table(rows)).time_scale == 0.01


def _summary(conv_rms, conv_share, fast_share=1.0):
    def row(model, s, rms, share, act="pitch"):
        return {
            "model": model,
            "time_scale": s,
            "pose_error_rms_m": rms,
            "feedback_share": share,
            "feedback_share_actuator": act,
            "diverged": False,
        }

    rows = [
        row("full", 1.0, 1e-5, 0.001),
        row(ctl.CONVENTIONAL, 1.0, conv_rms, conv_share),
        row("full", 0.01, 1e-4, 0.04),
        row(ctl.CONVENTIONAL, 0.01, 1.2e-4, fast_share, "steer"),
    ]
    return {"controllability": {"rows": rows, "crossover": {"feedback_share": 0.01}}}


def test_the_title_claim_verdict_reads_the_paper_s_own_speed():
    same = controllability_row(_summary(1.01e-5, 0.0011))
    assert same["verdict"] == NOT_REPRODUCED
    assert "0.0101 mm (full model 0.01 mm)" in same["ours"]
    assert "s = 0.01: feedback share 100 % (steer)" in same["ours"]
    worse = controllability_row(_summary(2e-5, 0.0011))
    assert worse["verdict"] == REPRODUCED
    shares = controllability_row(_summary(1e-5, 0.05))
    assert shares["verdict"] == REPRODUCED
    s = _summary(1e-5, 0.001)
    s["controllability"]["rows"][1]["diverged"] = True
    assert controllability_row(s)["verdict"] == NOT_COMPARABLE
    assert controllability_row({}) is None


def test_the_10khz_verdict_reads_the_real_time_call_only():
    def summary(rt_hz, p99, dataclass_hz):
        return {
            "throughput": {
                "rigid_inverse_dynamics_leg_samples_per_s": 5e4,
                "realtime_call_machine_hz": rt_hz,
                "realtime_call_p99_s": p99,
                "realtime_call_max_s": 2 * p99,
                "single_call_machine_hz": dataclass_hz,
                "route": "compiled",
            }
        }

    assert realtime_row(summary(4e4, 5e-5, 4e3))["verdict"] == REPRODUCED
    # A fast dataclass call never stands in for a slow real-time call.
    assert realtime_row(summary(5e3, 5e-5, 5e4))["verdict"] == NOT_REPRODUCED
    # A mean above 10 kHz with a p99 over the tick is not 10 kHz control.
    assert realtime_row(summary(4e4, 2e-4, 4e3))["verdict"] == NOT_REPRODUCED
    row = realtime_row(summary(4e4, 5e-5, 4e3))
    assert "mean 40.0 kHz, p99 50 us, max 100 us" in row["ours"]


def test_findings_quote_the_table(fast_runs):
    table, _ = fast_runs
    text = " ".join(findings(table))
    full = table.set_index("model").loc["full"]
    assert f"{1e3 * full['pose_error_max_m']:.3g} mm" in text


def test_the_command_writes_its_three_files_and_refuses_to_overwrite(tmp_path):
    out = tmp_path / "ctl"
    cmd = [
        sys.executable, "-m", "ski_pin.cli", "controllability", "--quick",
        "--time-scales", "0.01", "--models", "full,pd_only", "--out", str(out),
    ]  # fmt: skip
    run = subprocess.run(cmd, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert {p.name for p in out.iterdir()} >= {
        "controllability.csv",
        "controllability.png",
        "controllability.md",
    }
    table = pd.read_csv(out / "controllability.csv")
    assert list(table["model"]) == ["full", "pd_only"]
    assert "controllability: s = 0.01, full" in run.stderr  # progress
    md = (out / "controllability.md").read_text()
    assert table_markdown(table) in md
    again = subprocess.run(cmd, capture_output=True, text=True)
    assert again.returncode == 2 and "--force" in again.stderr
    bad = subprocess.run(
        [sys.executable, "-m", "ski_pin.cli", "controllability", "--models", "ful"],
        capture_output=True,
        text=True,
    )
    assert bad.returncode == 2 and "did you mean 'full'" in bad.stderr
