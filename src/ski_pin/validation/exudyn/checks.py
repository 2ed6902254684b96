"""Checks of the compliance module against the Exudyn model.

Compliance, reactions and actuator forces at a pose, the mesh study, and the
cross-check that ``ski-pin validate`` runs.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ski_pin.engine.model import ChainModel
from ski_pin.exceptions import InputError
from ski_pin.validation.exudyn.model import (
    _FORCE_SCALE,
    _MOMENT_SCALE,
    ElasticModel,
    StaticSolution,
    version,
)

__all__ = [
    "CHECK_POSES",
    "CHECK_WRENCH",
    "MESHES",
    "MeshStudy",
    "cross_check",
    "load_scale",
    "mesh_study",
    "plate_compliance",
    "reaction_errors",
    "side_poses",
    "static_solution",
]

#: Element counts of the default mesh study.
MESHES: tuple[int, ...] = (8, 16, 32)


def _configuration(mech: Any, pose: ArrayLike) -> NDArray[np.float64]:
    """A closed configuration at a ``(6,)`` end-effector pose (a Mechanism's)."""
    p = np.asarray(pose, dtype=float)
    if p.shape != (6,) or not np.all(np.isfinite(p)):
        raise InputError(f"pose must be 6 finite numbers [m, rad], got {p!r}")
    return np.asarray(mech.closed_configuration(p), dtype=np.float64)


def plate_compliance(
    mech: ChainModel,
    pose: ArrayLike,
    elements: int = 16,
    shear: str = "euler_bernoulli",
) -> NDArray[np.float64]:
    """The ``(6, 6)`` compliance of frame E at ``pose``, gravity off.

    Column ``k`` is the displacement (translation [m], rotation [rad], world
    axes) under a unit wrench ``e_k`` at E (force [N] then moment [N m] about
    E, world axes), from the central difference of a +/- load pair of
    1 kN / 100 N m with the actuators locked.
    """
    model = ElasticModel(
        mech, _configuration(mech, pose), elements, shear, gravity=False
    )
    C = np.zeros((6, 6))
    for k in range(6):
        s = _FORCE_SCALE if k < 3 else _MOMENT_SCALE
        e = np.zeros(6)
        e[k] = s
        plus = model.solve(e).plate_displacement
        minus = model.solve(-e).plate_displacement
        C[:, k] = (plus - minus) / (2.0 * s)
    return C


def static_solution(
    mech: ChainModel,
    pose: ArrayLike,
    wrench: ArrayLike | None = None,
    gravity: bool = True,
    elements: int = 16,
    shear: str = "euler_bernoulli",
    rigid: bool = False,
) -> StaticSolution:
    """The elastic (or ``rigid``) machine's equilibrium at ``pose``.

    Under ``wrench`` (``(6,)`` at E, world axes) and, with ``gravity``, the
    weights of every body and member (the mechanism's own gravity vector).
    """
    q = _configuration(mech, pose)
    return ElasticModel(mech, q, elements, shear, rigid, gravity).solve(wrench)


@dataclass(frozen=True)
class MeshStudy:
    """Convergence of the plate compliance with the beam mesh.

    Attributes
    ----------
    elements
        The element counts per member, coarse to fine.
    compliances
        ``(n_meshes, 6, 6)``.
    order
        Observed convergence order ``p`` from the three finest meshes
        (2 for linear elements in bending).
    extrapolated
        ``(6, 6)`` Richardson's estimate of the converged compliance.
    error
        Estimated discretisation error of the finest mesh, relative to the
        largest entry of each row, the worst entry.
    """

    elements: tuple[int, ...]
    compliances: NDArray[np.float64]
    order: float
    extrapolated: NDArray[np.float64]
    error: float


def mesh_study(
    mech: ChainModel, pose: ArrayLike, elements: tuple[int, ...] = MESHES
) -> MeshStudy:
    """The plate compliance on refined meshes (doubling), with Richardson's estimate."""
    if len(elements) < 3 or any(b != 2 * a for a, b in zip(elements, elements[1:])):
        raise InputError(f"mesh_study needs >= 3 doubling meshes, got {elements}")
    C = np.array([plate_compliance(mech, pose, n) for n in elements])
    d1, d2 = C[-2] - C[-3], C[-1] - C[-2]
    row = np.abs(C[-1]).max(axis=1, keepdims=True)
    big = np.abs(d1) > 1e-9 * row
    ratio = np.median(np.abs(d1[big] / np.where(d2[big] == 0, np.inf, d2[big])))
    order = float(np.log2(ratio)) if ratio > 1 else float("nan")
    p = order if np.isfinite(order) and order > 0.5 else 2.0
    extrapolated = C[-1] + d2 / (2.0**p - 1.0)
    error = float(np.max(np.abs(extrapolated - C[-1]) / row))
    return MeshStudy(tuple(elements), C, order, extrapolated, error)


#: Poses of the agreement check (left leg; y is mirrored for the right): the
#: eight corners of a box in x, z and pitch beta, with roll alpha and steer
#: gamma at their signed extremes, plus the self-check pose [m, rad].
CHECK_POSES: NDArray[np.float64] = np.array(
    [
        [sx * 0.15, 0.45, 0.86 + sz * 0.12, 0.3 * sx * sz, 0.35 * sb, 0.8 * sz * sb]
        for sx in (-1, 1)
        for sz in (-1, 1)
        for sb in (-1, 1)
    ]
    + [[0.0, 0.32, 0.92, 0.0, 0.0, 0.0]]
)
#: Plate wrench of the reaction check: a skier's weight and side load at E,
#: with an edging moment [N, N m].
CHECK_WRENCH = np.array([0.0, -160.0, -392.4, 30.0, 10.0, 0.0])


def side_poses(poses: NDArray[np.float64], side: str) -> NDArray[np.float64]:
    """``poses`` for ``side``: the right leg's mirror image (y, roll, steer)."""
    from ski_pin.machines.ski.motions import MIRROR

    out = np.array(poses, dtype=float)
    return out * MIRROR if side == "right" else out


def load_scale(mech: ChainModel, wrench: NDArray[np.float64]) -> float:
    """The scale of a load case [N]: the applied force plus the machine's weight."""
    weight = sum(float(Y.mass) for Y in mech.model.inertias) * float(
        np.linalg.norm(mech.model.gravity.linear)
    )
    return float(np.linalg.norm(wrench[:3])) + weight


def reaction_errors(
    mech: ChainModel, ours: dict, theirs: dict[str, NDArray[np.float64]], scale: float
) -> dict[str, float]:
    """Name -> worst difference of a joint's wrench, relative to the load scale.

    Forces are divided by ``scale`` [N], moments by ``scale`` times the
    mechanism's characteristic length [N m].
    """
    L = float(mech.characteristic_length)
    out = {}
    for name, w in theirs.items():
        d = np.abs(np.asarray(w) - np.asarray(ours[name].world[0]))
        out[name] = float(max(d[:3].max() / scale, d[3:].max() / (scale * L)))
    return out


def cross_check(
    legs: dict,
    poses: NDArray[np.float64] = CHECK_POSES,
    wrench: NDArray[np.float64] = CHECK_WRENCH,
    elements: int = 16,
    progress: bool = False,
) -> dict:
    """The compliance module against Exudyn on each leg at ``poses``.

    ``legs`` maps a side to its leg (with gravity). Returns the summary the
    report prints: per leg and pose the compliance difference (relative to
    the largest entry of its row), the worst reaction difference under
    gravity and ``wrench`` (relative to the load scale), the rigid actuator
    forces' relative difference, then the mesh study and the size of the
    shear term at the first pose of the first leg.
    """
    from tqdm import tqdm

    from ski_pin.engine.trajectory import Load
    from ski_pin.validation.design import plate_stiffness

    rows = []
    total = len(legs) * len(poses) + 2
    bar = tqdm(total=total, disable=not progress, desc="exudyn", unit="pose")
    first = None
    for side, leg in legs.items():
        free = type(leg)(side, leg.params, gravity=0.0)
        for pose in side_poses(poses, side):
            C = plate_stiffness(free, pose).compliance
            Ce = plate_compliance(free, pose, elements)
            row = np.abs(C).max(axis=1, keepdims=True)
            res = leg.inverse_dynamics(
                pose, load=Load(wrench[:3], wrench[3:]), reaction_split="compliant"
            )
            sol = static_solution(leg, pose, wrench, elements=elements)
            rig = static_solution(leg, pose, wrench, rigid=True)
            f = res.actuator_forces[0]
            fscale = max(float(np.abs(f).max()), 1e-12)
            errs = reaction_errors(
                leg, res.reactions, sol.reactions, load_scale(leg, wrench)
            )
            worst = max(errs, key=errs.__getitem__)
            rows.append(
                {
                    "side": side,
                    "pose": [float(x) for x in pose],
                    "compliance_error": float((np.abs(Ce - C) / row).max()),
                    "reaction_error": errs[worst],
                    "worst_reaction": worst,
                    "elastic_actuator_error": float(
                        np.abs(sol.actuator_forces - f).max() / fscale
                    ),
                    "rigid_actuator_error": float(
                        np.abs(rig.actuator_forces - f).max() / fscale
                    ),
                }
            )
            if first is None:
                first = (free, pose, C)
            bar.update()
    assert first is not None
    free, pose, C = first
    study = mesh_study(free, pose)
    row = np.abs(C).max(axis=1, keepdims=True)
    bar.update()
    shear = plate_compliance(free, pose, MESHES[-1], shear="timoshenko")
    eb = study.compliances[-1]
    shear_change = np.abs(np.diag(shear) - np.diag(eb)) / np.abs(np.diag(eb))
    # The compliance is linear; under the real load the beams are not (the
    # piston rod's axial force changes its bending stiffness).
    nonlinear = static_solution(free, pose, wrench, gravity=False).plate_displacement
    linear = C @ wrench
    bar.update()
    bar.close()
    return {
        "engine": f"Exudyn {version()}",
        "elements_per_member": elements,
        "wrench": [float(x) for x in wrench],
        "rows": rows,
        "compliance_error_max": max(r["compliance_error"] for r in rows),
        "reaction_error_max": max(r["reaction_error"] for r in rows),
        "rigid_actuator_error_max": max(r["rigid_actuator_error"] for r in rows),
        "mesh_study": {
            "pose": [float(x) for x in pose],
            "elements": list(study.elements),
            "error_vs_ours": [
                float((np.abs(Ck - C) / row).max()) for Ck in study.compliances
            ],
            "order": study.order,
            "discretisation_error": study.error,
            "extrapolated_error_vs_ours": float(
                (np.abs(study.extrapolated - C) / row).max()
            ),
        },
        "shear_effect": dict(
            zip(("x", "y", "z", "rx", "ry", "rz"), (float(x) for x in shear_change))
        ),
        "load_nonlinearity": {
            "pose": [float(x) for x in pose],
            "linear_deflection": [float(x) for x in linear],
            "exudyn_deflection": [float(x) for x in nonlinear],
            "relative_change": float(
                np.abs(nonlinear - linear).max() / np.abs(linear).max()
            ),
        },
        "compliances": {"ours": C.tolist(), "exudyn": study.compliances[-1].tolist()},
    }
