"""Batched tree quantities over samples: two Pinocchio calls per sample.

Python-side work per sample is what made the per-sample route slow: reading
Pinocchio's ``data.oMi`` and ``data.f`` element by element costs about 8 us
per leg-sample each, more than the C++ it reads. The batch route asks
Pinocchio for whole matrices only, and does the rest once per trajectory in
numpy:

- ``computeJointJacobians`` on a *probe model* (the tree with two massless
  revolute joints, RX then RY, at zero after every joint) gives the world
  Jacobian ``J (6, nv)`` of the real joints and, in the probe columns, the
  world placement of every joint frame: the RX and RY columns are
  ``[p x R e_x; R e_x]`` and ``[p x R e_y; R e_y]``, which fix ``R`` and ``p``;
- ``computeJointJacobiansTimeVariation`` gives ``dJ/dt``;
- ``rneaInParallel`` (one thread) gives the joint torques of every sample in
  one C++ call.

The 6D joint wrenches (the reactions) are the Newton-Euler sums of the body
wrenches over each joint's subtree, formed in world axes from those
Jacobians. Their projection on the joint axes must equal Pinocchio's RNEA
torques; the difference is kept as a per-sample self-check.

Mechanisms with multi-DOF joints (``nq != nv`` or a joint with ``nv > 1``)
use the per-sample route instead (:func:`supports_batch`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ski_pin.engine.model import ChainModel
from ski_pin.exceptions import InputError

__all__ = [
    "BATCH_CHUNK",
    "BATCH_MIN_SAMPLES",
    "TreeBatch",
    "TreeSamples",
    "chunks",
    "cross",
    "motion_cross",
    "rotate",
    "rotate_back",
    "supports_batch",
    "to_frame",
    "tree_batch",
    "use_batch",
]

#: Below this many samples the per-sample route is faster (the batch route's
#: cost is mostly a fixed few hundred numpy calls).
BATCH_MIN_SAMPLES = 16
#: Longer batches are cut into chunks of this many samples: beyond a few
#: thousand samples the temporaries leave the caches and every sample costs
#: twice as much (measured: 30 us per leg-sample in chunks, 65-78 us whole, for
#: 20,001 samples).
BATCH_CHUNK = 1024


def chunks(n: int, size: int | None = None) -> list[slice]:
    """``range(n)`` cut into slices of at most ``size`` (:data:`BATCH_CHUNK`)."""
    size = BATCH_CHUNK if size is None else size
    return [slice(s, min(s + size, n)) for s in range(0, n, size)]


def use_batch(mech: ChainModel, n_samples: int) -> bool:
    """Whether ``n_samples`` of ``mech`` go through the batch route."""
    return n_samples >= BATCH_MIN_SAMPLES and supports_batch(mech)


def supports_batch(mech: ChainModel) -> bool:
    """True when every joint of the tree has one coordinate and one velocity."""
    model = mech.model
    return model.nq == model.nv and all(
        model.joints[j].nv == 1 and model.joints[j].nq == 1
        for j in range(1, model.njoints)
    )


def cross(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Cross product of component-first stacks ``(3, ...)``."""
    return np.stack(
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    )


def rotate(R: NDArray[np.float64], x: NDArray[np.float64]) -> NDArray[np.float64]:
    """``R x`` for component-first ``R (3, 3, ...)`` and ``x (3, ...)``."""
    return R[:, 0] * x[0] + R[:, 1] * x[1] + R[:, 2] * x[2]


def rotate_back(R: NDArray[np.float64], x: NDArray[np.float64]) -> NDArray[np.float64]:
    """``R^T x`` for component-first ``R (3, 3, ...)`` and ``x (3, ...)``."""
    return R[0] * x[0] + R[1] * x[1] + R[2] * x[2]


def to_frame(
    R: NDArray[np.float64], p: NDArray[np.float64], m: NDArray[np.float64]
) -> NDArray[np.float64]:
    """World motion vectors ``m (6, N, ...)`` expressed in frames ``(R, p)``.

    ``m`` is [linear at the world origin; angular]; the result is [linear at
    the frame origin; angular], in the frame's axes. ``R (3, 3, N)``,
    ``p (3, N)``, component-first; extra trailing axes of ``m`` broadcast.
    """
    extra = (None,) * (m.ndim - 2)
    Rx, px = R[(Ellipsis,) + extra], p[(Ellipsis,) + extra]
    lin = m[:3] - cross(px, m[3:])
    return np.concatenate([rotate_back(Rx, lin), rotate_back(Rx, m[3:])])


def motion_cross(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Spatial motion cross product ``a x b`` of ``(6, ...)`` [linear; angular]."""
    return np.concatenate(
        [cross(a[3:], b[:3]) + cross(a[:3], b[3:]), cross(a[3:], b[3:])]
    )


@dataclass(frozen=True)
class TreeSamples:
    """World Jacobians and joint placements of a tree along samples.

    Attributes
    ----------
    jacobian
        ``(6, N, nv)`` world Jacobian (spatial velocity at the world origin,
        [linear; angular]) of every joint's column, component-first.
    rotation, position
        ``(3, 3, N, nj)`` and ``(3, N, nj)`` world placement of each joint
        frame (universe excluded) [m], component-first.
    jacobian_rate
        ``(6, N, nv)`` time derivative of ``jacobian`` at the samples'
        velocities, or ``None`` until :meth:`TreeBatch.with_rates`.
    """

    jacobian: NDArray[np.float64]
    rotation: NDArray[np.float64]
    position: NDArray[np.float64]
    jacobian_rate: NDArray[np.float64] | None = None

    def take(self, sl: slice) -> TreeSamples:
        """The samples ``sl`` (views)."""
        rate = None if self.jacobian_rate is None else self.jacobian_rate[:, sl]
        return TreeSamples(
            self.jacobian[:, sl], self.rotation[:, :, sl], self.position[:, sl], rate
        )

    @staticmethod
    def concatenate(parts: list[TreeSamples]) -> TreeSamples:
        """The samples of ``parts`` one after the other."""
        rates = [p.jacobian_rate for p in parts]
        return TreeSamples(
            np.concatenate([p.jacobian for p in parts], axis=1),
            np.concatenate([p.rotation for p in parts], axis=2),
            np.concatenate([p.position for p in parts], axis=1),
            None if any(r is None for r in rates) else np.concatenate(rates, axis=1),  # type: ignore[arg-type]
        )

    def placements(self) -> NDArray[np.float64]:
        """``(N, nj, 4, 4)`` homogeneous joint placements."""
        n, nj = self.position.shape[1:]
        out = np.zeros((n, nj, 4, 4))
        out[..., :3, :3] = np.moveaxis(self.rotation, (0, 1), (2, 3))
        out[..., :3, 3] = np.moveaxis(self.position, 0, 2)
        out[..., 3, 3] = 1.0
        return out

    def frame(
        self, joint: int, placement: pin.SE3
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """World ``R (3, 3, N)`` and ``p (3, N)`` of a frame fixed to ``joint``."""
        R, p = self.rotation[..., joint - 1], self.position[..., joint - 1]
        Rf = np.einsum("ijn,jk->ikn", R, placement.rotation)
        return Rf, p + rotate(R, placement.translation[:, None])


class TreeBatch:
    """Batched kinematics and Newton-Euler sums of one mechanism's tree.

    Built once per mechanism (:func:`tree_batch`); holds the probe model,
    the support and subtree masks and the scratch ``Data``.
    """

    def __init__(self, mech: ChainModel) -> None:
        model = mech.model
        self.model = model
        self.data = model.createData()
        self.nj = model.njoints - 1
        probe = pin.Model()
        probe.gravity = model.gravity
        last = {0: 0}
        real, rx, ry = [], [], []
        for j in range(1, model.njoints):
            jid = probe.addJoint(
                last[model.parents[j]],
                model.joints[j],
                model.jointPlacements[j],
                model.names[j],
            )
            real.append(probe.idx_vs[jid])
            jid = probe.addJoint(
                jid, pin.JointModelRX(), pin.SE3.Identity(), f"{model.names[j]}__rx"
            )
            rx.append(probe.idx_vs[jid])
            jid = probe.addJoint(
                jid, pin.JointModelRY(), pin.SE3.Identity(), f"{model.names[j]}__ry"
            )
            ry.append(probe.idx_vs[jid])
            last[j] = jid
        self.probe = probe
        self.probe_data = probe.createData()
        self._real = np.array(real)
        self._real_q = np.array(
            [probe.idx_qs[probe.getJointId(n)] for n in list(model.names)[1:]]
        )
        self._rx, self._ry = np.array(rx), np.array(ry)
        # support[k, i]: column i moves body k; subtree[j, k]: body k is in
        # subtree(j) (joint ids shifted by one: the universe is dropped).
        self.support = np.zeros((self.nj, model.nv))
        self.subtree = np.zeros((self.nj, self.nj))
        for k in range(1, model.njoints):
            for i in model.supports[k]:
                if i > 0:
                    self.support[k - 1, model.idx_vs[i]] = 1.0
                    self.subtree[i - 1, k - 1] = 1.0
        #: Joint (id - 1) of each velocity column.
        self.column_joint = np.zeros(model.nv, dtype=np.intp)
        for j in range(1, model.njoints):
            self.column_joint[model.idx_vs[j]] = j - 1
        self._pools: dict[int, tuple[pin.Model, pin.ModelPool]] = {}

    # ------------------------------------------------------------ kinematics
    def samples(self, q: NDArray[np.float64]) -> TreeSamples:
        """World Jacobians and joint placements at configurations ``(N, nq)``."""
        n = q.shape[0]
        qp = np.zeros((n, self.probe.nq))
        qp[:, self._real_q] = q
        Jp = np.empty((n, 6, self.probe.nv))
        probe, pdata = self.probe, self.probe_data
        for i in range(n):
            Jp[i] = pin.computeJointJacobians(probe, pdata, qp[i])
        Jp = Jp.transpose(1, 0, 2)
        ex, ey = Jp[3:, :, self._rx], Jp[3:, :, self._ry]  # (3, N, nj)
        wx, wy = Jp[:3, :, self._rx], Jp[:3, :, self._ry]
        ez = cross(ex, ey)
        # w = p x u for u = ex, ey fixes p (see the module docstring).
        p = (
            np.sum(wy * ez, axis=0) * ex
            - np.sum(wx * ez, axis=0) * ey
            + np.sum(wx * ey, axis=0) * ez
        )
        R = np.stack([ex, ey, ez], axis=1)
        return TreeSamples(np.ascontiguousarray(Jp[:, :, self._real]), R, p)

    def with_rates(
        self, tree: TreeSamples, q: NDArray[np.float64], v: NDArray[np.float64]
    ) -> TreeSamples:
        """The same samples with ``dJ/dt`` at velocities ``v (N, nv)``."""
        n = q.shape[0]
        dJ = np.empty((n, 6, self.model.nv))
        model, data = self.model, self.data
        for i in range(n):
            pin.computeJointJacobiansTimeVariation(model, data, q[i], v[i])
            dJ[i] = data.dJ
        return TreeSamples(
            tree.jacobian,
            tree.rotation,
            tree.position,
            np.ascontiguousarray(dJ.transpose(1, 0, 2)),
        )

    def body_motion(
        self, J: NDArray[np.float64], joint: int, v: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """``(6, N)``: the body-of-``joint`` columns of ``J (6, N, nv)`` times ``v``."""
        return np.sum(J * (v * self.support[joint - 1]), axis=2)

    def closure_jacobian(
        self, tree: TreeSamples, closures
    ) -> tuple[NDArray[np.float64], list[tuple[NDArray[np.float64], ...]]]:
        """Stacked closure Jacobians ``(N, n_rows, nv)``, as :class:`ChainModel`'s.

        Row block k is the twist of c2 relative to c1 in c1 axes (linear rows
        only for a point closure). Also returns, per closure, the c1 frame
        ``(R, p)`` and the relative world Jacobian ``J_c2 - J_c1``.
        """
        blocks: list[NDArray[np.float64]] = []
        frames: list[tuple[NDArray[np.float64], ...]] = []
        for c in closures:
            Rc, pc = tree.frame(c.parent_joint, c.parent_placement)
            dJ = tree.jacobian * (
                self.support[c.child_joint - 1] - self.support[c.parent_joint - 1]
            )
            blocks.append(to_frame(Rc, pc, dJ)[: c.rows])
            frames.append((Rc, pc, dJ))
        return np.concatenate(blocks).transpose(1, 0, 2), frames

    def closure_drift(
        self,
        tree: TreeSamples,
        closures,
        frames: list[tuple[NDArray[np.float64], ...]],
        v: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """``Jdot v`` of the closure rows ``(N, n_rows)`` (needs the rates).

        For a weld, ``d/dt (c1Xo dV) = c1Xo (dJdot v - V_c1 x dV)`` with ``dV``
        the world relative twist; a point adds ``w_rel x v_rel`` (c1 axes).
        """
        if tree.jacobian_rate is None:
            raise InputError("closure_drift needs the Jacobian rates (with_rates)")
        out = []
        for c, (Rc, pc, dJ) in zip(closures, frames):
            mask = self.support[c.child_joint - 1] - self.support[c.parent_joint - 1]
            dV = np.sum(dJ * v, axis=2)
            dA = np.sum(tree.jacobian_rate * (v * mask), axis=2)
            V1 = self.body_motion(tree.jacobian, c.parent_joint, v)
            drift = to_frame(Rc, pc, dA - motion_cross(V1, dV))
            if c.rows == 3:
                rel = to_frame(Rc, pc, dV)
                drift = drift[:3] + cross(rel[3:], rel[:3])
            out.append(drift)
        return np.concatenate(out).T

    def frame_jacobian(
        self, tree: TreeSamples, joint: int, placement: pin.SE3
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """LOCAL_WORLD_ALIGNED Jacobian ``(N, 6, nv)`` of a frame fixed to ``joint``.

        Also returns the frame's world position ``(3, N)``.
        """
        _, pf = tree.frame(joint, placement)
        J = tree.jacobian * self.support[joint - 1]
        lin = J[:3] - cross(pf[..., None], J[3:])
        return np.concatenate([lin, J[3:]]).transpose(1, 0, 2), pf

    def frame_classical_bias(
        self,
        tree: TreeSamples,
        joint: int,
        position: NDArray[np.float64],
        v: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """Classical acceleration ``(N, 6)`` of a frame at zero joint acceleration.

        [linear of the frame origin; angular], world axes (needs the rates).
        """
        if tree.jacobian_rate is None:
            raise InputError("frame_classical_bias needs the Jacobian rates")
        V = self.body_motion(tree.jacobian, joint, v)
        B = self.body_motion(tree.jacobian_rate, joint, v)
        w = V[3:]
        pdot = V[:3] - cross(position, w)
        lin = B[:3] - cross(position, B[3:]) + cross(w, pdot)
        return np.concatenate([lin, B[3:]]).T

    # -------------------------------------------------------------- dynamics
    def _pool(self, model: pin.Model) -> pin.ModelPool:
        key = id(model)
        if key not in self._pools:
            self._pools[key] = (model, pin.ModelPool(model, 1))
        return self._pools[key][1]

    def rnea(
        self,
        model: pin.Model,
        q: NDArray[np.float64],
        v: NDArray[np.float64],
        a: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """Pinocchio's RNEA of every sample in one call ``(N, nv)`` (one thread)."""
        tau = np.zeros((model.nv, q.shape[0]), order="F")
        pin.rneaInParallel(
            1,
            self._pool(model),
            np.asfortranarray(q.T),
            np.asfortranarray(v.T),
            np.asfortranarray(a.T),
            tau,
        )
        return tau.T

    def joint_wrenches(
        self,
        model: pin.Model,
        tree: TreeSamples,
        v: NDArray[np.float64],
        a: NDArray[np.float64],
        external: dict[int, NDArray[np.float64]] | None = None,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Joint wrenches of the tree by subtree Newton-Euler sums, batched.

        Parameters
        ----------
        model
            The tree (or a variant of it with other inertias).
        tree
            Jacobians, placements and ``dJ/dt`` at the samples.
        v, a
            ``(N, nv)`` joint velocities and accelerations.
        external
            Joint id -> ``(N, 6)`` external wrench on that body, in its joint
            frame [N, N m] (as RNEA's ``fext``).

        Returns
        -------
        local : ``(N, nj, 6)`` the wrench that the parent exerts on the child
            through each joint, joint frame, moment about its origin (RNEA's
            ``data.f``); world : ``(6, N, nj)`` the same at the world origin,
            world axes.
        """
        if tree.jacobian_rate is None:
            raise InputError("joint_wrenches needs the Jacobian rates (with_rates)")
        R, p = tree.rotation, tree.position
        St = self.support.T
        V = (tree.jacobian * v) @ St  # (6, N, nb)
        A = (tree.jacobian * a + tree.jacobian_rate * v) @ St
        inert = [model.inertias[j] for j in range(1, model.njoints)]
        mass = np.array([I.mass for I in inert])
        lever = np.array([I.lever for I in inert]).T[:, None, :]  # (3, 1, nb)
        Ic = np.moveaxis(np.array([I.inertia for I in inert]), 0, 2)[:, :, None]
        g = model.gravity.linear[:, None, None]
        c = p + rotate(R, lever)  # CoM, world [m]
        w, wd = V[3:], A[3:]
        vc = V[:3] + cross(w, c)
        ac = A[:3] + cross(wd, c) + cross(w, vc)
        F = mass * (ac - g)
        wb, wdb = rotate_back(R, w), rotate_back(R, wd)
        Nb = rotate(Ic, wdb) + cross(wb, rotate(Ic, wb))
        M = rotate(R, Nb) + cross(c, F)
        if external:
            for j, fx in external.items():
                Rj, pj = R[..., j - 1], p[..., j - 1]
                fw = rotate(Rj, fx[:, :3].T)
                F[..., j - 1] -= fw
                M[..., j - 1] -= rotate(Rj, fx[:, 3:].T) + cross(pj, fw)
        world = np.concatenate([F, M]) @ self.subtree.T  # (6, N, nj)
        f_loc = rotate_back(R, world[:3])
        m_loc = rotate_back(R, world[3:] - cross(p, world[:3]))
        local = np.moveaxis(np.concatenate([f_loc, m_loc]), 0, 2)
        return local, world

    def external_wrenches(
        self, tree: TreeSamples, joint: int, f_local: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Static tree wrenches of an external wrench alone (no motion, no gravity).

        ``f_local (N, 6)`` acts on the body of ``joint``, in its joint frame.
        Returns the joint wrenches ``(N, nj, 6)`` (joint frames, as RNEA's
        ``data.f``) and the torques ``(N, nv)`` (RNEA's ``-J^T f``).
        """
        R, p = tree.rotation, tree.position
        Rj, pj = R[..., joint - 1], p[..., joint - 1]
        fw = rotate(Rj, f_local[:, :3].T)
        body = np.concatenate([fw, rotate(Rj, f_local[:, 3:].T) + cross(pj, fw)])
        world = -body[..., None] * self.subtree[:, joint - 1]  # (6, N, nj)
        f_loc = rotate_back(R, world[:3])
        m_loc = rotate_back(R, world[3:] - cross(p, world[:3]))
        local = np.moveaxis(np.concatenate([f_loc, m_loc]), 0, 2)
        return local, self.joint_torques(tree, world)

    def joint_torques(
        self, tree: TreeSamples, world_wrenches: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """``(N, nv)`` projection of the world joint wrenches on the joint axes."""
        return np.sum(tree.jacobian * world_wrenches[..., self.column_joint], axis=0)


def tree_batch(mech: ChainModel) -> TreeBatch:
    """The mechanism's :class:`TreeBatch`, built on first use."""
    data = mech.chain_data
    if data.tree_batch is None:
        data.tree_batch = TreeBatch(mech)
    return data.tree_batch
