"""Forward co-simulation of the validation: both engines under our forces + PD.

Each leg follows its motion under ski_pin's inverse-dynamics forces plus a
light PD, in Pinocchio (exact closures, RK4) and in MuJoCo (tight and soft
welds). MuJoCo's error beyond Pinocchio's is ascribed to weld softness only
when the soft run's error grows with the leak; a run whose plate leaves the
reference by more than :data:`DIVERGED_POSITION_M` or
:data:`DIVERGED_ANGLE_DEG` is marked diverged and concludes nothing.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from scipy.spatial.transform import Rotation

from ski_pin._tables import write_table
from ski_pin.engine.simulation import tracking_controller
from ski_pin.exceptions import SkiPinError
from ski_pin.validation.mujoco import TIGHT_SOLIMP, mujoco_tracking

__all__ = [
    "DIVERGED_ANGLE_DEG",
    "DIVERGED_POSITION_M",
    "SOFT_SOLIMP",
    "cosimulate",
    "diverged",
]

#: A co-simulation whose plate leaves the reference by more than this has
#: diverged [m, deg]: no conclusion rests on it.
DIVERGED_POSITION_M = 0.05
DIVERGED_ANGLE_DEG = 10.0

#: A softer MuJoCo weld (impedance 0.999 instead of 0.9999), run to separate
#: MuJoCo's constraint softness from the model in the tracking error.
SOFT_SOLIMP = (0.999, 0.999, 0.001, 0.5, 2.0)


def cosimulate(leg, traj, load, ours, motion, mj_tight, mj_soft, out, side, runs):
    """Both engines on one leg's motion; the summary entry, curves into ``runs``.

    Writes ``MOTION_SIDE_tracking.csv`` into ``out``.
    """
    result: dict = {"pd_gains": {"kp": motion.kp, "kd": motion.kd}}
    try:
        sim = leg.simulate(
            traj, tracking_controller(leg, ours, motion.kp, motion.kd), load=load
        )
        poses = np.array([leg.end_effector_pose(q) for q in sim.q])
        pos = np.linalg.norm(poses[:, :3] - traj.pose[:, :3], axis=1)
        R_sim = Rotation.from_euler("XYZ", poses[:, 3:]).as_matrix()
        R_ref = Rotation.from_euler("XYZ", traj.pose[:, 3:]).as_matrix()
        ang = np.array(
            [np.linalg.norm(pin.log3(a.T @ b)) for a, b in zip(R_ref, R_sim)]
        )
        result["pinocchio_rk4"] = {
            "max_position_error_m": float(pos.max()),
            "max_angle_error_deg": float(np.degrees(ang.max())),
            "max_closure_drift_m": float(sim.closure_error.max()),
            "diverged": diverged(pos.max(), np.degrees(ang.max())),
        }
        runs.setdefault(side, {})["Pinocchio RK4"] = (traj.time, pos, ang)
    except (FloatingPointError, ValueError, SkiPinError) as exc:
        result["pinocchio_rk4"] = {"failed": str(exc)}
    for label, model in (("mujoco_tight", mj_tight), ("mujoco_soft", mj_soft)):
        tk = mujoco_tracking(model, leg, traj, ours, load, motion.kp, motion.kd)
        ok = bool(np.all(np.isfinite(tk.plate_position_error)))
        result[label] = {
            "max_position_error_m": float(np.nanmax(tk.plate_position_error)),
            "max_angle_error_deg": float(np.degrees(np.nanmax(tk.plate_angle_error))),
            "max_weld_gap_m": float(np.nanmax(tk.closure_gap)),
            "finite": ok,
            "diverged": not ok
            or diverged(
                np.nanmax(tk.plate_position_error),
                np.degrees(np.nanmax(tk.plate_angle_error)),
            ),
        }
        if label == "mujoco_tight":
            runs.setdefault(side, {})["MuJoCo (tight welds)"] = (
                tk.time,
                tk.plate_position_error,
                tk.plate_angle_error,
            )
            write_table(
                out / f"{motion.name}_{side}_tracking.csv",
                [
                    "t[s]",
                    "mujoco_position_error[m]",
                    "mujoco_angle_error[rad]",
                    "mujoco_weld_gap[m]",
                ],
                np.column_stack(
                    [
                        tk.time,
                        tk.plate_position_error,
                        tk.plate_angle_error,
                        tk.closure_gap,
                    ]
                ),
            )
    # Where MuJoCo's error comes from: the same forces and PD on the exact
    # (hard-constraint) model give the model/controller part; MuJoCo's excess
    # over it is constraint softness, which scales with 1 - impedance.
    e_t = result["mujoco_tight"]["max_position_error_m"]
    e_s = result["mujoco_soft"]["max_position_error_m"]
    p = result["pinocchio_rk4"]
    e_model = p.get("max_position_error_m", float("nan"))
    result["mujoco_error_split"] = {
        "model_and_controller_part_m": e_model,
        "softness_part_m": e_t - e_model,
        "soft_to_tight_error_ratio": e_s / e_t if e_t > 0 else float("nan"),
        "soft_to_tight_leak_ratio": (1 - SOFT_SOLIMP[0]) / (1 - TIGHT_SOLIMP[0]),
    }
    split = result["mujoco_error_split"]
    if any(result[k].get("diverged") for k in ("mujoco_tight", "mujoco_soft")):
        split["conclusion"] = (
            "not concluded: a MuJoCo run diverged (plate off by more than "
            f"{DIVERGED_POSITION_M} m or {DIVERGED_ANGLE_DEG} deg)"
        )
    elif (
        0.5
        <= split["soft_to_tight_error_ratio"] / split["soft_to_tight_leak_ratio"]
        <= 2.0
    ):
        soft = result["mujoco_soft"]
        used = max(
            soft["max_position_error_m"] / DIVERGED_POSITION_M,
            soft["max_angle_error_deg"] / DIVERGED_ANGLE_DEG,
        )
        split["soft_run_share_of_divergence_limit"] = used
        split["conclusion"] = (
            "consistent with weld softness: the error grows with the leak"
            + (
                f"; this rests on the soft run, whose error reaches {100 * used:.0f} "
                "% of the divergence limit (a large, no longer small-leak error: "
                "the scaling is indicative, not a measurement of the softness)"
                if used > 0.5
                else ""
            )
        )
    else:
        split["conclusion"] = (
            "not explained by weld softness alone: the error does not scale "
            "with the leak"
        )
    return result


def diverged(position_m: float, angle_deg: float) -> bool:
    """Whether a run left the reference beyond the divergence thresholds."""
    return not (
        np.isfinite(position_m)
        and position_m <= DIVERGED_POSITION_M
        and angle_deg <= DIVERGED_ANGLE_DEG
    )
