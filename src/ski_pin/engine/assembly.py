"""Assembly: closing the loops of a closed chain by Newton's method.

:func:`close_loops` holds the actuators and solves the passive joints
(forward kinematics); :func:`solve_pose` solves every joint for a prescribed
end-effector pose (numeric inverse kinematics). Both are damped Newton
iterations on the closure residuals of :class:`ski_pin.engine.model.ChainModel`.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ski_pin.engine.model import LOCAL, ChainModel, placement_from_pose
from ski_pin.exceptions import ConvergenceError, InputError, SingularConfigurationError

__all__ = ["close_loops", "solve_pose"]


def close_loops(
    chain: ChainModel,
    q_guess: NDArray[np.float64],
    actuators: NDArray[np.float64] | None = None,
    *,
    tol: float = 1e-12,
    max_iter: int = 50,
    singular_tol: float = 1e-7,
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

    Returns
    -------
    q : ``(nq,)`` closed configuration.
    """
    model = chain.model
    q = np.array(q_guess, dtype=float).copy()
    if q.shape != (model.nq,) or not np.all(np.isfinite(q)):
        raise InputError(f"q_guess must be a finite array of shape ({model.nq},)")
    if actuators is not None:
        act = np.asarray(actuators, dtype=float)
        if act.shape != (len(chain.actuated_joints),) or not np.all(np.isfinite(act)):
            raise InputError(
                f"actuators must be finite, shape ({len(chain.actuated_joints)},)"
            )
        q[chain.actuated_q] = act
    residual = np.inf
    worst_conditioning = np.inf
    for it in range(max_iter + 1):
        _, rel = chain._closure_pass(q)
        r = chain._residual(rel)
        residual = float(np.max(np.abs(r)))
        Jr = chain._residual_jacobian(rel)[:, chain.passive_v]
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
        dv[chain.passive_v] = dq_p
        q = pin.integrate(model, q, dv)
    if worst_conditioning < singular_tol:
        raise SingularConfigurationError(
            f"{chain.source}: loop closure did not converge (residual "
            f"{residual:.2e}) and passed a singular configuration, "
            f"sigma_min/sigma_max = {worst_conditioning:.2e} < {singular_tol:.1e}"
        )
    raise ConvergenceError("loop closure", max_iter, residual, tol)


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
) -> NDArray[np.float64]:
    """Numeric inverse kinematics: the closed configuration with E at ``pose``.

    Newton (least squares) on the closure residuals stacked with
    ``log6(M_target^-1 M_E)``, over every joint.
    """
    model, data = chain.model, chain.data
    target = placement_from_pose(np.asarray(pose, dtype=float))
    q = chain.neutral() if q_guess is None else np.array(q_guess, dtype=float)
    fid = chain.frame_id(chain.end_effector_frame)
    residual = np.inf
    for _ in range(max_iter + 1):
        _, rel = chain._closure_pass(q)
        rows = [chain._residual(rel)]
        blocks = [chain._residual_jacobian(rel)]
        ME = pin.updateFramePlacement(model, data, fid)
        err = target.actInv(ME)
        rows.append(pin.log6(err).vector)
        blocks.append(pin.Jlog6(err) @ pin.getFrameJacobian(model, data, fid, LOCAL))
        r = np.concatenate(rows)
        residual = float(np.max(np.abs(r)))
        if residual <= tol:
            return q
        dq, *_ = np.linalg.lstsq(np.vstack(blocks), -r, rcond=None)
        step = np.max(np.abs(dq))
        if step > 0.2:
            dq *= 0.2 / step
        q = pin.integrate(model, q, dq)
    raise ConvergenceError("numeric inverse kinematics", max_iter, residual, tol)
