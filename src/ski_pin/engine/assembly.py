"""Assembly: closing the loops of a closed chain by Newton's method.

:func:`close_loops` holds the actuators and solves the passive joints
(forward kinematics); :func:`solve_pose` solves every joint for a prescribed
end-effector pose (numeric inverse kinematics); :func:`assemble` closes the
loops from anywhere (damped least squares, a line search, several starts).
All iterate on the closure residuals of :class:`ski_pin.engine.model.ChainModel`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ski_pin.engine.model import (
    LOCAL,
    WORLD_ALIGNED,
    ChainModel,
    placement_from_pose,
    pose_from_placement,
)
from ski_pin.engine.task import Task
from ski_pin.exceptions import ConvergenceError, InputError, SingularConfigurationError

__all__ = [
    "Assembly",
    "assemble",
    "close_loops",
    "distinct_modes",
    "held_coordinates",
    "joint_origins",
    "solve_pose",
]


def close_loops(
    chain: ChainModel,
    q_guess: NDArray[np.float64],
    actuators: NDArray[np.float64] | None = None,
    *,
    tol: float = 1e-12,
    max_iter: int = 50,
    singular_tol: float = 1e-7,
    held_joints: Sequence[str] | None = None,
) -> NDArray[np.float64]:
    """Close the loops by damped Newton on the passive joints.

    Parameters
    ----------
    q_guess
        Starting configuration ``(nq,)``.
    actuators
        Actuator coordinates ``(n_act,)`` held fixed [m, rad]; defaults to
        those in ``q_guess``.
    tol
        Convergence threshold on ``max |log6|`` [m, rad].
    max_iter
        Newton iterations before :class:`ConvergenceError`.
    singular_tol
        Smallest singular value (relative to the largest) of the passive
        block of the closure Jacobian below which the configuration is
        reported singular.
    held_joints
        The joints held (1-DOF each), in the order of ``actuators``; default
        the actuated joints.

    Returns
    -------
    q : ``(nq,)`` closed configuration.
    """
    model = chain.model
    q = np.array(q_guess, dtype=float).copy()
    if q.shape != (model.nq,) or not np.all(np.isfinite(q)):
        raise InputError(f"q_guess must be a finite array of shape ({model.nq},)")
    held_q, _, passive_v = held_coordinates(chain, held_joints)
    if actuators is not None:
        act = np.asarray(actuators, dtype=float)
        if act.shape != (len(held_q),) or not np.all(np.isfinite(act)):
            raise InputError(f"actuators must be finite, shape ({len(held_q)},)")
        q[held_q] = act
    residual = np.inf
    worst_conditioning = np.inf
    for it in range(max_iter + 1):
        _, rel = chain._closure_pass(q)
        r = chain._residual(rel)
        residual = float(np.max(np.abs(r)))
        Jr = chain._residual_jacobian(rel)[:, passive_v]
        if residual <= tol:
            _check_singular(chain, Jr, singular_tol, q)
            return q
        if it == max_iter:
            break
        dq_p, _, _, sv = np.linalg.lstsq(Jr, -r, rcond=None)
        worst_conditioning = min(worst_conditioning, sv[-1] / sv[0])
        # Trust region: no passive step longer than 0.2 (m or rad).
        step = np.max(np.abs(dq_p))
        if step > 0.2:
            dq_p *= 0.2 / step
        dv = np.zeros(model.nv)
        dv[passive_v] = dq_p
        q = pin.integrate(model, q, dv)
    if worst_conditioning < singular_tol:
        raise SingularConfigurationError(
            f"{chain.source}: loop closure did not converge (residual "
            f"{residual:.2e}) and passed a singular configuration, "
            f"sigma_min/sigma_max = {worst_conditioning:.2e} < {singular_tol:.1e}"
        )
    raise ConvergenceError("loop closure", max_iter, residual, tol)


def held_coordinates(
    chain: ChainModel, joints: Sequence[str] | None
) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.intp]]:
    """Indices of the held joints (q, then v, in their order) and of the rest (v).

    ``joints`` default to the actuated ones; each must have one coordinate.
    """
    if joints is None:
        return chain.actuated_q, chain.actuated_v, chain.passive_v
    model = chain.model
    q_idx, v_idx = [], []
    for name in joints:
        joint = model.joints[chain.joint_id(name)]
        if joint.nv != 1 or joint.nq != 1:
            raise InputError(
                f"{chain.source}: joint {name!r} is a {joint.shortname()}; a "
                "driving joint must have one coordinate (revolute or prismatic)"
            )
        q_idx.append(joint.idx_q)
        v_idx.append(joint.idx_v)
    if len(set(q_idx)) != len(q_idx):
        raise InputError(f"{chain.source}: a driving joint is named twice: {joints}")
    free = np.setdiff1d(np.arange(model.nv), v_idx)
    return np.array(q_idx, dtype=np.intp), np.array(v_idx, dtype=np.intp), free


def _check_singular(
    chain: ChainModel,
    J_passive: NDArray[np.float64],
    tol: float,
    q: NDArray[np.float64],
) -> None:
    s = np.linalg.svd(J_passive, compute_uv=False)
    if s[-1] < tol * s[0]:
        raise SingularConfigurationError(
            f"{chain.source}: singular configuration, passive closure Jacobian "
            f"has sigma_min/sigma_max = {s[-1] / s[0]:.2e} < {tol:.1e} "
            f"(q = {np.array2string(q, precision=4)})"
        )


def solve_pose(
    chain: ChainModel,
    pose: ArrayLike,
    q_guess: NDArray[np.float64] | None = None,
    tol: float = 1e-12,
    max_iter: int = 50,
    task: Task | None = None,
) -> NDArray[np.float64]:
    """Numeric inverse kinematics: the closed configuration with E at ``pose``.

    Newton (least squares) on the closure residuals stacked with
    ``log6(M_target^-1 M_E)``, over every joint. With a ``task`` (not the
    whole pose) ``pose`` holds the task's components, and their errors
    replace the ``log6`` rows (:mod:`ski_pin.engine.task`).
    """
    model, data = chain.model, chain.data
    partial = task is not None and not task.full
    goal = np.asarray(pose, dtype=float)
    target = None if partial else placement_from_pose(goal)
    q = chain.neutral() if q_guess is None else np.array(q_guess, dtype=float)
    fid = chain.frame_id(chain.end_effector_frame)

    def pose_rows(q):
        """The pose (or task) error rows and their Jacobian, after a closure pass."""
        ME = pin.updateFramePlacement(model, data, fid)
        if task is not None and partial:
            J = pin.getFrameJacobian(model, data, fid, WORLD_ALIGNED)
            return _task_error(task, ME, goal), J[list(task.rows)]
        err = target.actInv(ME)  # type: ignore[union-attr]
        J = pin.getFrameJacobian(model, data, fid, LOCAL)
        return pin.log6(err).vector, pin.Jlog6(err) @ J

    residual = np.inf
    start = q.copy()
    for _ in range(max_iter + 1):
        _, rel = chain._closure_pass(q)
        r_pose, J_pose = pose_rows(q)
        r = np.concatenate([chain._residual(rel), r_pose])
        residual = float(np.max(np.abs(r)))
        if residual <= tol:
            return q
        A = np.vstack([chain._residual_jacobian(rel), J_pose])
        dq, *_ = np.linalg.lstsq(A, -r, rcond=None)
        step = np.max(np.abs(dq))
        if step > 0.2:
            dq *= 0.2 / step
        q = pin.integrate(model, q, dq)
    # Newton did not converge: damped least squares with a line search from
    # the same start, the neutral configuration and random ones.
    starts = [("guess", start), ("neutral", chain.neutral())]
    found, best = _globalised(
        chain, starts, np.arange(model.nv), tol, 200, pose_rows, seeds=8
    )
    if found is not None:
        return found.q
    raise ConvergenceError(
        f"{chain.source}: numeric inverse kinematics (Newton, then damped least "
        "squares from 10 starts)",
        max_iter,
        min(best, residual),
        tol,
    )


def _task_error(task: Task, M: pin.SE3, goal: NDArray[np.float64]):
    """The task's components of ``M`` less their targets (angles wrapped)."""
    rows = list(task.rows)
    # The Euler angles (scipy) only where the task has an angle.
    here = pose_from_placement(M) if max(rows) >= 3 else M.translation
    err = here[rows] - goal
    ang = np.array(task.rows) >= 3
    err[ang] = (err[ang] + np.pi) % (2 * np.pi) - np.pi
    return err


@dataclass(frozen=True)
class Assembly:
    """A closed configuration found by :func:`assemble`, and how.

    Attributes
    ----------
    q
        ``(nq,)`` configuration with the loops closed [m, rad].
    residual
        Largest closure residual at ``q`` [m, rad].
    iterations
        Damped least-squares iterations of the successful start.
    start
        Which start closed: ``"guess"``, ``"neutral"`` or ``"random k"``.
    tried
        ``(start, final residual)`` of every start tried, in order.
    modes
        With ``all_modes``: the distinct assembly modes closed from the
        starts, ``q`` first. Two closed configurations are one mode when
        every joint's origin sits at the same place (to 1e-6 m), so a rod's
        spin about its own axis is no new mode.
    """

    q: NDArray[np.float64]
    residual: float
    iterations: int
    start: str
    tried: tuple[tuple[str, float], ...]
    modes: tuple[NDArray[np.float64], ...] = ()


def joint_origins(chain: ChainModel, q: NDArray[np.float64]) -> NDArray[np.float64]:
    """World positions ``(njoints - 1, 3)`` of every joint's origin at ``q``."""
    data = chain.model.createData()
    pin.forwardKinematics(chain.model, data, q)
    return np.array([data.oMi[j].translation for j in range(1, chain.model.njoints)])


def distinct_modes(chain: ChainModel, configurations, tol: float = 1e-6) -> list:
    """The configurations that differ in some joint origin by more than ``tol``."""
    kept: list = []
    for q in configurations:
        here = joint_origins(chain, q)
        if all(np.abs(here - joint_origins(chain, k)).max() > tol for k in kept):
            kept.append(q)
    return kept


def assemble(
    chain: ChainModel,
    q_guess: ArrayLike | None = None,
    actuators: ArrayLike | None = None,
    seeds: int = 8,
    tol: float = 1e-10,
    max_iter: int = 200,
    rng: np.random.Generator | None = None,
    held_joints: Sequence[str] | None = None,
    all_modes: bool = False,
) -> Assembly:
    """Close the loops from anywhere: damped least squares with a line search.

    Levenberg-Marquardt on the closure residuals over the passive joints
    (every joint when ``actuators`` is ``None`` and no guess holds them),
    with a backtracking line search on the residual's norm, from
    ``q_guess``, then from the neutral configuration, then from ``seeds``
    random configurations inside the joint limits (clipped to +-pi; an empty
    range, a URDF limit without bounds, counts as +-pi). A rank
    deficient Jacobian (an idle or a singular freedom) is damped, not
    refused. Raises :class:`ConvergenceError` naming the best residual when
    no start closes to ``tol``. ``held_joints`` names the joints
    ``actuators`` holds (default the actuated ones). With ``all_modes`` every
    start runs and :attr:`Assembly.modes` lists the distinct assembly modes
    they closed to.
    """
    model = chain.model
    held_q, _, passive_v = held_coordinates(chain, held_joints)
    held = None if actuators is None else np.asarray(actuators, dtype=float)
    if held is not None and held.shape != (len(held_q),):
        raise InputError(
            f"actuators must have shape ({len(held_q)},), got {held.shape}"
        )
    starts: list[tuple[str, NDArray[np.float64]]] = []
    if q_guess is not None:
        starts.append(("guess", np.array(q_guess, dtype=float)))
    starts.append(("neutral", chain.neutral()))
    for _, q0 in starts:
        if q0.shape != (model.nq,) or not np.all(np.isfinite(q0)):
            raise InputError(f"q_guess must be finite, shape ({model.nq},)")
    free = passive_v if held is not None else np.arange(model.nv)
    found, best = _globalised(
        chain, starts, free, tol, max_iter, None, seeds, rng, held_q, held, all_modes
    )
    if found is not None:
        return found
    raise ConvergenceError(
        f"{chain.source}: loop closure from {len(starts) + seeds} starts",
        max_iter,
        best,
        tol,
    )


def _globalised(
    chain, starts, free, tol, max_iter, extra, seeds, rng=None, held_q=None,
    held=None, all_modes=False,
) -> tuple[Assembly | None, float]:  # fmt: skip
    """Levenberg-Marquardt from each start, then ``seeds`` random ones.

    Returns the first :class:`Assembly` that closes to ``tol`` (or ``None``)
    and the best residual reached. ``extra(q)`` adds rows (a pose's error) to
    the closure residual; ``held`` values are written at ``held_q`` of every
    start.
    """
    model = chain.model
    rng = np.random.default_rng(0) if rng is None else rng
    lower = np.clip(model.lowerPositionLimit, -np.pi, np.pi)
    upper = np.clip(model.upperPositionLimit, -np.pi, np.pi)
    unset = lower >= upper  # a URDF limit without lower/upper reads [0, 0]
    lower[unset], upper[unset] = -np.pi, np.pi
    starts = list(starts)
    for k in range(seeds):
        starts.append((f"random {k}", lower + (upper - lower) * rng.random(model.nq)))
    tried = []
    first: tuple | None = None
    closed = []
    for name, q0 in starts:
        q0 = np.array(q0, dtype=float)
        if model.nq != model.nv:
            q0 = pin.normalize(model, q0)  # random quaternions are not unit
        if held is not None:
            q0[held_q] = held
        q, r, it = _levenberg_marquardt(chain, q0, free, tol, max_iter, extra)
        tried.append((name, r))
        if r <= tol:
            first = first or (q, r, it, name)
            closed.append(q)
            if not all_modes:
                break
    if first is None:
        return None, min(r for _, r in tried)
    q, r, it, name = first
    modes = tuple(distinct_modes(chain, closed)) if all_modes else ()
    return Assembly(q, r, it, name, tuple(tried), modes), r


def _levenberg_marquardt(chain, q, free, tol, max_iter, extra=None):
    """Damped least squares with a backtracking line search; (q, residual, its)."""
    model = chain.model

    def evaluate(q):
        _, rel = chain._closure_pass(q)
        r, J = chain._residual(rel), chain._residual_jacobian(rel)
        if extra is None:
            return r, J
        r_extra, J_extra = extra(q)
        return np.concatenate([r, r_extra]), np.vstack([J, J_extra])

    r, J = evaluate(q)
    cost = float(r @ r)
    damping = 1e-3
    for it in range(max_iter):
        if not r.size or np.max(np.abs(r)) <= tol:
            return q, float(np.max(np.abs(r), initial=0.0)), it
        Jf = J[:, free]
        H = Jf.T @ Jf
        g = Jf.T @ r
        step = -np.linalg.solve(H + damping * (np.trace(H) / len(free) + 1e-12)
                                * np.eye(len(free)), g)  # fmt: skip
        t = 1.0
        while t > 1e-4:
            dv = np.zeros(model.nv)
            dv[free] = t * step
            q_new = pin.integrate(model, q, dv)
            r_new, J_new = evaluate(q_new)
            if float(r_new @ r_new) < cost:
                q, r, J, cost = q_new, r_new, J_new, float(r_new @ r_new)
                damping = max(damping / 3.0, 1e-9)
                break
            t *= 0.5
        else:
            damping *= 10.0
            if damping > 1e8:
                break
    return q, float(np.max(np.abs(r), initial=0.0)), max_iter
