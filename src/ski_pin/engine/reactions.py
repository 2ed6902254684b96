"""Joint and closure reactions of a closed chain, batched over samples.

RNEA on the spanning tree gives each joint's wrench without the closures;
RNEA is linear in the external forces, so the closures' multipliers
(``+lambda`` on a weld's child side, ``-lambda`` on its parent side) add to
every joint whose subtree holds that side. :func:`reactions_from` does that
for any split of the redundant multipliers (rigid or compliant).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ski_pin.engine.batch import cross, rotate, rotate_back
from ski_pin.engine.model import ChainModel

__all__ = [
    "JointReaction",
    "closure_forces",
    "closure_wrenches",
    "joint_frames",
    "reactions_from",
]

#: World rotations ``R (3, 3, N, nj)`` and positions ``p (3, N, nj)`` of joints.
Frames = tuple[NDArray[np.float64], NDArray[np.float64]]


@dataclass(frozen=True)
class JointReaction:
    """Wrench that the parent side exerts on the child side of one joint.

    Attributes
    ----------
    name
        Joint (or closure) name.
    joint
        ``(N, 6)`` [force; moment] in the joint frame, moment about its origin
        [N, N m].
    world
        ``(N, 6)`` the same wrench in world axes, moment still about the joint
        frame origin.
    """

    name: str
    joint: NDArray[np.float64]
    world: NDArray[np.float64]

    @property
    def force_world(self) -> NDArray[np.float64]:
        """``(N, 3)`` [N]."""
        return self.world[:, :3]

    @property
    def moment_world(self) -> NDArray[np.float64]:
        """``(N, 3)`` [N m] about the joint frame origin."""
        return self.world[:, 3:]


def joint_frames(placements: NDArray[np.float64]) -> Frames:
    """Component-first ``R (3, 3, N, nj)`` and ``p (3, N, nj)`` of placements."""
    R = np.ascontiguousarray(np.moveaxis(placements[..., :3, :3], (2, 3), (0, 1)))
    return R, np.ascontiguousarray(np.moveaxis(placements[..., :3, 3], 2, 0))


def reactions_from(
    mech: ChainModel,
    tree_wrenches: NDArray[np.float64],
    placements: NDArray[np.float64],
    lam: NDArray[np.float64],
    frames: Frames | None = None,
) -> dict[str, JointReaction]:
    """Joint and weld reactions for closure multipliers ``lam``, batched.

    ``tree_wrenches (N, nj, 6)`` are RNEA's joint wrenches of the tree with the
    external load but without the closures, ``placements (N, nj, 4, 4)`` the
    joints' world placements (``frames``: the same as :func:`joint_frames`
    gives, if at hand). RNEA is linear in the external forces, so the welds'
    wrenches (``+lambda`` on the child side, ``-lambda`` on the parent side)
    add to every joint whose subtree holds that side.
    """
    n, nj = tree_wrenches.shape[:2]
    R, p = joint_frames(placements) if frames is None else frames
    joint_w = closure_wrenches(
        mech, tree_wrenches, placements, lam, np.arange(nj), (R, p)
    )
    jw = np.moveaxis(joint_w, 2, 0)
    world_w = np.moveaxis(np.concatenate([rotate(R, jw[:3]), rotate(R, jw[3:])]), 0, 2)
    out = {
        name: JointReaction(name, joint_w[:, k], world_w[:, k])
        for k, name in enumerate(mech.joint_names)
    }
    for k, (c, sl) in enumerate(zip(mech.closures, mech.closure_slices)):
        lam6 = np.zeros((n, 6))
        lam6[:, : c.rows] = lam[:, sl]
        Rc, _ = _closure_frame(c, R, p)
        world = np.concatenate([rotate(Rc, lam6[:, :3].T), rotate(Rc, lam6[:, 3:].T)])
        out[c.name] = JointReaction(c.name, lam6, world.T.copy())
    return out


def _closure_frame(
    c, R: NDArray[np.float64], p: NDArray[np.float64]
) -> tuple[NDArray[np.float64], ...]:
    """World ``R (3, 3, N)``, ``p (3, N)`` of a closure's c1 frame."""
    X1 = c.parent_placement
    Rj, pj = R[..., c.parent_joint - 1], p[..., c.parent_joint - 1]
    Rc = np.einsum("ijn,jk->ikn", Rj, X1.rotation)
    return Rc, pj + rotate(Rj, X1.translation[:, None])


def closure_wrenches(
    mech: ChainModel,
    tree_wrenches: NDArray[np.float64],
    placements: NDArray[np.float64],
    lam: NDArray[np.float64],
    joints: NDArray[np.intp],
    frames: Frames | None = None,
) -> NDArray[np.float64]:
    """Joint wrenches ``(N, m, 6)`` at ``joints`` (ids - 1) with the welds' wrenches.

    ``tree_wrenches (N, m, 6)`` are the tree's wrenches at those joints (joint
    frames); the multipliers ``lam (N, n_rows)`` act ``+lambda`` on each weld's
    child side and ``-lambda`` on its parent side, and add to every joint whose
    subtree holds that side (RNEA is linear in the external forces).
    """
    n = lam.shape[0]
    sub = _subtree_masks(mech)[joints]  # (m, n_closures, 2)
    R_all, p_all = joint_frames(placements) if frames is None else frames
    R, p = R_all[..., joints], p_all[..., joints]  # (3, 3, N, m), (3, N, m)
    delta_w = np.zeros((6, n, len(joints)))  # at the world origin, world axes
    for k, (c, sl) in enumerate(zip(mech.closures, mech.closure_slices)):
        lam6 = np.zeros((6, n))
        lam6[: c.rows] = lam[:, sl].T
        Rc, pc = _closure_frame(c, R_all, p_all)
        fw = rotate(Rc, lam6[:3])
        w = np.concatenate([fw, rotate(Rc, lam6[3:]) + cross(pc, fw)])
        sign = sub[:, k, 1].astype(float) - sub[:, k, 0].astype(float)  # (m,)
        delta_w += w[..., None] * sign
    # world-origin wrench -> each joint frame: f = R^T f_w, m = R^T (m_w - p x f_w)
    f_loc = rotate_back(R, delta_w[:3])
    m_loc = rotate_back(R, delta_w[3:] - cross(p, delta_w[:3]))
    return tree_wrenches + np.moveaxis(np.concatenate([f_loc, m_loc]), 0, 2)


def _subtree_masks(mech: ChainModel) -> NDArray[np.bool_]:
    """``(nj, n_closures, 2)``: is the closure's child / parent joint in subtree(j)."""
    cache = mech.chain_data.subtree_masks
    if cache is None:
        model = mech.model
        nj = model.njoints - 1
        cache = np.zeros((nj, len(mech.closures), 2), dtype=bool)
        for j in range(1, model.njoints):
            members = set(model.subtrees[j])
            for k, c in enumerate(mech.closures):
                cache[j - 1, k] = (c.child_joint in members, c.parent_joint in members)
        mech.chain_data.subtree_masks = cache
    return cache


def closure_forces(
    mech: ChainModel, data: pin.Data, lam: NDArray[np.float64]
) -> list[tuple[int, pin.Force, int, pin.Force]]:
    """Closure multipliers as joint-local forces on the child and parent joints.

    Needs forward kinematics in ``data``. Returns, per closure,
    ``(child_joint, force, parent_joint, force)``.
    """
    out = []
    for k, c in enumerate(mech.closures):
        o1 = data.oMi[c.parent_joint] * c.parent_placement
        o2 = data.oMi[c.child_joint] * c.child_placement
        w6 = np.zeros(6)
        w6[: c.rows] = lam[mech.closure_slices[k]]
        f_c1 = pin.Force(w6)
        # On the child: +lambda, moved from c1 to c2, then to the child joint.
        f_child = c.child_placement.act(o1.actInv(o2).actInv(f_c1))
        f_parent = -c.parent_placement.act(f_c1)
        out.append((c.child_joint, f_child, c.parent_joint, f_parent))
    return out
