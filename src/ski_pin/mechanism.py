"""A closed-chain mechanism: a Pinocchio tree, its loop closures, its actuators.

:class:`Mechanism` holds what describes the machine (``model``, the closure
frames, the actuated joints), built once, and a private ``pin.Data`` scratch
for its own queries. It offers the generic, numeric routes that work for any
machine described by a URDF and a closure sidecar: the closure residual and
Jacobian, and Newton closure of the loops with the actuators held.

Closure convention
------------------
Each closure is a 6D weld between a *parent* frame c1 (on the tree side that
carries the load, e.g. the platform) and a *child* frame c2 (the end of a cut
chain). Its residual is ``log6(c1Mc2)`` (zero when closed). Its velocity
Jacobian ``J`` gives the twist of c2 relative to c1, expressed in c1::

    J v = c1Xc2 (J_c2 v) - J_c1 v        (LOCAL frame Jacobians)

so that in ``M a + h = S u + J^T lambda`` the multiplier ``lambda`` is the
wrench that the parent side exerts on the child side, at c1, in c1 axes.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ski_pin.dynamics import (
    FULL,
    ActuatorInput,
    InverseDynamicsResult,
    SimulationResult,
    Terms,
    held_load,
    inverse_dynamics,
    simulate,
)
from ski_pin.exceptions import (
    ClosureFileError,
    ConvergenceError,
    SingularConfigurationError,
)
from ski_pin.kinematics import (
    BodyKinematics,
    KinematicState,
    body_kinematics,
    plate_spatial_targets,
    solve_state,
)
from ski_pin.trajectory import Load, Trajectory, as_trajectory
from ski_pin.urdf import SIDECAR_FORMAT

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


class Mechanism:
    """A Pinocchio tree closed by 6D welds, with named actuators.

    Parameters
    ----------
    urdf_text
        URDF XML of the spanning tree.
    sidecar
        Parsed closure sidecar (see :mod:`ski_pin.urdf`).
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
        self._check_sidecar(sidecar)
        self.closures: tuple[Closure, ...] = tuple(
            self._closure(c) for c in sidecar["closures"]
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

    # ------------------------------------------------------------ construction
    @classmethod
    def from_files(
        cls,
        urdf_path: str | Path,
        sidecar_path: str | Path | None = None,
        gravity: float = 9.81,
    ) -> "Mechanism":
        """Load a mechanism from a URDF and its ``.closures.json`` sidecar."""
        urdf_path = Path(urdf_path)
        if sidecar_path is None:
            sidecar_path = urdf_path.with_suffix(".closures.json")
        sidecar_path = Path(sidecar_path)
        try:
            sidecar = json.loads(sidecar_path.read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise ClosureFileError(f"{sidecar_path}: cannot be read: {exc}") from exc
        return cls(urdf_path.read_text(), sidecar, gravity, source=str(urdf_path))

    def _check_sidecar(self, sidecar: Mapping[str, Any]) -> None:
        if sidecar.get("format") != SIDECAR_FORMAT:
            raise ClosureFileError(
                f"{self.source}: sidecar format {sidecar.get('format')!r}, "
                f"expected {SIDECAR_FORMAT!r}"
            )
        for key in ("closures", "actuated_joints"):
            if key not in sidecar:
                raise ClosureFileError(f"{self.source}: sidecar has no {key!r}")

    def _closure(self, entry: Mapping[str, Any]) -> Closure:
        if entry.get("type") not in ("weld_6d", "point_3d"):
            raise ClosureFileError(
                f"{self.source}: closure {entry.get('name')!r} has type "
                f"{entry.get('type')!r}; expected 'weld_6d' or 'point_3d'"
            )
        f1, f2 = (self.frame(entry["parent_frame"]), self.frame(entry["child_frame"]))
        return Closure(
            entry["name"],
            entry["parent_frame"],
            entry["child_frame"],
            f1.parentJoint,
            f2.parentJoint,
            f1.placement.copy(),
            f2.placement.copy(),
            self.frame_id(entry["parent_frame"]),
            self.frame_id(entry["child_frame"]),
            entry["type"],
        )

    # ------------------------------------------------------------------ naming
    def frame(self, name: str) -> pin.Frame:
        """The model frame called ``name``."""
        if not self.model.existFrame(name):
            raise KeyError(f"{self.source}: no frame {name!r}")
        return self.model.frames[self.model.getFrameId(name)]

    def frame_id(self, name: str) -> int:
        """Id of the frame called ``name``."""
        self.frame(name)
        return int(self.model.getFrameId(name))

    def joint_id(self, name: str) -> int:
        """Id of the joint called ``name``."""
        if not self.model.existJointName(name):
            raise KeyError(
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

    def close_loops(
        self,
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
        model = self.model
        q = np.array(q_guess, dtype=float).copy()
        if q.shape != (model.nq,) or not np.all(np.isfinite(q)):
            raise ValueError(f"q_guess must be a finite array of shape ({model.nq},)")
        if actuators is not None:
            act = np.asarray(actuators, dtype=float)
            if act.shape != (len(self.actuated_joints),) or not np.all(
                np.isfinite(act)
            ):
                raise ValueError(
                    f"actuators must be finite, shape ({len(self.actuated_joints)},)"
                )
            q[self.actuated_q] = act
        residual = np.inf
        worst_conditioning = np.inf
        for it in range(max_iter + 1):
            _, rel = self._closure_pass(q)
            r = self._residual(rel)
            residual = float(np.max(np.abs(r)))
            Jr = self._residual_jacobian(rel)[:, self.passive_v]
            if residual <= tol:
                self._check_singular(Jr, singular_tol, q)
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
            dv[self.passive_v] = dq_p
            q = pin.integrate(model, q, dv)
        if worst_conditioning < singular_tol:
            raise SingularConfigurationError(
                f"{self.source}: loop closure did not converge (residual "
                f"{residual:.2e}) and passed a singular configuration, "
                f"sigma_min/sigma_max = {worst_conditioning:.2e} < {singular_tol:.1e}"
            )
        raise ConvergenceError("loop closure", max_iter, residual, tol)

    def _check_singular(
        self, J_passive: NDArray[np.float64], tol: float, q: NDArray[np.float64]
    ) -> None:
        s = np.linalg.svd(J_passive, compute_uv=False)
        if s[-1] < tol * s[0]:
            raise SingularConfigurationError(
                f"{self.source}: singular configuration, passive closure Jacobian "
                f"has sigma_min/sigma_max = {s[-1] / s[0]:.2e} < {tol:.1e} "
                f"(q = {np.array2string(q, precision=4)})"
            )

    # ------------------------------------------------------ generic numeric IK
    @classmethod
    def from_urdf(
        cls,
        urdf: str | Path,
        closures: str | Path | Mapping[str, Any],
        actuated: Sequence[str] | None = None,
        end_effector: str | None = None,
        gravity: float = 9.81,
    ) -> "Mechanism":
        """Any closed-chain machine: a URDF tree plus a closure sidecar.

        Parameters
        ----------
        urdf
            URDF file or XML text.
        closures
            The sidecar (file or parsed mapping; format in the README).
        actuated
            Actuated joints, overriding the sidecar's.
        end_effector
            The frame whose pose is prescribed, overriding the sidecar's.
        gravity
            Along -z [m/s^2].
        """
        text = str(urdf)
        source = "<urdf text>"
        if not text.lstrip().startswith("<"):
            source = text
            text = Path(urdf).read_text()
        if not isinstance(closures, Mapping):
            try:
                closures = json.loads(Path(closures).read_text())
            except (OSError, json.JSONDecodeError) as exc:
                raise ClosureFileError(f"{closures}: cannot be read: {exc}") from exc
        sidecar = dict(closures)  # type: ignore[arg-type]
        if actuated is not None:
            sidecar["actuated_joints"] = list(actuated)
            sidecar["actuator_names"] = list(actuated)
        if end_effector is not None:
            sidecar["end_effector_frames"] = [end_effector]
        return cls(text, sidecar, gravity, source=source)

    @property
    def plate_frame(self) -> str:
        """The end-effector frame whose pose trajectories prescribe."""
        frame = self.__dict__.get("_plate_frame")
        if frame is not None:
            return frame
        if not self.end_effector_frames:
            raise ValueError(f"{self.source}: no end-effector frame in the sidecar")
        return self.end_effector_frames[0]

    @plate_frame.setter
    def plate_frame(self, name: str) -> None:
        self.__dict__["_plate_frame"] = name

    def plate_pose(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """End-effector pose ``(6,)`` of the tree configuration ``q``."""
        return pose_from_placement(self.frame_placement(q, self.plate_frame))

    def solve_pose(
        self,
        pose: ArrayLike,
        q_guess: NDArray[np.float64] | None = None,
        tol: float = 1e-12,
        max_iter: int = 50,
    ) -> NDArray[np.float64]:
        """Numeric inverse kinematics: the closed configuration with E at ``pose``.

        Newton (least squares) on the closure residuals stacked with
        ``log6(M_target^-1 M_E)``, over every joint.
        """
        model, data = self.model, self.data
        target = placement_from_pose(np.asarray(pose, dtype=float))
        q = self.neutral() if q_guess is None else np.array(q_guess, dtype=float)
        fid = self.frame_id(self.plate_frame)
        residual = np.inf
        for _ in range(max_iter + 1):
            _, rel = self._closure_pass(q)
            rows = [self._residual(rel)]
            blocks = [self._residual_jacobian(rel)]
            ME = pin.updateFramePlacement(model, data, fid)
            err = target.actInv(ME)
            rows.append(pin.log6(err).vector)
            blocks.append(
                pin.Jlog6(err) @ pin.getFrameJacobian(model, data, fid, LOCAL)
            )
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

    def closed_configuration(
        self, poses: ArrayLike, times=None, check_limits: bool = True
    ) -> NDArray[np.float64]:
        """Closed configurations of poses, by :meth:`solve_pose` with continuation.

        Each sample starts from the previous solution, the first from
        :attr:`q_guess` (set it to an assembled configuration near the first
        pose; default: the neutral configuration). Returns ``(nq,)`` for a
        pose, ``(N, nq)`` for a batch. ``check_limits`` checks the actuated
        joints against the model's position limits.
        """
        P = np.atleast_2d(np.asarray(poses, dtype=float))
        out = np.zeros((P.shape[0], self.model.nq))
        q = self.q_guess
        for i, pose in enumerate(P):
            q = self.solve_pose(pose, q)
            out[i] = q
        if check_limits:
            lo = self.model.lowerPositionLimit[self.actuated_q]
            hi = self.model.upperPositionLimit[self.actuated_q]
            act = out[:, self.actuated_q]
            bad = (act < lo) | (act > hi)
            if np.any(bad):
                from ski_pin.exceptions import StrokeLimitError

                i, k = np.argwhere(bad)[0]
                t = None if times is None else float(times[i])
                raise StrokeLimitError(
                    self.actuator_names[k],
                    int(i),
                    t,
                    float(act[i, k]),
                    float(lo[k]),
                    float(hi[k]),
                )
        return out[0] if np.ndim(poses) == 1 else out

    def inverse_kinematics(
        self, poses: ArrayLike, times=None, check_limits: bool = True
    ) -> NDArray[np.float64]:
        """Actuator coordinates of poses (numeric route; the Leg has a closed form)."""
        q = np.atleast_2d(self.closed_configuration(poses, times, check_limits))
        act = q[:, self.actuated_q]
        return act[0] if np.ndim(poses) == 1 else act

    def forward_kinematics(
        self, actuators: ArrayLike, q_guess: ArrayLike | None = None
    ) -> NDArray[np.float64]:
        """End-effector pose for actuator coordinates, by Newton on the closures.

        Starts from ``q_guess`` (default :attr:`q_guess`, else neutral): the
        assembly mode found is the one nearest the guess.
        """
        guess = q_guess if q_guess is not None else self.q_guess
        q0 = self.neutral() if guess is None else np.asarray(guess, dtype=float)
        q = self.close_loops(q0, np.asarray(actuators, dtype=float))
        return self.plate_pose(q)

    def actuated_state(
        self,
        actuators: ArrayLike,
        rates: ArrayLike,
        accels: ArrayLike,
        q_guess: ArrayLike | None = None,
        time=None,
    ) -> KinematicState:
        """Closed-loop q, v, a from actuator trajectories ``(N, n_act)``."""
        from ski_pin.kinematics import actuated_state

        guess = self.q_guess if q_guess is None else np.asarray(q_guess, dtype=float)
        if guess is None:
            guess = self.neutral()
        return actuated_state(
            self,
            np.asarray(actuators, dtype=float),
            np.asarray(rates, dtype=float),
            np.asarray(accels, dtype=float),
            guess,
            time,
        )

    def state_inverse_dynamics(
        self, state: KinematicState, terms: Terms = FULL
    ) -> InverseDynamicsResult:
        """Inverse dynamics at a given kinematic state (no external load)."""
        frame = self.end_effector_frames[0] if self.end_effector_frames else "universe"
        return inverse_dynamics(
            self, state, frame, np.zeros((state.q.shape[0], 6)), None, terms
        )

    def joint_inverse_dynamics(
        self, q: ArrayLike, v: ArrayLike, a: ArrayLike, terms: Terms = FULL
    ) -> InverseDynamicsResult:
        """Inverse dynamics from joint trajectories ``(N, nv)`` (no pose needed).

        For trees (no closures) with every joint actuated this is RNEA.
        """
        Q, V, A = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (q, v, a))
        n = Q.shape[0]
        nc = self.n_closure_rows
        J = np.array([self.closure_jacobian(qi) for qi in Q]).reshape(
            n, nc, self.model.nv
        )
        err = np.zeros(n)
        state = KinematicState(
            Q,
            V,
            A,
            Q[:, self.actuated_q],
            V[:, self.actuated_v],
            A[:, self.actuated_v],
            err,
            err,
            err,
            None,
            J,
            None,
        )
        return inverse_dynamics(
            self,
            state,
            self.end_effector_frames[0] if self.end_effector_frames else "universe",
            np.zeros((n, 6)),
            None,
            terms,
        )

    # ------------------------------------------------------------ kinematics
    def kinematic_state(
        self,
        pose: ArrayLike | Trajectory,
        twist: ArrayLike | None = None,
        accel: ArrayLike | None = None,
    ) -> KinematicState:
        """Joint positions, velocities and accelerations of the whole tree.

        Parameters
        ----------
        pose
            ``(6,)`` or ``(N, 6)`` ski-plate pose, or a :class:`Trajectory`
            (then ``twist`` and ``accel`` come from it).
        twist, accel
            First and second time derivatives of the pose vector
            [m/s, rad/s; m/s^2, rad/s^2]; zero if omitted.

        Returns
        -------
        KinematicState with ``J v = 0`` and ``J a + Jdot v = 0``.
        """
        traj = self._as_trajectory(pose, twist, accel)
        times = traj.time if isinstance(pose, Trajectory) else None
        q = np.atleast_2d(self.closed_configuration(traj.pose, times))
        vel, acc = plate_spatial_targets(traj.pose, traj.twist, traj.accel)
        return solve_state(self, q, self.plate_frame, vel, acc, times)

    def body_kinematics(
        self,
        pose: ArrayLike | Trajectory | KinematicState,
        twist: ArrayLike | None = None,
        accel: ArrayLike | None = None,
    ) -> dict[str, BodyKinematics]:
        """World-frame CoM velocity and acceleration of every body, by name.

        Accepts the same inputs as :meth:`kinematic_state`, or its result.
        """
        state = (
            pose
            if isinstance(pose, KinematicState)
            else self.kinematic_state(pose, twist, accel)
        )
        return body_kinematics(self, state)

    # -------------------------------------------------------------- dynamics
    def inverse_dynamics(
        self,
        trajectory: Trajectory | ArrayLike,
        twist: ArrayLike | None = None,
        accel: ArrayLike | None = None,
        load: Load | None = None,
        terms: Terms = FULL,
        reaction_split: str = "min_norm",
        geometric_correction: bool = False,
    ) -> InverseDynamicsResult:
        """Actuator forces and every joint's reaction wrench.

        Parameters
        ----------
        trajectory
            A :class:`Trajectory`, or a pose ``(6,)``/``(N, 6)`` with
            ``twist`` and ``accel`` (zero if omitted).
        load
            External load on the ski plate (frame E), or ``None``.
        terms
            Terms of the model to keep (see :class:`ski_pin.dynamics.Terms`).
        reaction_split
            ``"min_norm"`` (rigid model: minimum-norm closure multipliers) or
            ``"compliant"`` (the compatible split of the elastic bars, with
            member forces, deformations and the plate deflection; see
            :mod:`ski_pin.compliance`).
        geometric_correction
            With ``"compliant"``: re-solve at the deflected plate pose until
            the forces change by less than 1e-9 (the seed's Fig. 10).

        Returns
        -------
        InverseDynamicsResult with ``actuator_forces (N, 6)`` [N, N m] and
        ``reactions`` by joint name.
        """
        if reaction_split == "compliant" and not hasattr(self, "params"):
            raise NotImplementedError(
                "the compliant split needs the members' sections; only the ski "
                "Leg defines them so far"
            )
        if reaction_split not in ("min_norm", "compliant"):
            raise ValueError(
                f"unknown reaction_split {reaction_split!r}; expected "
                "'min_norm' or 'compliant'"
            )
        if geometric_correction and reaction_split != "compliant":
            raise ValueError("geometric_correction needs reaction_split='compliant'")
        traj = self._as_trajectory(trajectory, twist, accel)
        state = self.kinematic_state(
            trajectory if isinstance(trajectory, Trajectory) else traj
        )
        rigid = inverse_dynamics(self, state, self.plate_frame, traj.pose, load, terms)
        if reaction_split == "min_norm":
            return rigid
        from ski_pin.compliance import compliant_inverse_dynamics, geometric_iteration

        comp = compliant_inverse_dynamics(
            self, state, traj.pose, load, terms, rigid=rigid
        )
        if geometric_correction:
            return geometric_iteration(self, traj, load, terms, comp)
        return comp

    def simulate(
        self,
        trajectory: Trajectory,
        actuator_input: ActuatorInput | NDArray[np.float64] | None = None,
        load: Load | None = None,
        **options,
    ) -> SimulationResult:
        """Forward-simulate from the trajectory's first state.

        Parameters
        ----------
        trajectory
            Gives the initial state and the step: its samples must be evenly
            spaced; the simulation runs over its whole duration.
        actuator_input
            ``(N, 6)`` force schedule, a callable ``u(t, q, v)``, or ``None``
            for the trajectory's own inverse-dynamics forces (open loop).
        load
            Load on the plate, sampled at the trajectory's times (held within
            a step).
        **options
            Passed to :func:`ski_pin.dynamics.simulate` (Baumgarte gains,
            ``mu``, ``integrator``, ``progress``).
        """
        dt = np.diff(trajectory.time)
        if not np.allclose(dt, dt[0], rtol=1e-9, atol=0):
            raise ValueError("simulate needs evenly spaced trajectory samples")
        state0 = self.kinematic_state(
            trajectory.pose[0], trajectory.twist[0], trajectory.accel[0]
        )
        if actuator_input is None:
            actuator_input = self.inverse_dynamics(
                trajectory, load=load
            ).actuator_forces
        load_fn = None if load is None else held_load(load, trajectory)
        return simulate(
            self,
            state0.q[0],
            state0.v[0],
            actuator_input,
            float(dt[0]),
            len(trajectory) - 1,
            plate_frame=self.plate_frame,
            load_fn=load_fn,
            t0=float(trajectory.time[0]),
            **options,
        )

    @staticmethod
    def _as_trajectory(pose, twist, accel) -> Trajectory:
        if isinstance(pose, Trajectory):
            if twist is not None or accel is not None:
                raise ValueError("pass either a Trajectory or pose/twist/accel arrays")
            return pose
        return as_trajectory(pose, twist, accel)

    # ------------------------------------------------------------ placements
    def frame_placement(self, q: NDArray[np.float64], frame: str) -> pin.SE3:
        """World placement of ``frame`` at configuration ``q``."""
        pin.forwardKinematics(self.model, self.data, q)
        fid = self.frame_id(frame)
        return pin.updateFramePlacement(self.model, self.data, fid).copy()

    def neutral(self) -> NDArray[np.float64]:
        """Pinocchio's neutral configuration (all coordinates zero here)."""
        return pin.neutral(self.model)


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
