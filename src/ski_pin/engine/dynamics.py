"""Rigid closed-chain dynamics: actuator forces, joint reactions, simulation.

Inverse dynamics
----------------
Pinocchio's RNEA on the spanning tree gives ``tau = M a + h - J_E^T w`` (w
the end-effector load). The closed chain satisfies ``tau = S u + J^T lambda`` with
``J`` the closure Jacobian (see :mod:`ski_pin.engine.model`), so ``[S, J^T]
[u; lambda] = tau``. The actuator forces ``u`` are unique; ``lambda`` is not
(3 redundant closure rows per leg) and the minimum-norm one is returned,
labelled ``reaction_split = "min_norm"``.

Reactions
---------
A second RNEA with the closure wrenches applied as external forces gives,
in ``data.f[i]``, the wrench that the parent body exerts on the child body
through joint i, at the joint frame. For an actuated joint its component
along the joint axis is the actuator force.

Term ablation
-------------
:class:`Terms` switches terms off in the same computation: velocity products
(Coriolis, gyroscopic), the rotational inertia of the end-effector subsystem
(the bodies the mechanism's description names), or all inertia
(quasi-static).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ski_pin.engine.actuation import solve_actuation
from ski_pin.engine.batch import (
    TreeSamples,
    chunks,
    cross,
    rotate,
    tree_batch,
    use_batch,
)
from ski_pin.engine.kinematics import KinematicState
from ski_pin.engine.model import ChainModel
from ski_pin.engine.reactions import JointReaction, reactions_from
from ski_pin.engine.trajectory import Load
from ski_pin.exceptions import UnderactuatedError, UnknownNameError

__all__ = [
    "BALANCE_TOL",
    "FULL",
    "InverseDynamicsResult",
    "Terms",
    "check_balance",
    "inverse_dynamics",
    "end_effector_load",
    "variant",
]


@dataclass(frozen=True)
class Terms:
    """Which terms of the exact model to keep (all True = the full model).

    Attributes
    ----------
    velocity_products
        Coriolis, centrifugal and gyroscopic terms (v-dependent part of h).
    end_effector_rotational_inertia
        ``I w_dot + w x I w`` of the end-effector bodies (their mass stays).
    inertia
        All inertial terms; False is the quasi-static model (gravity + load).
    """

    velocity_products: bool = True
    end_effector_rotational_inertia: bool = True
    inertia: bool = True

    def dynamic_rates(
        self, v: NDArray[np.float64], a: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The velocities and accelerations the kept terms see.

        Without velocity products (or without inertia) the velocities are
        zero; without inertia the accelerations are zero too.
        """
        v_dyn = v if (self.velocity_products and self.inertia) else np.zeros_like(v)
        a_dyn = a if self.inertia else np.zeros_like(a)
        return v_dyn, a_dyn

    @property
    def label(self) -> str:
        """Short name of the variant."""
        if not self.inertia:
            return "quasi_static"
        off = []
        if not self.velocity_products:
            off.append("no_velocity_products")
        if not self.end_effector_rotational_inertia:
            off.append("no_end_effector_rotation")
        return "+".join(off) or "full"


FULL = Terms()


@dataclass(frozen=True)
class InverseDynamicsResult:
    """Actuator forces and reactions along a trajectory.

    Attributes
    ----------
    actuator_forces
        ``(N, n_act)`` in actuator order [N for prismatic, N m for revolute
        actuators].
    actuator_names
        Column names of ``actuator_forces``.
    reactions
        Joint or closure name -> :class:`JointReaction`.
    multipliers
        ``(N, 6 n_closures)`` closure multipliers lambda (wrench on the child
        side, c1 axes, [force; moment] per weld).
    reaction_split
        How the redundant reactions were split: ``"min_norm"`` (rigid model).
    equation_residual
        ``(N,)`` ``||[S, J^T] x - tau||`` [N, N m].
    closure_velocity_error, closure_acceleration_error
        ``(N,)`` from the kinematic state.
    time
        ``(N,)`` [s] or ``None``.
    terms
        The :class:`Terms` used.
    state
        The kinematic state the forces were computed at.
    members
        With the compliant split: member name -> internal-force diagrams and
        end deformations (:class:`ski_pin.engine.compliance.MemberResult`).
    end_effector_deflection
        With the compliant split: ``(N, 6)`` small end-effector displacement,
        translation [m] then rotation [rad], world axes.
    split_coefficients
        With the compliant split: ``(N, k)`` move along the null space of
        ``J^T`` from the minimum-norm multipliers, as coefficients on an
        orthonormal basis of it. The basis is each route's own (it is fixed
        only up to a rotation), so the coefficients' norm is comparable
        across routes and the move itself is ``multipliers`` minus the
        minimum-norm ones.
    geometric_iterations
        With ``geometric_correction``: iterations of the fixed point.
    force_correction
        With ``geometric_correction``: ``(6,)`` peak-normalised change of the
        actuator forces from the rigid ones.
    tree_wrenches, joint_placements
        RNEA's joint wrenches without the closures ``(N, nj, 6)`` and the
        joints' world placements ``(N, nj, 4, 4)``, from which
        :func:`reactions_from` rebuilds the reactions for any split.
    newton_euler_residual
        Batch route only: ``(N,)`` max-abs difference between Pinocchio's RNEA
        torques and the joint-axis components of the Newton-Euler joint
        wrenches the reactions come from [N, N m] (a self-check).
    """

    actuator_forces: NDArray[np.float64]
    actuator_names: tuple[str, ...]
    reactions: Mapping[str, JointReaction]
    multipliers: NDArray[np.float64]
    reaction_split: str
    equation_residual: NDArray[np.float64]
    closure_velocity_error: NDArray[np.float64]
    closure_acceleration_error: NDArray[np.float64]
    time: NDArray[np.float64] | None
    terms: Terms
    state: KinematicState = field(repr=False)
    members: Mapping[str, Any] | None = field(default=None, repr=False)
    end_effector_deflection: NDArray[np.float64] | None = None
    split_coefficients: NDArray[np.float64] | None = field(default=None, repr=False)
    geometric_iterations: int | None = None
    force_correction: NDArray[np.float64] | None = None
    tree_wrenches: NDArray[np.float64] | None = field(default=None, repr=False)
    joint_placements: NDArray[np.float64] | None = field(default=None, repr=False)
    newton_euler_residual: NDArray[np.float64] | None = None
    #: Unit of each column of ``actuator_forces`` (``"N"`` or ``"N*m"``).
    actuator_units: tuple[str, ...] = ()

    def table(
        self, prefix: str = "", reactions: bool = False
    ) -> tuple[list[str], NDArray[np.float64]]:
        """Columns (with units) and ``(N, k)`` values, time excluded.

        The actuator forces; with ``reactions`` every joint's and closure's
        wrench in joint and world axes; with the compliant split the end-effector
        deflection and each member's axial force at its stations.
        """
        units = self.actuator_units or ("",) * len(self.actuator_names)
        columns = [f"{prefix}{n}[{u}]" for n, u in zip(self.actuator_names, units)]
        blocks = [self.actuator_forces]
        comps = ("Fx[N]", "Fy[N]", "Fz[N]", "Mx[N*m]", "My[N*m]", "Mz[N*m]")
        if reactions:
            for name, r in self.reactions.items():
                for frame, w in (("joint", r.joint), ("world", r.world)):
                    blocks.append(w)
                    columns += [
                        f"{prefix}{name}_{c.split('[')[0]}_{frame}[{c.split('[')[1]}"
                        for c in comps
                    ]
        if self.end_effector_deflection is not None:
            blocks.append(self.end_effector_deflection)
            columns += [
                f"{prefix}end_effector_deflection_{c}"
                for c in ("x[m]", "y[m]", "z[m]", "rx[rad]", "ry[rad]", "rz[rad]")
            ]
            for mname, mres in (self.members or {}).items():
                blocks.append(mres.axial_force)
                columns += [
                    f"{prefix}{mname}_N_station{k}[N]"
                    for k in range(mres.axial_force.shape[1])
                ]
        return columns, np.hstack(blocks)

    def reaction(self, name: str) -> JointReaction:
        """The reaction of joint (or closure) ``name``."""
        try:
            return self.reactions[name]
        except KeyError:
            raise UnknownNameError(
                f"no joint or closure {name!r}; known: {sorted(self.reactions)}"
            ) from None

    @property
    def max_residual(self) -> float:
        """Largest equation or closure residual over all samples."""
        return float(
            max(
                self.equation_residual.max(),
                self.closure_velocity_error.max(),
                self.closure_acceleration_error.max(),
            )
        )


class _Variant:
    """A model (possibly with some rotational inertias zeroed) and its data."""

    def __init__(self, mech: ChainModel, terms: Terms) -> None:
        self.model = mech.model
        if not terms.end_effector_rotational_inertia:
            self.model = mech.model.copy()
            for body in mech.end_effector_bodies:
                j = mech.frame(body).parentJoint
                I = self.model.inertias[j]
                self.model.inertias[j] = pin.Inertia(I.mass, I.lever, np.zeros((3, 3)))
        self.data = self.model.createData()


def variant(mech: ChainModel, terms: Terms) -> _Variant:
    """The model of ``mech`` with ``terms``' inertias, and its data (kept)."""
    cache = mech.chain_data.variants
    if terms not in cache:
        cache[terms] = _Variant(mech, terms)
    return cache[terms]


def end_effector_load(
    mech: ChainModel,
    end_effector_frame: str,
    poses: NDArray[np.float64],
    load: Load | None,
) -> NDArray[np.float64] | None:
    """The end-effector load ``(N, 6)`` in the end-effector joint's local frame."""
    if load is None:
        return None
    from scipy.spatial.transform import Rotation

    n = poses.shape[0]
    f, m = load.samples(n)
    Rt = Rotation.from_euler("XYZ", poses[:, 3:]).as_matrix().transpose(0, 2, 1)
    f_plate = np.hstack(
        [np.einsum("nij,nj->ni", Rt, f), np.einsum("nij,nj->ni", Rt, m)]
    )
    X = mech.frame(end_effector_frame).placement.toDualActionMatrix()
    return f_plate @ X.T


def inverse_dynamics(
    mech: ChainModel,
    state: KinematicState,
    end_effector_frame: str,
    end_effector_poses: NDArray[np.float64],
    load: Load | None = None,
    terms: Terms = FULL,
) -> InverseDynamicsResult:
    """Actuator forces and reactions of a closed chain along a kinematic state.

    Parameters
    ----------
    mech
        The mechanism.
    state
        Closed-loop q, v, a ``(N, ...)``.
    end_effector_frame
        Frame E where the load acts.
    end_effector_poses
        ``(N, 6)`` poses of E (used to rotate the load).
    load
        External load on E, or ``None``.
    terms
        Terms of the model to keep.
    """
    var = variant(mech, terms)
    n = state.q.shape[0]
    ee_joint = mech.frame(end_effector_frame).parentJoint
    f_load = end_effector_load(mech, end_effector_frame, end_effector_poses, load)
    v_dyn, a_dyn = terms.dynamic_rates(state.v, state.a)
    # One algorithm, batch over samples; the tree's quantities come from the
    # vectorised tree (chunk by chunk) or from Pinocchio sample by sample
    # (few samples, or joints the vectorised tree does not cover).
    vectorised = use_batch(mech, n)
    tree_of = _vectorised_tree if vectorised else _pinocchio_tree
    us, lams, residuals, trees, splits = [], [], [], [], []
    for sl in chunks(n) if vectorised else [slice(0, n)]:
        part = state.take(sl)
        tree = tree_of(mech, var, part, v_dyn[sl], a_dyn[sl], ee_joint,
                       None if f_load is None else f_load[sl])  # fmt: skip
        J = part.closure_jacobians
        if J is None:
            J = np.array([mech.closure_jacobian(q) for q in part.q])
        u, lam, residual = solve_actuation(
            mech.selection, J, tree.tau, part.independent_rows, part.passive_inverse
        )
        us.append(u)
        lams.append(lam)
        residuals.append(residual)
        trees.append(tree)
        splits.append(reactions_from(mech, tree.f0, tree.placements, lam, tree.frames))
    joined = _join(trees)
    reactions = {
        name: JointReaction(
            name,
            np.concatenate([r[name].joint for r in splits]),
            np.concatenate([r[name].world for r in splits]),
        )
        for name in splits[0]
    }
    return _rigid_result(
        mech, state, terms, np.concatenate(us), np.concatenate(lams),
        np.concatenate(residuals), reactions, joined.f0, joined.placements,
        joined.rnea_check,
    )  # fmt: skip


@dataclass(frozen=True)
class _Tree:
    """What the tree gives the inverse dynamics of some samples.

    ``tau (N, nv)`` from RNEA with the load, ``f0 (N, nj, 6)`` the joint
    wrenches without the closures, ``placements (N, nj, 4, 4)``, the
    vectorised route's Newton-Euler check (else ``None``) and its joint
    frames for the reactions (else ``None``: the reactions read them from
    ``placements``).
    """

    tau: NDArray[np.float64]
    f0: NDArray[np.float64]
    placements: NDArray[np.float64]
    rnea_check: NDArray[np.float64] | None = None
    frames: Any = None


def _join(trees: list[_Tree]) -> _Tree:
    """The trees of consecutive chunks as one."""
    if len(trees) == 1:
        return trees[0]
    checks = [t.rnea_check for t in trees if t.rnea_check is not None]
    return _Tree(
        np.concatenate([t.tau for t in trees]),
        np.concatenate([t.f0 for t in trees]),
        np.concatenate([t.placements for t in trees]),
        np.concatenate(checks) if len(checks) == len(trees) else None,
    )


def _pinocchio_tree(mech, var, state, v_dyn, a_dyn, ee_joint, f_load) -> _Tree:
    """RNEA, joint wrenches and placements, sample by sample (any joint)."""
    model, data = var.model, var.data
    fext = pin.StdVec_Force()
    for _ in range(model.njoints):
        fext.append(pin.Force.Zero())
    n, nj = state.q.shape[0], model.njoints - 1
    tau = np.zeros((n, model.nv))
    f0, placements = np.zeros((n, nj, 6)), np.zeros((n, nj, 4, 4))
    for i in range(n):
        if f_load is not None:
            fext[ee_joint] = pin.Force(f_load[i])
        tau[i] = pin.rnea(model, data, state.q[i], v_dyn[i], a_dyn[i], fext)
        pin.updateGlobalPlacements(model, data)  # rnea fills liMi, not oMi
        f0[i] = [f.vector for f in data.f[1:]]
        placements[i] = [M.homogeneous for M in data.oMi[1:]]
    return _Tree(tau, f0, placements)


def _vectorised_tree(mech, var, state, v_dyn, a_dyn, ee_joint, f_load) -> _Tree:
    """The same from the vectorised tree.

    Pinocchio's RNEA of the chunk in one call, the joint wrenches from the
    subtree Newton-Euler sums (and their check against RNEA).
    """
    model = var.model
    batch = tree_batch(mech)
    tree = state.tree
    if tree is None or tree.jacobian_rate is None:
        tree = batch.with_rates(batch.samples(state.q), state.q, state.v)
    if not np.any(v_dyn):
        tree = TreeSamples(
            tree.jacobian, tree.rotation, tree.position, np.zeros_like(tree.jacobian)
        )
    external = None if f_load is None else {ee_joint: f_load}
    f0, world = batch.joint_wrenches(model, tree, v_dyn, a_dyn, external)
    tau = batch.rnea(model, state.q, v_dyn, a_dyn)
    if f_load is not None:
        # RNEA's -J^T fext: the load's world wrench on the end effector's supports.
        Rj = tree.rotation[..., ee_joint - 1]
        pj = tree.position[..., ee_joint - 1]
        fw = rotate(Rj, f_load[:, :3].T)
        w_load = np.concatenate([fw, rotate(Rj, f_load[:, 3:].T) + cross(pj, fw)])
        J_ee = tree.jacobian * batch.support[ee_joint - 1]
        tau -= np.sum(J_ee * w_load[..., None], axis=0)
    rnea_check = np.max(np.abs(batch.joint_torques(tree, world) - tau), axis=1)
    frames = (tree.rotation, tree.position)
    return _Tree(tau, f0, tree.placements(), rnea_check, frames)


def _rigid_result(
    mech: ChainModel,
    state: KinematicState,
    terms: Terms,
    u: NDArray[np.float64],
    lam: NDArray[np.float64],
    residual: NDArray[np.float64],
    reactions: dict[str, JointReaction],
    tree_wrenches: NDArray[np.float64],
    placements: NDArray[np.float64],
    rnea_check: NDArray[np.float64] | None,
) -> InverseDynamicsResult:
    """The rigid model's result (minimum-norm split) of either route."""
    return InverseDynamicsResult(
        u,
        mech.actuator_names,
        reactions,
        lam,
        "min_norm",
        residual,
        state.closure_velocity_error,
        state.closure_acceleration_error,
        state.time,
        terms,
        state,
        tree_wrenches=tree_wrenches,
        joint_placements=placements,
        newton_euler_residual=rnea_check,
        actuator_units=mech.actuator_units,
    )


#: An actuation equation balances when its residual is below this fraction
#: of the forces in it (1 N or 1 N m added): consistent systems leave round-off,
#: 1e-14 of the peak on the machines of the test suite.
BALANCE_TOL = 1e-8


def check_balance(mech, result: InverseDynamicsResult, terms: Terms) -> None:
    """Raise :class:`UnderactuatedError` where the forces do not balance the motion.

    The actuation equation ``[S, J^T] [u; lambda] = tau`` is solved in the
    least-squares sense; where its residual exceeds :data:`BALANCE_TOL` of
    the forces, the motion needs a generalised force that neither an actuator
    nor a closure gives (a passive freedom asked to follow a motion it does
    not follow by itself). The error names the joints that force acts on, from
    RNEA at the worst sample.
    """
    res = np.asarray(result.equation_residual, dtype=float)
    if res.size == 0:
        return
    scale = 1.0 + np.abs(result.actuator_forces).max(axis=1, initial=0.0)
    scale += np.abs(result.multipliers).max(axis=1, initial=0.0)
    bad = res > BALANCE_TOL * scale
    if not np.any(bad):
        return
    i = int(np.argmax(np.where(bad, res / scale, 0.0)))
    state = result.state
    model, data = mech.model, mech.model.createData()
    tau = pin.rnea(model, data, state.q[i], state.v[i], state.a[i])
    J = state.closure_jacobians[i] if state.closure_jacobians is not None else None
    given = mech.selection @ result.actuator_forces[i]
    if J is not None and J.size:
        given = given + J.T @ result.multipliers[i]
    unbalanced = tau - given
    names = []
    for k in np.argsort(-np.abs(unbalanced))[:3]:
        if abs(unbalanced[k]) > 0.1 * np.abs(unbalanced).max():
            names.append(_joint_of_velocity(model, int(k)))
    when = "" if result.time is None else f" (t = {float(result.time[i]):.6g} s)"
    raise UnderactuatedError(
        f"{mech.source}: the motion asks for {res[i]:.3g} N or N m at sample {i}"
        f"{when} along freedoms no actuator drives ({', '.join(names)}): the "
        "mechanism does not follow it by itself. Drive it by coordinates it "
        "can follow (state_from_actuators), or pass least_squares=True for the "
        "least-squares forces with equation_residual reported",
        tuple(names),
        res,
    )


def _joint_of_velocity(model: pin.Model, k: int) -> str:
    for j in range(1, model.njoints):
        joint = model.joints[j]
        if joint.idx_v <= k < joint.idx_v + joint.nv:
            return str(model.names[j])
    return f"v[{k}]"
