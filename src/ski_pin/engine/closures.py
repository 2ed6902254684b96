"""The closure equations of a chain: residual, velocity Jacobian and drift.

:class:`ClosureEquations` is the part of
:class:`~ski_pin.engine.model.ChainModel` that evaluates its loop closures
at a configuration (the convention is in :mod:`ski_pin.engine.model`); it
reads the chain's ``model``, ``closures`` and its data's Pinocchio scratch.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

__all__ = ["LOCAL", "WORLD_ALIGNED", "ClosureEquations"]

LOCAL = pin.ReferenceFrame.LOCAL
WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class ClosureEquations:
    """Residual, Jacobian and drift of a chain's closures (a mixin).

    The class that mixes it in provides ``model`` (``pin.Model``), ``data``
    (its ``pin.Data``), ``closures`` and ``_chain_data``.
    """

    model: Any
    data: Any
    closures: Any
    _chain_data: Any

    def _closure_pass(self, q: NDArray[np.float64], jacobian: bool = True):
        """Closure placements (and Jacobian) in one forward-kinematics pass.

        Returns ``(J or None, [c1Mc2 per closure])``.
        """
        model, data = self.model, self.data
        if jacobian:
            pin.computeJointJacobians(model, data, q)
        else:
            pin.forwardKinematics(model, data, q)
        blocks, rel = [], []
        for c in self.closures:
            o1 = pin.updateFramePlacement(model, data, c.parent_frame_id)
            o2 = pin.updateFramePlacement(model, data, c.child_frame_id)
            c1Mc2 = o1.actInv(o2)
            rel.append(c1Mc2)
            if jacobian:
                J1 = pin.getFrameJacobian(model, data, c.parent_frame_id, LOCAL)
                J2 = pin.getFrameJacobian(model, data, c.child_frame_id, LOCAL)
                blocks.append(c1Mc2.toActionMatrix() @ J2 - J1)
        self._chain_data.closure_blocks = blocks
        if jacobian and not blocks:
            return np.zeros((0, model.nv)), rel
        if not jacobian:
            return None, rel
        # A point closure keeps the linear rows (the relative velocity of the
        # point, valid where the points coincide).
        return np.vstack([b[: c.rows] for b, c in zip(blocks, self.closures)]), rel

    def _residual(self, rel: list[pin.SE3]) -> NDArray[np.float64]:
        """Stacked residuals: ``log6`` for welds, ``c1 -> c2`` offset for points."""
        if not rel:
            return np.zeros(0)
        return np.concatenate(
            [
                pin.log6(M).vector if c.rows == 6 else M.translation
                for M, c in zip(rel, self.closures)
            ]
        )

    def _residual_jacobian(self, rel: list[pin.SE3]) -> NDArray[np.float64]:
        """Jacobian of :meth:`_residual` (needs the last :meth:`_closure_pass`)."""
        out = []
        for M, c, J6 in zip(rel, self.closures, self._chain_data.closure_blocks):
            xi = M.toActionMatrixInverse() @ J6  # relative twist in c2 axes
            out.append(pin.Jlog6(M) @ xi if c.rows == 6 else M.rotation @ xi[:3])
        if not out:
            return np.zeros((0, self.model.nv))
        return np.vstack(out)

    def closure_residual(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """Stacked ``log6(c1Mc2)`` of every weld ``(6 n_closures,)`` [m, rad]."""
        return self._residual(self._closure_pass(q, False)[1])

    def closure_jacobian(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """Velocity Jacobian of the relative twists ``(6 n_closures, nv)``.

        Row block k is ``c1Xc2 J_c2 - J_c1`` (LOCAL frame Jacobians): the twist
        of c2 relative to c1 in c1 axes. Computes forward kinematics.
        """
        return self._closure_pass(q)[0]

    def closure_drift(
        self, q: NDArray[np.float64], v: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """The term ``Jdot v`` of the closure acceleration ``J a + Jdot v``.

        Computed from Pinocchio's spatial accelerations at zero joint
        acceleration, so ``J a + closure_drift(q, v)`` is the time derivative
        of the relative twist ``J v`` (valid at any configuration).
        """
        pin.forwardKinematics(self.model, self.data, q, v, np.zeros(self.model.nv))
        return self._drift_from_data()

    def _drift_from_data(self) -> NDArray[np.float64]:
        # Needs forwardKinematics(q, v, 0) in self.data.
        model, data = self.model, self.data
        out = []
        for c in self.closures:
            o1 = pin.updateFramePlacement(model, data, c.parent_frame_id)
            o2 = pin.updateFramePlacement(model, data, c.child_frame_id)
            v1 = pin.getFrameVelocity(model, data, c.parent_frame_id, LOCAL)
            v2 = pin.getFrameVelocity(model, data, c.child_frame_id, LOCAL)
            a1 = pin.getFrameAcceleration(model, data, c.parent_frame_id, LOCAL)
            a2 = pin.getFrameAcceleration(model, data, c.child_frame_id, LOCAL)
            c1Mc2 = o1.actInv(o2)
            # d/dt (c1Xc2 v2 - v1) = c1Xc2 (a2 + v_rel_c2 x v2) - a1,
            # with v_rel_c2 = v2 - c2Xc1 v1; v_rel_c2 x v2 = -(c2Xc1 v1) x v2.
            term = a2 - c1Mc2.actInv(v1).cross(v2)
            drift = (c1Mc2.act(term) - a1).vector
            if c.rows == 3:
                # The point's acceleration: linear part plus w_rel x v_rel.
                rel = (c1Mc2.act(v2) - v1).vector
                drift = drift[:3] + np.cross(rel[3:], rel[:3])
            out.append(drift)
        return np.concatenate(out) if out else np.zeros(0)
