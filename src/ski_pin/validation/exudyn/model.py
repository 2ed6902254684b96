"""The Exudyn model of a mechanism: builder, solver settings, conventions.

See :mod:`ski_pin.validation.exudyn` for what it models and why.
"""

from __future__ import annotations

import importlib
import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ski_pin.engine.compliance import member_extents
from ski_pin.engine.description import MemberSpec
from ski_pin.engine.model import ChainModel
from ski_pin.exceptions import ConvergenceError, InputError, MissingExtraError

__all__ = [
    "ElasticModel",
    "StaticSolution",
    "available",
    "joint_torque",
    "quiet_settings",
    "version",
]

#: Newton tolerance on the increments [m, Euler parameters]. The residual is
#: a poor test here: the stiff sections (EA ~ 1e8 N, shear x1000) leave a
#: round-off floor near 1e-5 of the load, while the increments reach 1e-11.
_NEWTON_TOL = 1e-11
#: Shear stiffness factor that makes the beams Euler-Bernoulli (1e6 stalls).
_STIFF_SHEAR = 1000.0
#: Load scales of the +/- pair behind each compliance column [N], [N m].
_FORCE_SCALE, _MOMENT_SCALE = 1000.0, 100.0
#: ``GenericJoint``'s ``TorqueLocal`` holds the multipliers of its rotation
#: constraints, not the torque itself: ``TorqueLocal = P t`` with ``t`` the
#: torque on marker 1 in the joint frame and ``P`` set by which rotation (if
#: any) is free. Measured on pure-torque cases and re-measured by
#: ``tests/validation/test_exudyn.py``, so a change in Exudyn fails loudly.
_TORQUE_MULTIPLIERS: dict[tuple[int, ...], NDArray[np.float64]] = {
    (): np.diag([1.0, -1.0, -1.0]),
    (3,): np.array([[0.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]),
    (4,): np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]),
    (5,): np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]]),
    (3, 4, 5): np.zeros((3, 3)),
}


def joint_torque(
    constrained: list[int], torque_local: ArrayLike
) -> NDArray[np.float64]:
    """The torque on marker 1 (joint frame) from ``GenericJoint``'s ``TorqueLocal``."""
    free = tuple(k for k in (3, 4, 5) if not constrained[k])
    if free not in _TORQUE_MULTIPLIERS:
        raise InputError(f"no torque convention for free rotations {free}")
    # P is orthogonal on the constrained axes and zero on the free ones.
    return _TORQUE_MULTIPLIERS[free].T @ np.asarray(torque_local, dtype=float)


#: Node rotation that sends the beam axis (node x) along the body z axis.
_AXIS_TO_Z = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])


def _exudyn() -> Any:
    """The ``exudyn`` module, or a clear error naming the extra to install."""
    try:
        return importlib.import_module("exudyn")
    except ImportError as exc:  # pragma: no cover - the tests install it
        raise MissingExtraError("exudyn", "the Exudyn cross-check") from exc


def available() -> bool:
    """Whether Exudyn can be imported."""
    try:
        _exudyn()
    except MissingExtraError:
        return False
    return True


def version() -> str | None:
    """Exudyn's version, ``None`` when it is not installed."""
    return str(_exudyn().__version__) if available() else None


def quiet_settings(settings: Any) -> None:
    """Settings that write no solution file (Exudyn writes one into the cwd)."""
    settings.solution.file.write = False
    settings.solution.file.writeInitialValues = False
    settings.solution.sensors.active = False


@dataclass(frozen=True)
class StaticSolution:
    """One static equilibrium of the Exudyn model.

    Attributes
    ----------
    plate_displacement
        ``(6,)`` translation [m] and rotation vector [rad] of frame E, world
        axes, from the undeformed pose.
    reactions
        Joint or closure name -> ``(6,)`` wrench that its parent side exerts
        on its child side, world axes, moment about the point the compliance
        module uses (the joint frame origin; a closure's c1 origin) [N, N m].
    actuator_forces
        ``(n_act,)`` the locked actuators' forces along their axes [N, N m],
        in actuator order.
    """

    plate_displacement: NDArray[np.float64]
    reactions: dict[str, NDArray[np.float64]]
    actuator_forces: NDArray[np.float64]


@dataclass
class _Attachment:
    """A joint or closure between two bodies, as the builder places it."""

    name: str
    parent: int  # body (joint id), 0 = ground
    child: int
    rotation: NDArray[np.float64]  # world rotation of the joint frame
    point: NDArray[np.float64]  # the compliance module's reference point
    constrained: list[int]
    free_axis: int | None = None  # the axis an actuator drives, if any
    actuator: int | None = None  # index in actuator order
    slide: NDArray[np.float64] | None = None  # world axis of a prismatic joint
    nodes: dict[int, int] = field(default_factory=dict)  # member body -> node
    where: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))  # acts at


@dataclass
class _Beam:
    """A member's chain of nodes at the pose."""

    member: MemberSpec
    z: NDArray[np.float64]  # node stations along body z [m]
    nodes: list[int] = field(default_factory=list)


def _free_axis(model: pin.Model, data: pin.Data, j: int, name: str):
    """Rotation aligning a joint's motion axis with x, and the free axes.

    Returns ``(A, free)``: the joint frame's axes in the child frame and the
    indices (0-2 translations, 3-5 rotations) the joint leaves free.
    """
    jm = model.joints[j]
    S = np.asarray(data.joints[j].S).reshape(6, -1)
    if jm.nv == 1:
        lin, ang = S[:3, 0], S[3:, 0]
        if np.linalg.norm(ang) < 1e-12:
            axis, free = lin, 0
        elif np.linalg.norm(lin) < 1e-12:
            axis, free = ang, 3
        else:
            raise InputError(f"joint {name!r}: helical joints are not supported")
        x = axis / np.linalg.norm(axis)
        helper = np.eye(3)[int(np.argmin(np.abs(x)))]
        y = np.cross(x, helper)
        y /= np.linalg.norm(y)
        return np.column_stack([x, y, np.cross(x, y)]), [free]
    if jm.shortname() == "JointModelSpherical":
        return np.eye(3), [3, 4, 5]
    raise InputError(
        f"joint {name!r} ({jm.shortname()}): the Exudyn builder supports 1-DoF "
        "prismatic and revolute joints and spherical joints"
    )


class ElasticModel:
    """The mechanism at a closed configuration, ready to be solved in Exudyn.

    Parameters
    ----------
    mech
        The mechanism (its model, closures and declared members).
    q
        ``(nq,)`` a closed configuration.
    elements
        Beam elements per member (8-32; linear elements converge as 1/n^2).
    shear
        ``"euler_bernoulli"`` or ``"timoshenko"`` (see the module notes).
    rigid
        Keep the members rigid (actuator forces only).
    gravity
        Whether the bodies' and members' weights act.
    """

    def __init__(
        self,
        mech: ChainModel,
        q: ArrayLike,
        elements: int = 16,
        shear: str = "euler_bernoulli",
        rigid: bool = False,
        gravity: bool = True,
    ) -> None:
        if shear not in ("euler_bernoulli", "timoshenko"):
            raise InputError(
                f"shear must be 'euler_bernoulli' or 'timoshenko', got {shear!r}"
            )
        if not 1 <= int(elements) <= 256:
            raise InputError(f"elements must be 1..256 per member, got {elements}")
        if not mech.members and not rigid:
            raise InputError(f"{mech.source}: the description declares no members")
        self.mech = mech
        self.q = np.asarray(q, dtype=float).copy()
        residual = float(np.abs(mech.closure_residual(self.q)).max())
        if residual > 1e-8:
            raise InputError(
                f"q does not close the loops (residual {residual:.2e} > 1e-8); "
                "pass mech.closed_configuration(pose)"
            )
        self.elements = int(elements)
        self.shear = shear
        self.rigid = rigid
        self.gravity = gravity
        model = mech.model
        self._data = model.createData()
        pin.forwardKinematics(model, self._data, self.q)
        pin.computeJointJacobians(model, self._data, self.q)
        pin.updateFramePlacements(model, self._data)
        self._oMi = [self._data.oMi[j].copy() for j in range(model.njoints)]
        self._beams: dict[int, _Beam] = {}
        if not rigid:
            for m in mech.members:
                body = mech.joint_id(m.joint)
                ext = member_extents(mech, m, self.q[None])
                z0, z1 = (m.z_start, m.z_end) if ext is None else (ext[0][0], ext[1][0])
                self._beams[body] = _Beam(m, np.linspace(z0, z1, self.elements + 1))
        self._attachments = self._attachments_at_pose()
        for att in self._attachments:
            self._place(att)

    def _place(self, att: _Attachment) -> None:
        """The member nodes an attachment acts on, and the point it acts at.

        On a member it acts at the node that carries it (both members' nodes
        must meet); between rigid bodies, at the compliance module's point.
        """
        point = None
        for side in (att.parent, att.child):
            if side in self._beams:
                beam = self._beams[side]
                k = self._attach_node(beam, side, att)
                p = self._node_position(side, float(beam.z[k]))
                if point is not None and np.linalg.norm(p - point) > 1e-9:
                    raise InputError(
                        f"{att.name!r}: the member ends it joins do not meet "
                        f"({np.linalg.norm(p - point):.3g} m apart)"
                    )
                att.nodes[side], point = k, p
        att.where = att.point.copy() if point is None else point

    # -- geometry ---------------------------------------------------------
    def _attachments_at_pose(self) -> list[_Attachment]:
        mech, model = self.mech, self.mech.model
        actuated = {mech.joint_id(n): k for k, n in enumerate(mech.actuated_joints)}
        out = []
        for j in range(1, model.njoints):
            name = model.names[j]
            A, free = _free_axis(model, self._data, j, name)
            act = actuated.get(j)
            constrained = [0 if (k in free and act is None) else 1 for k in range(6)]
            out.append(
                _Attachment(
                    name,
                    int(model.parents[j]),
                    j,
                    self._oMi[j].rotation @ A,
                    self._oMi[j].translation.copy(),
                    constrained,
                    free[0] if act is not None else None,
                    act,
                    (self._oMi[j].rotation @ A)[:, 0] if free == [0] else None,
                )
            )
        for c in mech.closures:
            c1 = self._oMi[c.parent_joint] * c.parent_placement
            axes = [1] * 6 if c.rows == 6 else [1, 1, 1, 0, 0, 0]
            out.append(
                _Attachment(
                    c.name,
                    c.parent_joint,
                    c.child_joint,
                    c1.rotation.copy(),
                    c1.translation.copy(),
                    axes,
                )
            )
        return out

    def _node_position(self, body: int, z: float) -> NDArray[np.float64]:
        M = self._oMi[body]
        return M.translation + M.rotation[:, 2] * z

    def _attach_node(self, beam: _Beam, body: int, att: _Attachment) -> int:
        """Index into ``beam.z`` of the node that carries ``att``."""
        m = beam.member
        if m.free_length_joint is not None and att.name == m.free_length_joint:
            # The joint that sets the loaded length acts at the free end.
            return 0 if m.known_end == "end" else len(beam.z) - 1
        M = self._oMi[body]
        local = M.rotation.T @ (att.point - M.translation)
        k = int(np.argmin(np.abs(beam.z - local[2])))
        off = float(np.hypot(local[0], local[1]))
        tol = 1e-6 * max(abs(beam.z[-1] - beam.z[0]), 1e-3)
        # A joint sliding along the member's axis acts where the overlap ends.
        slides = att.slide is not None and abs(att.slide @ M.rotation[:, 2]) > 1 - 1e-9
        if (abs(beam.z[k] - local[2]) > tol and not slides) or off > tol:
            raise InputError(
                f"{att.name!r} acts on member {m.name!r} at body z = {local[2]:.6g} m, "
                f"{off:.3g} m off its axis: the Exudyn builder needs joints at a "
                f"member's ends (its nodes lie on z = {beam.z[0]:.6g}.."
                f"{beam.z[-1]:.6g})"
            )
        return k

    # -- build and solve --------------------------------------------------
    def solve(self, wrench: ArrayLike | None = None) -> StaticSolution:
        """Static equilibrium under ``wrench`` (``(6,)`` at E, world) and gravity.

        Raises
        ------
        ConvergenceError
            When Exudyn's Newton solver does not converge.
        """
        exu = _exudyn()
        from exudyn import itemInterface as ii
        from exudyn.rigidBodyUtilities import RotationMatrix2EulerParameters

        mech, model = self.mech, self.mech.model
        w = np.zeros(6) if wrench is None else np.asarray(wrench, dtype=float)
        if w.shape != (6,) or not np.all(np.isfinite(w)):
            raise InputError(f"wrench must be 6 finite numbers [N, N m], got {w!r}")
        g = model.gravity.linear.copy() if self.gravity else np.zeros(3)
        SC = exu.SystemContainer()
        mbs = SC.AddSystem()
        ground = mbs.AddObject(ii.ObjectGround())

        def node(R, p):
            ep = list(RotationMatrix2EulerParameters(R))
            return mbs.AddNode(ii.NodeRigidBodyEP(referenceCoordinates=list(p) + ep))

        bodies: dict[int, int] = {}
        for j in range(1, model.njoints):
            if j in self._beams:
                _add_beam(mbs, ii, node, self._beams[j], self._oMi[j], self.shear, g)
                continue
            bodies[j] = _add_body(mbs, ii, node, model.inertias[j], self._oMi[j], g)

        joints = []
        for att in self._attachments:
            markers, point = [], att.where
            for side in (att.parent, att.child):
                if side == 0:
                    ht = exu.HT(rotation=att.rotation, translation=point)
                    markers.append(
                        mbs.AddMarker(ii.MarkerBodyRigid(bodyNumber=ground, localHT=ht))
                    )
                elif side in self._beams:
                    beam = self._beams[side]
                    k = att.nodes[side]
                    Rn = self._oMi[side].rotation @ _AXIS_TO_Z
                    ht = exu.HT(
                        rotation=Rn.T @ att.rotation, translation=[0.0, 0.0, 0.0]
                    )
                    markers.append(
                        mbs.AddMarker(
                            ii.MarkerNodeRigid(nodeNumber=beam.nodes[k], localHT=ht)
                        )
                    )
                else:
                    M = self._oMi[side]
                    ht = exu.HT(
                        rotation=M.rotation.T @ att.rotation,
                        translation=M.rotation.T @ (point - M.translation),
                    )
                    markers.append(
                        mbs.AddMarker(
                            ii.MarkerBodyRigid(bodyNumber=bodies[side], localHT=ht)
                        )
                    )
            obj = mbs.AddObject(
                ii.ObjectJointGeneric(
                    markerNumbers=markers, constrainedAxes=att.constrained
                )
            )
            joints.append((att, obj, point))

        frame = model.frames[mech.frame_id(mech.end_effector_frame)]
        b = frame.parentJoint
        if b in self._beams:
            raise InputError(
                f"frame {mech.end_effector_frame!r} sits on a member; it must be rigid"
            )
        pE = np.asarray(frame.placement.translation)
        mE = mbs.AddMarker(
            ii.MarkerBodyRigid(bodyNumber=bodies[b], localPosition=list(pE))
        )
        if np.any(w[:3]):
            mbs.AddLoad(ii.LoadForceVector(markerNumber=mE, loadVector=list(w[:3])))
        if np.any(w[3:]):
            mbs.AddLoad(ii.LoadTorqueVector(markerNumber=mE, loadVector=list(w[3:])))

        mbs.Assemble()
        s = _settings(exu, self.rigid)
        ok = mbs.SolveStatic(
            s, showHints=bool(s.staticSolver.verboseMode), showCausingItems=True
        )
        if not ok:
            raise ConvergenceError(
                f"Exudyn static solve ({mech.source})", 50, float("nan"), _NEWTON_TOL
            )

        oT = exu.OutputVariableType
        M0 = self._oMi[b]
        p_now = mbs.GetObjectOutputBody(bodies[b], oT.Position, localPosition=list(pE))
        R_now = np.asarray(
            mbs.GetObjectOutputBody(
                bodies[b], oT.RotationMatrix, localPosition=[0, 0, 0]
            )
        ).reshape(3, 3)
        disp = np.concatenate(
            [
                np.asarray(p_now) - (M0 * pin.SE3(np.eye(3), pE)).translation,
                pin.log3(R_now @ M0.rotation.T),
            ]
        )
        reactions: dict[str, NDArray[np.float64]] = {}
        act = np.zeros(len(mech.actuated_joints))
        for att, obj, point in joints:
            f = np.asarray(mbs.GetObjectOutput(obj, oT.ForceLocal))
            t = joint_torque(att.constrained, mbs.GetObjectOutput(obj, oT.TorqueLocal))
            fw, tw = att.rotation @ f, att.rotation @ t
            reactions[att.name] = np.concatenate(
                [fw, tw + np.cross(point - att.point, fw)]
            )
            if att.actuator is not None and att.free_axis is not None:
                act[att.actuator] = (f if att.free_axis < 3 else t)[att.free_axis % 3]
        return StaticSolution(disp, reactions, act)


def _add_body(mbs: Any, ii: Any, node: Any, Y: pin.Inertia, M: pin.SE3, g) -> int:
    """A rigid body at ``M`` with its weight at its centre of mass."""
    mass = float(Y.mass)
    c = np.asarray(Y.lever)
    Iref = np.asarray(Y.inertia) + mass * (c @ c * np.eye(3) - np.outer(c, c))
    # Statics does not use the inertia; massless bodies get a token one so
    # that the system matrices stay regular.
    if mass <= 0.0:
        mass, c, Iref = 1e-6, np.zeros(3), 1e-9 * np.eye(3)
    Iref = Iref + 1e-12 * np.eye(3)
    body = mbs.AddObject(
        ii.ObjectRigidBody(
            nodeNumber=node(M.rotation, M.translation),
            mass=mass,
            inertia=[
                Iref[0, 0],
                Iref[1, 1],
                Iref[2, 2],
                Iref[1, 2],
                Iref[0, 2],
                Iref[0, 1],
            ],
            centerOfMass=list(c),
        )
    )
    if float(Y.mass) > 0.0 and np.any(g):
        mk = mbs.AddMarker(
            ii.MarkerBodyPosition(bodyNumber=body, localPosition=list(c))
        )
        mbs.AddLoad(ii.LoadForceVector(markerNumber=mk, loadVector=list(Y.mass * g)))
    return int(body)


def _settings(exu: Any, rigid: bool) -> Any:
    """Static-solver settings for the elastic (or rigid) machine."""
    s = exu.SimulationSettings()
    s.staticSolver.verboseMode = int(os.environ.get("SKI_PIN_EXUDYN_VERBOSE", "0"))
    s.staticSolver.numberOfLoadSteps = 1
    s.staticSolver.newton.relativeTolerance = _NEWTON_TOL
    s.staticSolver.newton.absoluteTolerance = _NEWTON_TOL
    s.staticSolver.newton.residualMode = 1
    s.staticSolver.newton.maxIterations = 50
    # Exudyn's own dense solver stalls on the stiff-and-soft mix of the
    # elastic leg (axial 1e8 N/m against the four-bar mode that only the
    # piston rod's bending blocks); Eigen's sparse LU does not, and is 20x
    # faster. The rigid variant's redundant closures make its Jacobian
    # singular by design: Eigen's full-pivot dense LU, told to go on.
    s.linearSolver.ignoreSingularJacobian = rigid
    s.linearSolver.solverType = (
        exu.LinearSolverType.EigenDense if rigid else exu.LinearSolverType.EigenSparse
    )
    quiet_settings(s)
    return s


def _add_beam(
    mbs: Any, ii: Any, node: Any, beam: "_Beam", M: pin.SE3, shear: str, g
) -> None:
    """A member's chain of beam elements, its weight lumped to the nodes."""
    exu = _exudyn()
    m = beam.member
    Rn = M.rotation @ _AXIS_TO_Z
    beam.nodes = [node(Rn, M.translation + M.rotation[:, 2] * float(z)) for z in beam.z]
    E, G = m.youngs_modulus, m.shear_modulus
    if shear == "euler_bernoulli":
        kGA = _STIFF_SHEAR * G * m.area
    else:
        hollow = m.inner_diameter is not None and m.inner_diameter > 0.0
        kGA = (0.5 if hollow else 0.9) * G * m.area
    sec = exu.BeamSection()
    sec.stiffnessMatrix = np.diag(
        [
            E * m.area,
            kGA,
            kGA,
            G * m.polar_moment,
            E * m.second_moment,
            E * m.second_moment,
        ]
    )
    span = m.mass_end - m.mass_start
    rho_l = m.mass / span if span > 0 and m.mass > 0 else 0.0
    sec.massPerLength = max(rho_l, 1e-6)
    sec.inertia = max(rho_l, 1e-6) * m.polar_moment / max(m.area, 1e-12) * np.eye(3)
    for a, b_, n0, n1 in zip(beam.z[:-1], beam.z[1:], beam.nodes[:-1], beam.nodes[1:]):
        mbs.AddObject(
            ii.ObjectBeamGeometricallyExact(
                nodeNumbers=[n0, n1], length=float(b_ - a), sectionData=sec
            )
        )
    if rho_l == 0.0 or not np.any(g):
        return
    loads = np.zeros(len(beam.z))
    extra = []  # (node index, force, lever) for mass outside the nodes' span
    lo, hi = min(beam.z[0], beam.z[-1]), max(beam.z[0], beam.z[-1])
    for k, (a, b_) in enumerate(zip(beam.z[:-1], beam.z[1:])):
        a, b_ = min(a, b_), max(a, b_)
        c, d = max(a, m.mass_start), min(b_, m.mass_end)
        if d <= c:
            continue
        h = b_ - a
        wa = ((b_ - c) ** 2 - (b_ - d) ** 2) / (2 * h)
        wb = ((d - a) ** 2 - (c - a) ** 2) / (2 * h)
        ia, ib = (k, k + 1) if beam.z[0] <= beam.z[-1] else (k + 1, k)
        loads[ia] += rho_l * wa
        loads[ib] += rho_l * wb
    for c, d in (
        (m.mass_start, min(lo, m.mass_end)),
        (max(hi, m.mass_start), m.mass_end),
    ):
        if d > c:
            end = lo if d <= lo else hi
            k = int(np.argmin(np.abs(beam.z - end)))
            extra.append((k, rho_l * (d - c), 0.5 * (c + d) - end))
    for k, lumped in enumerate(loads):
        if lumped > 0.0:
            mk = mbs.AddMarker(ii.MarkerNodeRigid(nodeNumber=beam.nodes[k]))
            mbs.AddLoad(
                ii.LoadForceVector(markerNumber=mk, loadVector=list(lumped * g))
            )
    for k, outside, lever in extra:
        mk = mbs.AddMarker(ii.MarkerNodeRigid(nodeNumber=beam.nodes[k]))
        F = outside * g
        mbs.AddLoad(ii.LoadForceVector(markerNumber=mk, loadVector=list(F)))
        r = M.rotation[:, 2] * lever
        mbs.AddLoad(
            ii.LoadTorqueVector(markerNumber=mk, loadVector=list(np.cross(r, F)))
        )
