"""A closed chain: a Pinocchio tree, its loop closures, actuators and members.

:class:`ClosedChain` holds what describes the machine (``model``, the closure
frames, the actuated joints and their bounds, the end-effector frames and
bodies, the elastic members), built once from a URDF and its sidecar, and a
private ``pin.Data`` scratch for its own queries. It gives the closure
residual, Jacobian and drift; :mod:`ski_pin.engine.assembly` closes the
loops, and :class:`ski_pin.engine.mechanism.Mechanism` adds the queries.

Closure convention
------------------
Each closure is a 6D weld (or a 3D point) between a *parent* frame c1 (on the
tree side that carries the load, e.g. the platform) and a *child* frame c2
(the end of a cut chain). Its residual is ``log6(c1Mc2)`` (zero when
closed). Its velocity Jacobian ``J`` gives the twist of c2 relative to c1,
expressed in c1::

    J v = c1Xc2 (J_c2 v) - J_c1 v        (LOCAL frame Jacobians)

so that in ``M a + h = S u + J^T lambda`` the multiplier ``lambda`` is the
wrench that the parent side exerts on the child side, at c1, in c1 axes.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ski_pin.engine.description import CLOSURE_KINDS, SIDECAR_FORMAT, MemberSpec
from ski_pin.exceptions import (
    ClosureFileError,
    InputError,
    StrokeLimitError,
    UnknownNameError,
)

__all__ = [
    "ClosedChain",
    "Closure",
    "DERIVED_CACHES",
    "LOCAL",
    "ParallelModule",
    "WORLD_ALIGNED",
    "check_strokes",
    "placement_from_pose",
    "pose_from_placement",
]

LOCAL = pin.ReferenceFrame.LOCAL
WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@dataclass(frozen=True)
class Closure:
    """One 6D weld between ``parent_frame`` (c1) and ``child_frame`` (c2).

    Attributes
    ----------
    name
        Public name, e.g. ``closure_rear_u``.
    parent_frame, child_frame
        Frame names in the model.
    parent_joint, child_joint
        Joint ids the frames are attached to.
    parent_placement, child_placement
        Frame placements in their joints' frames.
    parent_frame_id, child_frame_id
        Frame ids in the model.
    """

    name: str
    parent_frame: str
    child_frame: str
    parent_joint: int
    child_joint: int
    parent_placement: pin.SE3
    child_placement: pin.SE3
    parent_frame_id: int
    child_frame_id: int
    kind: str = "weld_6d"

    @property
    def rows(self) -> int:
        """Constraint rows: 6 for a weld, 3 for a point."""
        return 6 if self.kind == "weld_6d" else 3


@dataclass(frozen=True)
class ParallelModule:
    """A parallel module of a machine, for its free-twist (mobility) analysis.

    Attributes
    ----------
    moving_frame, reference_frame
        The module's output frame and the frame it moves relative to.
    locked_joints
        Joints held fixed (the actuators outside the module).
    """

    moving_frame: str
    reference_frame: str
    locked_joints: tuple[str, ...]


class ClosedChain:
    """A Pinocchio tree closed by welds or point closures, with named actuators.

    Parameters
    ----------
    urdf_text
        URDF XML of the spanning tree.
    sidecar
        Parsed closure sidecar (format in ``docs/formats.md``).
    gravity
        Gravity along -z [m/s^2].
    source
        Where the description came from, for error messages.
    """

    def __init__(
        self,
        urdf_text: str,
        sidecar: Mapping[str, Any],
        gravity: float = 9.81,
        source: str = "<urdf>",
    ) -> None:
        self.source = source
        #: The URDF text of the spanning tree (for converters such as MuJoCo's).
        self.urdf_text = urdf_text
        self.model: pin.Model = pin.buildModelFromXML(urdf_text)
        self.model.gravity = pin.Motion(np.array([0.0, 0.0, -gravity]), np.zeros(3))
        self.data: pin.Data = self.model.createData()
        _check_sidecar(self, sidecar)
        #: The sidecar it was built from (a copy; variants are new chains).
        self.sidecar: dict[str, Any] = json.loads(json.dumps(sidecar))
        self.closures: tuple[Closure, ...] = tuple(
            _closure(self, c) for c in sidecar["closures"]
        )
        self.actuated_joints: tuple[str, ...] = tuple(sidecar["actuated_joints"])
        self.actuator_names: tuple[str, ...] = tuple(
            sidecar.get("actuator_names", sidecar["actuated_joints"])
        )
        for j in self.actuated_joints:
            self.joint_id(j)
        self.passive_joints: tuple[str, ...] = tuple(
            n for n in list(self.model.names)[1:] if n not in self.actuated_joints
        )
        self.end_effector_frames: tuple[str, ...] = tuple(
            sidecar.get("end_effector_frames", ())
        )
        #: Bodies of the end-effector subsystem (the term ablation's switch b).
        self.end_effector_bodies: tuple[str, ...] = tuple(
            sidecar.get("end_effector_bodies", ())
        )
        for body in self.end_effector_bodies:
            self.frame(body)
        #: Elastic members, for the compliant split of the reactions.
        self.members: tuple[MemberSpec, ...] = tuple(
            MemberSpec.from_json(m, self.source) for m in sidecar.get("members", ())
        )
        _check_members(self)
        #: The chain's name in error messages (the ski machine's ``"left leg"``).
        self.label: str | None = None
        #: Length that makes rotations commensurate with translations in the
        #: conditioning [m] (a machine sets its own: the ski leg's rod length).
        self.characteristic_length: float = 1.0
        #: The parallel module of the mobility analysis, if the machine has one.
        self.parallel_module: ParallelModule | None = None
        self.constraint_models: list[pin.RigidConstraintModel] = [
            pin.RigidConstraintModel(
                pin.ContactType.CONTACT_6D
                if c.rows == 6
                else pin.ContactType.CONTACT_3D,
                self.model,
                c.parent_joint,
                c.parent_placement,
                c.child_joint,
                c.child_placement,
                LOCAL,
            )
            for c in self.closures
        ]
        for cm, c in zip(self.constraint_models, self.closures):
            cm.name = c.name
        self.actuated_v = np.array([self.v_index(j) for j in self.actuated_joints])
        self.actuated_q = np.array([self.q_index(j) for j in self.actuated_joints])
        self.passive_v = np.array([self.v_index(j) for j in self.passive_joints])
        self.passive_q = np.array([self.q_index(j) for j in self.passive_joints])
        #: Starting configuration of the numeric inverse kinematics.
        self.q_guess: NDArray[np.float64] | None = None
        #: Selection matrix S (nv, n_actuators): tau = S u.
        self.selection = np.zeros((self.model.nv, len(self.actuated_joints)))
        self.selection[self.actuated_v, np.arange(len(self.actuated_joints))] = 1.0
        #: Unit of each actuator's force: ``"N"`` (prismatic) or ``"N*m"``.
        self.actuator_units: tuple[str, ...] = tuple(
            "N*m"
            if self.model.joints[self.joint_id(j)].shortname().startswith("JointModelR")
            else "N"
            for j in self.actuated_joints
        )
        #: Actuator bounds ``(n_act,)`` [m, rad]: the URDF limits of the joints.
        self.actuator_lower = self.model.lowerPositionLimit[self.actuated_q].copy()
        self.actuator_upper = self.model.upperPositionLimit[self.actuated_q].copy()

    # ------------------------------------------------------------------ naming
    def frame(self, name: str) -> pin.Frame:
        """The model frame called ``name``."""
        if not self.model.existFrame(name):
            raise UnknownNameError(f"{self.source}: no frame {name!r}")
        return self.model.frames[self.model.getFrameId(name)]

    def frame_id(self, name: str) -> int:
        """Id of the frame called ``name``."""
        self.frame(name)
        return int(self.model.getFrameId(name))

    def joint_id(self, name: str) -> int:
        """Id of the joint called ``name``."""
        if not self.model.existJointName(name):
            raise UnknownNameError(
                f"{self.source}: no joint {name!r}; joints are "
                f"{list(self.model.names)[1:]}"
            )
        return int(self.model.getJointId(name))

    def q_index(self, name: str) -> int:
        """Index of a 1-DOF joint's coordinate in ``q``."""
        return int(self.model.idx_qs[self.joint_id(name)])

    def v_index(self, name: str) -> int:
        """Index of a 1-DOF joint's velocity in ``v``."""
        return int(self.model.idx_vs[self.joint_id(name)])

    @property
    def joint_names(self) -> tuple[str, ...]:
        """All joint names, in model order (universe excluded)."""
        names = self.__dict__.get("_joint_names")
        if names is None:
            names = self.__dict__["_joint_names"] = tuple(list(self.model.names)[1:])
        return names

    @property
    def n_closure_rows(self) -> int:
        """Number of closure equations (6 per weld, 3 per point)."""
        return sum(c.rows for c in self.closures)

    @property
    def closure_slices(self) -> list[slice]:
        """Rows of each closure in the stacked residual, Jacobian and multipliers."""
        out, start = [], 0
        for c in self.closures:
            out.append(slice(start, start + c.rows))
            start += c.rows
        return out  # a fresh list: callers may keep or change it

    # ----------------------------------------------------------------- closure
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
        self._last_full_blocks = blocks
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
        for M, c, J6 in zip(rel, self.closures, self._last_full_blocks):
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

    @property
    def end_effector_frame(self) -> str:
        """The end-effector frame whose pose trajectories prescribe."""
        frame = self.__dict__.get("_plate_frame")
        if frame is not None:
            return frame
        if not self.end_effector_frames:
            raise InputError(f"{self.source}: no end-effector frame in the sidecar")
        return self.end_effector_frames[0]

    @end_effector_frame.setter
    def end_effector_frame(self, name: str) -> None:
        self.frame_id(name)  # an unknown frame is named now, not at first use
        self.__dict__["_plate_frame"] = name
        _drop_derived_caches(self)

    def end_effector_pose(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """End-effector pose ``(6,)`` of the tree configuration ``q``."""
        return pose_from_placement(self.frame_placement(q, self.end_effector_frame))

    # ------------------------------------------------------------ placements
    def frame_placement(self, q: NDArray[np.float64], frame: str) -> pin.SE3:
        """World placement of ``frame`` at configuration ``q``."""
        pin.forwardKinematics(self.model, self.data, q)
        fid = self.frame_id(frame)
        return pin.updateFramePlacement(self.model, self.data, fid).copy()

    def neutral(self) -> NDArray[np.float64]:
        """Pinocchio's neutral configuration (all coordinates zero here)."""
        return pin.neutral(self.model)

    # ------------------------------------------------------------ strokes
    def check_strokes(
        self,
        actuators: NDArray[np.float64],
        times: Sequence[float] | NDArray[np.float64] | None = None,
    ) -> None:
        """Raise :class:`StrokeLimitError` at the first sample leaving a stroke.

        ``actuators (N, n_act)`` [m, rad] in actuator order, checked against
        :attr:`actuator_lower` and :attr:`actuator_upper`; ``times`` [s] name
        the sample in the message.
        """
        check_strokes(
            actuators,
            self.actuator_lower,
            self.actuator_upper,
            self.actuator_names,
            times,
            self.label,
        )


# ------------------------------------------------------- reading the sidecar
#: The caches other modules keep on a chain; a change of end effector drops
#: them (the model/data split of the structure issue will retire them).
DERIVED_CACHES = (
    "_kernels",
    "_tree_batch",
    "_dynamics_variants",
    "_independent_rows",
    "_subtree_masks",
)


def _drop_derived_caches(chain: ClosedChain) -> None:
    """Forget what was computed for the old end effector.

    The compiled kernels hold its frame id; the next query rebuilds them.
    """
    for key in DERIVED_CACHES:
        chain.__dict__.pop(key, None)


def _check_sidecar(chain: ClosedChain, sidecar: Mapping[str, Any]) -> None:
    if sidecar.get("format") != SIDECAR_FORMAT:
        raise ClosureFileError(
            f"{chain.source}: sidecar format {sidecar.get('format')!r}, "
            f"expected {SIDECAR_FORMAT!r}"
        )
    for key in ("closures", "actuated_joints"):
        if key not in sidecar:
            raise ClosureFileError(f"{chain.source}: sidecar has no {key!r}")


def _closure(chain: ClosedChain, entry: Mapping[str, Any]) -> Closure:
    if entry.get("type") not in CLOSURE_KINDS:
        raise ClosureFileError(
            f"{chain.source}: closure {entry.get('name')!r} has type "
            f"{entry.get('type')!r}; expected one of {CLOSURE_KINDS}"
        )
    f1, f2 = (chain.frame(entry["parent_frame"]), chain.frame(entry["child_frame"]))
    return Closure(
        entry["name"],
        entry["parent_frame"],
        entry["child_frame"],
        f1.parentJoint,
        f2.parentJoint,
        f1.placement.copy(),
        f2.placement.copy(),
        chain.frame_id(entry["parent_frame"]),
        chain.frame_id(entry["child_frame"]),
        entry["type"],
    )


def _check_members(chain: ClosedChain) -> None:
    for m in chain.members:
        where = f"{chain.source}: member {m.name!r}"
        for key in ("joint", "known_joint", "free_length_joint"):
            name = m.joint if key == "joint" else getattr(m, key)
            if name is not None and not chain.model.existJointName(name):
                raise ClosureFileError(f"{where}: {key} {name!r} is not a joint")
        jid = chain.model.getJointId(m.joint)
        if m.known_end == "end":
            kid = chain.model.getJointId(m.loaded_by)
            if chain.model.parents[kid] != jid:
                raise ClosureFileError(
                    f"{where}: known_joint {m.loaded_by!r} must be a child "
                    f"joint of {m.joint!r} when known_end is 'end'"
                )
            xyz = chain.model.jointPlacements[kid].translation
            if abs(xyz[0]) > 1e-12 or abs(xyz[1]) > 1e-12:
                raise ClosureFileError(
                    f"{where}: known_joint {m.loaded_by!r} origin {xyz} is "
                    f"off the member's axis (z of {m.joint!r})"
                )
        elif m.loaded_by != m.joint:
            raise ClosureFileError(
                f"{where}: with known_end 'start' the known joint is the "
                f"member's own joint {m.joint!r}, got {m.loaded_by!r}"
            )
        if m.free_length_joint is not None:
            fid = chain.model.getJointId(m.free_length_joint)
            if chain.model.joints[fid].nq != 1:
                raise ClosureFileError(
                    f"{where}: free_length joint {m.free_length_joint!r} "
                    "must be a 1-DOF joint"
                )


def check_strokes(
    actuators: NDArray[np.float64],
    lower: NDArray[np.float64],
    upper: NDArray[np.float64],
    names: Sequence[str],
    times: Sequence[float] | NDArray[np.float64] | None = None,
    label: str | None = None,
) -> None:
    """Raise :class:`StrokeLimitError` at the first sample outside its bounds.

    ``actuators (N, n_act)``, bounds ``(n_act,)`` [m, rad]; the error names
    the actuator, the sample, its time (if ``times``) and the stroke.
    """
    A = np.atleast_2d(actuators)
    cols = A.T  # contiguous rows when the caller built actuator-major
    if np.all(cols.min(axis=1) >= lower) and np.all(cols.max(axis=1) <= upper):
        return
    bad = (A < lower) | (A > upper) | ~np.isfinite(A)
    i, k = np.argwhere(bad)[0]
    t = None if times is None else float(times[i])
    raise StrokeLimitError(
        names[k],
        int(i),
        t,
        float(A[i, k]),
        float(lower[k]),
        float(upper[k]),
        chain=label,
    )


def pose_from_placement(M: pin.SE3) -> NDArray[np.float64]:
    """Pose ``[x, y, z, alpha, beta, gamma]`` of a placement, R = Rx Ry Rz."""
    from scipy.spatial.transform import Rotation

    angles = Rotation.from_matrix(M.rotation).as_euler("XYZ")
    return np.concatenate([M.translation, angles])


def placement_from_pose(pose: Sequence[float] | NDArray[np.float64]) -> pin.SE3:
    """Placement of a pose ``[x, y, z, alpha, beta, gamma]``, R = Rx Ry Rz."""
    from scipy.spatial.transform import Rotation

    p = np.asarray(pose, dtype=float)
    R = Rotation.from_euler("XYZ", p[3:]).as_matrix()
    return pin.SE3(R, p[:3].copy())
