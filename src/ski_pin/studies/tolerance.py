"""Tolerance Monte Carlo: where the plate lands on a machine built with errors.

The nominal controller commands the actuators by the nominal machine's
inverse kinematics. Each Monte Carlo sample perturbs the geometry (joint
positions, rod lengths, offsets: :data:`~ski_pin.studies.samplers.TOLERANCE_KEYS`)
and runs those commands through the perturbed machine's forward kinematics;
the difference from the commanded pose is the pose error the controller does
not know about. Rows carry the worst absolute error per axis over the
motion's sampled poses, ``pose_error_x_mm`` ... ``pose_error_gamma_mrad``.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

from ski_pin.exceptions import InputError, choices_hint
from ski_pin.machines.ski.leg import Leg
from ski_pin.machines.ski.parameters import MechanismParameters
from ski_pin.machines.ski.variation import get_key, to_mapping
from ski_pin.machines.ski.workspace import POSE_AXES
from ski_pin.studies import samplers
from ski_pin.studies.study import Task, run_designs

__all__ = ["ERROR_COLUMNS", "motion_poses", "pose_errors", "tolerance_study"]

#: Column of each pose axis's error, and its scale from SI.
ERROR_COLUMNS: tuple[tuple[str, float], ...] = tuple(
    (f"pose_error_{a}_{'mm' if k < 3 else 'mrad'}", 1e3)
    for k, a in enumerate(POSE_AXES)
)


def motion_poses(motion: str = "carving_skier", samples: int = 12) -> np.ndarray:
    """``samples`` poses ``(n, 6)`` spread over one cycle of a motion (left leg)."""
    from ski_pin.validation.cases import default_motions

    motions = default_motions()
    for m in motions:
        if m.name == motion:
            traj = m.trajectory("left")
            k = np.linspace(0, len(traj.time) - 1, int(samples)).round().astype(int)
            return traj.pose[k].copy()
    raise InputError(
        f"unknown motion {motion!r}" + choices_hint(motion, [m.name for m in motions])
    )


def pose_errors(
    params: MechanismParameters, commands: tuple[np.ndarray, np.ndarray]
) -> dict[str, float]:
    """Worst pose error per axis of ``params`` under the nominal ``commands``.

    ``commands`` is ``(poses (n, 6), actuators (n, 6))`` of the nominal
    machine; the forward kinematics starts from each commanded pose.
    """
    poses, act = commands
    leg = Leg("left", params)
    err = np.array(
        [leg.forward_kinematics(a, pose_guess=p) - p for p, a in zip(poses, act)]
    )
    worst = np.abs(err).max(axis=0)
    return {col: float(scale * w) for (col, scale), w in zip(ERROR_COLUMNS, worst)}


def tolerance_study(
    sigma: float | Mapping[str, float],
    n: int,
    seed: int = 0,
    keys: Sequence[str] = samplers.TOLERANCE_KEYS,
    nominal: MechanismParameters | None = None,
    motion: str = "carving_skier",
    samples: int = 12,
    executor: Any = None,
    workers: int | None = None,
    progress: bool = True,
    resume: str | None = None,
):
    """``n`` Monte Carlo samples of the geometry with errors of ``sigma`` [m].

    Returns the results DataFrame (the perturbed keys, the pose errors).
    """
    nominal = MechanismParameters.default() if nominal is None else nominal
    base = to_mapping(nominal)
    centre = {k: float(get_key(base, k)) for k in keys}
    designs = samplers.tolerances(centre, sigma, n, seed)
    poses = motion_poses(motion, samples)
    act = Leg("left", nominal).inverse_kinematics(poses)
    tasks = [
        Task(i, d, nominal, (poses, act), _tolerance_metrics)
        for i, d in enumerate(designs)
    ]
    return run_designs(tasks, executor, workers, progress, resume, unit="sample")


def _tolerance_metrics(params: MechanismParameters, commands) -> dict[str, float]:
    return pose_errors(params, commands)
