"""A closed chain: a Pinocchio tree, its loop closures, actuators and members.

:class:`ChainModel` holds what describes the machine (``model``, the closure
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

import copy
import json
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ski_pin.engine.closures import LOCAL, WORLD_ALIGNED, ClosureEquations
from ski_pin.engine.data import ChainData
from ski_pin.engine.description import (
    CLOSURE_KINDS,
    MemberSpec,
    check_members,
    check_sidecar,
)
from ski_pin.exceptions import (
    ClosureFileError,
    InputError,
    StrokeLimitError,
    UnknownNameError,
)

__all__ = [
    "ChainModel",
    "Closure",
    "LOCAL",
    "ParallelModule",
    "WORLD_ALIGNED",
    "check_strokes",
    "placement_from_pose",
    "pose_from_placement",
]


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


class _BuiltOnce(type):
    """Freezes an instance once its (outermost) constructor has returned."""

    def __call__(cls, *args: Any, **kwargs: Any) -> Any:
        obj = super().__call__(*args, **kwargs)
        object.__setattr__(obj, "_frozen", True)
        return obj


class ChainModel(ClosureEquations, metaclass=_BuiltOnce):
    """A Pinocchio tree closed by welds or point closures, with named actuators.

    The description never changes after construction (a machine subclass
    finishes its own constructor first): setting an attribute afterwards
    raises :class:`~ski_pin.exceptions.InputError`, and :meth:`replace` makes
    a new chain with another end-effector frame, starting guess or backend.
    Every cache lives in the chain's data (:attr:`chain_data`, a
    :class:`~ski_pin.engine.data.ChainData`); :meth:`create_data` makes more,
    one per thread.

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
    backend
        ``"compiled"``, ``"reference"`` or ``None`` (the default backend) for
        the chain's data.
    """

    def __setattr__(self, name: str, value: Any) -> None:
        if getattr(self, "_frozen", False):
            key = name.lstrip("_")
            how = (
                f"make a new one with .replace({key}=...)"
                if key in ("end_effector_frame", "q_guess", "backend")
                else "build a new one"
            )
            raise InputError(
                f"{self.source}: a chain's description does not change after it "
                f"is built (setting {name!r}); {how}"
            )
        object.__setattr__(self, name, value)

    def __init__(
        self,
        urdf_text: str,
        sidecar: Mapping[str, Any],
        gravity: float = 9.81,
        source: str = "<urdf>",
        backend: str | None = None,
    ) -> None:
        self.source = source
        #: The URDF text of the spanning tree (for converters such as MuJoCo's).
        self.urdf_text = urdf_text
        self.model: pin.Model = pin.buildModelFromXML(urdf_text)
        self.model.gravity = pin.Motion(np.array([0.0, 0.0, -gravity]), np.zeros(3))
        check_sidecar(sidecar, source)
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
            joint = self.model.joints[self.joint_id(j)]
            if joint.nv != 1:
                raise ClosureFileError(
                    f"{self.source}: actuated joint {j!r} is a {joint.shortname()} "
                    f"with {joint.nv} velocities; an actuator drives a joint of "
                    "one (revolute or prismatic)"
                )
        self.passive_joints: tuple[str, ...] = tuple(
            n for n in list(self.model.names)[1:] if n not in self.actuated_joints
        )
        self.end_effector_frames: tuple[str, ...] = tuple(
            sidecar.get("end_effector_frames", ())
        )
        for name in self.end_effector_frames:
            self.frame_id(name)
        #: The end-effector frame poses prescribe (the sidecar's first).
        self._end_effector_frame: str | None = (
            self.end_effector_frames[0] if self.end_effector_frames else None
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
        check_members(self.model, self.members, self.source)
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
        self.actuated_v = np.array(
            [self.v_index(j) for j in self.actuated_joints], dtype=np.intp
        )
        self.actuated_q = np.array(
            [self.q_index(j) for j in self.actuated_joints], dtype=np.intp
        )
        # Every coordinate of the passive joints (a floating or spherical
        # joint has several).
        self.passive_v = np.setdiff1d(np.arange(self.model.nv), self.actuated_v)
        self.passive_q = np.setdiff1d(np.arange(self.model.nq), self.actuated_q)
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
        #: A URDF ``<limit>`` without ``lower``/``upper`` reads as [0, 0] (the
        #: format's default); such an empty range counts as no bound.
        lower = self.model.lowerPositionLimit[self.actuated_q].copy()
        upper = self.model.upperPositionLimit[self.actuated_q].copy()
        unset = lower >= upper
        lower[unset], upper[unset] = -np.inf, np.inf
        self.actuator_lower, self.actuator_upper = lower, upper
        self.joint_names: tuple[str, ...] = tuple(list(self.model.names)[1:])
        for array in (
            self.actuated_v, self.actuated_q, self.passive_v, self.passive_q,
            self.selection, self.actuator_lower, self.actuator_upper,
        ):  # fmt: skip
            array.flags.writeable = False
        self._chain_data = ChainData(self, backend)

    # ------------------------------------------------------------ model/data
    def create_data(self, backend: str | None = None) -> ChainData:
        """New data for this chain (one per thread), on ``backend``."""
        return ChainData(self, backend)

    @property
    def chain_data(self) -> ChainData:
        """The data the chain's own queries use (its caches and workspaces)."""
        return self._chain_data

    @property
    def data(self) -> pin.Data:
        """Pinocchio's ``Data`` of :attr:`chain_data` (the queries' scratch)."""
        return self._chain_data.pin

    @property
    def backend(self) -> str:
        """``"compiled"`` or ``"reference"``: where this chain's queries run."""
        return self._chain_data.backend

    def replace(
        self,
        end_effector_frame: str | None = None,
        q_guess: ArrayLike | None = None,
        backend: str | None = None,
    ) -> "ChainModel":
        """A new chain with the same description but for what is named.

        ``end_effector_frame``: the frame poses prescribe (an unknown one is
        named now); ``q_guess``: the starting configuration of the numeric
        IK ``(nq,)``; ``backend``: of the new chain's data (default: this
        chain's). The new chain shares the immutable description and gets
        fresh data, so nothing computed for this one carries over.
        """
        new = copy.copy(self)
        if end_effector_frame is not None:
            self.frame_id(end_effector_frame)
            object.__setattr__(new, "_end_effector_frame", end_effector_frame)
        if q_guess is not None:
            q = np.array(q_guess, dtype=float)
            if q.shape != (self.model.nq,):
                raise InputError(
                    f"{self.source}: q_guess has shape {q.shape}, expected "
                    f"({self.model.nq},)"
                )
            q.flags.writeable = False
            object.__setattr__(new, "q_guess", q)
        data = ChainData(new, backend or self.backend)
        object.__setattr__(new, "_chain_data", data)
        return new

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

    @property
    def end_effector_frame(self) -> str:
        """The end-effector frame whose pose trajectories prescribe.

        The sidecar's first end-effector frame, or the one given to
        :meth:`replace`.
        """
        if self._end_effector_frame is None:
            raise InputError(f"{self.source}: no end-effector frame in the sidecar")
        return self._end_effector_frame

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
def _closure(chain: ChainModel, entry: Mapping[str, Any]) -> Closure:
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
