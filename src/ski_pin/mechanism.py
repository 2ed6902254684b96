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
from numpy.typing import NDArray

from ski_pin.exceptions import (
    ClosureFileError,
    ConvergenceError,
    SingularConfigurationError,
)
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
                pin.ContactType.CONTACT_6D,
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
        if entry.get("type") != "weld_6d":
            raise ClosureFileError(
                f"{self.source}: closure {entry.get('name')!r} has type "
                f"{entry.get('type')!r}; only 'weld_6d' is supported"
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
        return tuple(list(self.model.names)[1:])

    @property
    def n_closure_rows(self) -> int:
        """Number of closure equations (6 per weld)."""
        return 6 * len(self.closures)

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
        return (np.vstack(blocks) if jacobian else None), rel

    def closure_residual(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """Stacked ``log6(c1Mc2)`` of every weld ``(6 n_closures,)`` [m, rad]."""
        return np.concatenate(
            [pin.log6(M).vector for M in self._closure_pass(q, False)[1]]
        )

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
            out.append((c1Mc2.act(term) - a1).vector)
        return np.concatenate(out)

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
            Jv, rel = self._closure_pass(q)
            r = np.concatenate([pin.log6(M).vector for M in rel])
            residual = float(np.max(np.abs(r)))
            # d log6(M) = Jlog6(M) * (twist of c2 relative to c1, in c2 axes)
            blocks = []
            for k, M in enumerate(rel):
                Jk = Jv[6 * k : 6 * k + 6]
                blocks.append(pin.Jlog6(M) @ M.toActionMatrixInverse() @ Jk)
            Jr = np.vstack(blocks)[:, self.passive_v]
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
