"""An independent elastic model of a mechanism in Exudyn (finite-element beams).

The compliance module (:mod:`ski_pin.engine.compliance`) resolves the
redundant reactions with Menabrea's theorem on Euler-Bernoulli bars. This
module builds the same machine a second way, in a different engine, from the
same description: every body of the Pinocchio tree at its place at a closed
configuration ``q``, every tree joint and every closure as an Exudyn
``GenericJoint`` that frees only the joint's own axes, and every member the
description declares as a chain of ``ObjectBeamGeometricallyExact`` elements
(two-node, shear-deformable, geometrically exact; Euler-parameter nodes)
between the joints that carry it. Exudyn's static solver then finds the
deformed equilibrium; nothing from the compliance module enters it.

What the two share is the description: the joints, the members' sections,
material and masses. What they do not share is the mechanics: Exudyn has no
notion of a null space, a split or a complementary energy; it solves the
nonlinear equilibrium of beams and rigid bodies under constraints. Agreement
therefore checks the compliance module's equations and quadrature, not the
choice of model (both take the joints as rigid and the bars as the only
elastic parts).

Choices, stated so that a difference can be traced:

- **Shear.** ``shear="euler_bernoulli"`` (default) gives the sections 1000
  times their physical shear stiffness, the Euler-Bernoulli limit the
  compliance module assumes; ``"timoshenko"`` uses ``kappa G A`` with the
  thin-tube (0.5) or solid-circle (0.9) factor, to measure what shear adds.
- **Mesh.** Linear two-node elements converge in bending as ``1/n^2``;
  :func:`mesh_study` states the discretisation error at 8/16/32 elements.
- **Loads.** Gravity of the rigid bodies acts at their centres of mass; a
  member's mass is spread uniformly over its declared mass span and lumped
  to the nodes by the elements' own (linear) shape functions; mass outside
  the member's loaded length (a piston rod's part inside its barrel) acts
  on the nearest end node, with its lever arm.
- **Linearity.** Compliances come from central differences of a +/- load
  pair, so the beams' geometric nonlinearity cancels to second order.
- **Rigid variant.** ``rigid=True`` keeps the members as rigid bodies; with
  redundant closures Exudyn's split of the redundant reactions is then
  arbitrary (its sparse LU picks one), so only actuator forces are compared.

Exudyn is an optional extra: ``pip install ski_pin[exudyn]``.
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
from ski_pin.engine.model import ClosedChain
from ski_pin.exceptions import ConvergenceError, InputError, MissingExtraError

#: Element counts of the default mesh study.
MESHES: tuple[int, ...] = (8, 16, 32)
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


def _quiet(settings: Any) -> None:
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
        mech: ClosedChain,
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
                self._build_beam(mbs, ii, node, j, g)
                continue
            Y = model.inertias[j]
            mass = float(Y.mass)
            c = np.asarray(Y.lever)
            Ic = np.asarray(Y.inertia)
            Iref = Ic + mass * (c @ c * np.eye(3) - np.outer(c, c))
            # Statics does not use the inertia; massless bodies get a token
            # one so that the system matrices stay regular.
            if mass <= 0.0:
                mass, c, Iref = 1e-6, np.zeros(3), 1e-9 * np.eye(3)
            Iref = Iref + 1e-12 * np.eye(3)
            M = self._oMi[j]
            n = node(M.rotation, M.translation)
            bodies[j] = mbs.AddObject(
                ii.ObjectRigidBody(
                    nodeNumber=n,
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
                    ii.MarkerBodyPosition(bodyNumber=bodies[j], localPosition=list(c))
                )
                mbs.AddLoad(
                    ii.LoadForceVector(markerNumber=mk, loadVector=list(Y.mass * g))
                )

        joints = []
        for att in self._attachments:
            markers, point = [], None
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
                    point = p
            if point is None:
                point = self._oMi[att.child].translation.copy()
                if att.name not in model.names:
                    point = att.point.copy()
            for side in (att.parent, att.child):
                if side == 0:
                    ht = exu.HT(rotation=att.rotation, translation=point)
                    markers.append(
                        mbs.AddMarker(ii.MarkerBodyRigid(bodyNumber=ground, localHT=ht))
                    )
                elif side in self._beams:
                    beam = self._beams[side]
                    k = self._attach_node(beam, side, att)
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

        frame = model.frames[mech.frame_id(mech.plate_frame)]
        b = frame.parentJoint
        if b in self._beams:
            raise InputError(
                f"frame {mech.plate_frame!r} sits on a member; it must be rigid"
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
        s.linearSolver.ignoreSingularJacobian = self.rigid
        s.linearSolver.solverType = (
            exu.LinearSolverType.EigenDense
            if self.rigid
            else exu.LinearSolverType.EigenSparse
        )
        _quiet(s)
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

    def _build_beam(self, mbs, ii, node, body: int, g) -> None:
        exu = _exudyn()
        beam = self._beams[body]
        m = beam.member
        M = self._oMi[body]
        Rn = M.rotation @ _AXIS_TO_Z
        beam.nodes = [node(Rn, self._node_position(body, float(z))) for z in beam.z]
        E, G = m.youngs_modulus, m.shear_modulus
        if self.shear == "euler_bernoulli":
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
        for a, b_, n0, n1 in zip(
            beam.z[:-1], beam.z[1:], beam.nodes[:-1], beam.nodes[1:]
        ):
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


def _configuration(mech: Any, pose: ArrayLike) -> NDArray[np.float64]:
    """A closed configuration at a ``(6,)`` end-effector pose (a Mechanism's)."""
    p = np.asarray(pose, dtype=float)
    if p.shape != (6,) or not np.all(np.isfinite(p)):
        raise InputError(f"pose must be 6 finite numbers [m, rad], got {p!r}")
    return np.asarray(mech.closed_configuration(p), dtype=np.float64)


def plate_compliance(
    mech: ClosedChain,
    pose: ArrayLike,
    elements: int = 16,
    shear: str = "euler_bernoulli",
) -> NDArray[np.float64]:
    """The ``(6, 6)`` compliance of frame E at ``pose``, gravity off.

    Column ``k`` is the displacement (translation [m], rotation [rad], world
    axes) under a unit wrench ``e_k`` at E (force [N] then moment [N m] about
    E, world axes), from the central difference of a +/- load pair of
    1 kN / 100 N m with the actuators locked.
    """
    model = ElasticModel(
        mech, _configuration(mech, pose), elements, shear, gravity=False
    )
    C = np.zeros((6, 6))
    for k in range(6):
        s = _FORCE_SCALE if k < 3 else _MOMENT_SCALE
        e = np.zeros(6)
        e[k] = s
        plus = model.solve(e).plate_displacement
        minus = model.solve(-e).plate_displacement
        C[:, k] = (plus - minus) / (2.0 * s)
    return C


def static_solution(
    mech: ClosedChain,
    pose: ArrayLike,
    wrench: ArrayLike | None = None,
    gravity: bool = True,
    elements: int = 16,
    shear: str = "euler_bernoulli",
    rigid: bool = False,
) -> StaticSolution:
    """The elastic (or ``rigid``) machine's equilibrium at ``pose``.

    Under ``wrench`` (``(6,)`` at E, world axes) and, with ``gravity``, the
    weights of every body and member (the mechanism's own gravity vector).
    """
    q = _configuration(mech, pose)
    return ElasticModel(mech, q, elements, shear, rigid, gravity).solve(wrench)


@dataclass(frozen=True)
class MeshStudy:
    """Convergence of the plate compliance with the beam mesh.

    Attributes
    ----------
    elements
        The element counts per member, coarse to fine.
    compliances
        ``(n_meshes, 6, 6)``.
    order
        Observed convergence order ``p`` from the three finest meshes
        (2 for linear elements in bending).
    extrapolated
        ``(6, 6)`` Richardson's estimate of the converged compliance.
    error
        Estimated discretisation error of the finest mesh, relative to the
        largest entry of each row, the worst entry.
    """

    elements: tuple[int, ...]
    compliances: NDArray[np.float64]
    order: float
    extrapolated: NDArray[np.float64]
    error: float


def mesh_study(
    mech: ClosedChain, pose: ArrayLike, elements: tuple[int, ...] = MESHES
) -> MeshStudy:
    """The plate compliance on refined meshes (doubling), with Richardson's estimate."""
    if len(elements) < 3 or any(b != 2 * a for a, b in zip(elements, elements[1:])):
        raise InputError(f"mesh_study needs >= 3 doubling meshes, got {elements}")
    C = np.array([plate_compliance(mech, pose, n) for n in elements])
    d1, d2 = C[-2] - C[-3], C[-1] - C[-2]
    row = np.abs(C[-1]).max(axis=1, keepdims=True)
    big = np.abs(d1) > 1e-9 * row
    ratio = np.median(np.abs(d1[big] / np.where(d2[big] == 0, np.inf, d2[big])))
    order = float(np.log2(ratio)) if ratio > 1 else float("nan")
    p = order if np.isfinite(order) and order > 0.5 else 2.0
    extrapolated = C[-1] + d2 / (2.0**p - 1.0)
    error = float(np.max(np.abs(extrapolated - C[-1]) / row))
    return MeshStudy(tuple(elements), C, order, extrapolated, error)


#: Poses of the agreement check (left leg; y is mirrored for the right): the
#: eight corners of a box in x, z and pitch beta, with roll alpha and steer
#: gamma at their signed extremes, plus the self-check pose [m, rad].
CHECK_POSES: NDArray[np.float64] = np.array(
    [
        [sx * 0.15, 0.45, 0.86 + sz * 0.12, 0.3 * sx * sz, 0.35 * sb, 0.8 * sz * sb]
        for sx in (-1, 1)
        for sz in (-1, 1)
        for sb in (-1, 1)
    ]
    + [[0.0, 0.32, 0.92, 0.0, 0.0, 0.0]]
)
#: Plate wrench of the reaction check: a skier's weight and side load at E,
#: with an edging moment [N, N m].
CHECK_WRENCH = np.array([0.0, -160.0, -392.4, 30.0, 10.0, 0.0])


def side_poses(poses: NDArray[np.float64], side: str) -> NDArray[np.float64]:
    """``poses`` for ``side``: the right leg's mirror image (y, roll, steer)."""
    from ski_pin.engine.trajectory import MIRROR

    out = np.array(poses, dtype=float)
    return out * MIRROR if side == "right" else out


def load_scale(mech: ClosedChain, wrench: NDArray[np.float64]) -> float:
    """The scale of a load case [N]: the applied force plus the machine's weight."""
    weight = sum(float(Y.mass) for Y in mech.model.inertias) * float(
        np.linalg.norm(mech.model.gravity.linear)
    )
    return float(np.linalg.norm(wrench[:3])) + weight


def reaction_errors(
    mech: ClosedChain, ours: dict, theirs: dict[str, NDArray[np.float64]], scale: float
) -> dict[str, float]:
    """Name -> worst difference of a joint's wrench, relative to the load scale.

    Forces are divided by ``scale`` [N], moments by ``scale`` times the
    mechanism's characteristic length [N m].
    """
    L = float(mech.characteristic_length)
    out = {}
    for name, w in theirs.items():
        d = np.abs(np.asarray(w) - np.asarray(ours[name].world[0]))
        out[name] = float(max(d[:3].max() / scale, d[3:].max() / (scale * L)))
    return out


def cross_check(
    legs: dict,
    poses: NDArray[np.float64] = CHECK_POSES,
    wrench: NDArray[np.float64] = CHECK_WRENCH,
    elements: int = 16,
    progress: bool = False,
) -> dict:
    """The compliance module against Exudyn on each leg at ``poses``.

    ``legs`` maps a side to its leg (with gravity). Returns the summary the
    report prints: per leg and pose the compliance difference (relative to
    the largest entry of its row), the worst reaction difference under
    gravity and ``wrench`` (relative to the load scale), the rigid actuator
    forces' relative difference, then the mesh study and the size of the
    shear term at the first pose of the first leg.
    """
    from tqdm import tqdm

    from ski_pin.engine.trajectory import Load
    from ski_pin.validation.design import plate_stiffness

    rows = []
    total = len(legs) * len(poses) + 2
    bar = tqdm(total=total, disable=not progress, desc="exudyn", unit="pose")
    first = None
    for side, leg in legs.items():
        free = type(leg)(side, leg.params, gravity=0.0)
        for pose in side_poses(poses, side):
            C = plate_stiffness(free, pose).compliance
            Ce = plate_compliance(free, pose, elements)
            row = np.abs(C).max(axis=1, keepdims=True)
            res = leg.inverse_dynamics(
                pose, load=Load(wrench[:3], wrench[3:]), reaction_split="compliant"
            )
            sol = static_solution(leg, pose, wrench, elements=elements)
            rig = static_solution(leg, pose, wrench, rigid=True)
            f = res.actuator_forces[0]
            fscale = max(float(np.abs(f).max()), 1e-12)
            errs = reaction_errors(
                leg, res.reactions, sol.reactions, load_scale(leg, wrench)
            )
            worst = max(errs, key=errs.__getitem__)
            rows.append(
                {
                    "side": side,
                    "pose": [float(x) for x in pose],
                    "compliance_error": float((np.abs(Ce - C) / row).max()),
                    "reaction_error": errs[worst],
                    "worst_reaction": worst,
                    "elastic_actuator_error": float(
                        np.abs(sol.actuator_forces - f).max() / fscale
                    ),
                    "rigid_actuator_error": float(
                        np.abs(rig.actuator_forces - f).max() / fscale
                    ),
                }
            )
            if first is None:
                first = (free, pose, C)
            bar.update()
    assert first is not None
    free, pose, C = first
    study = mesh_study(free, pose)
    row = np.abs(C).max(axis=1, keepdims=True)
    bar.update()
    shear = plate_compliance(free, pose, MESHES[-1], shear="timoshenko")
    eb = study.compliances[-1]
    shear_change = np.abs(np.diag(shear) - np.diag(eb)) / np.abs(np.diag(eb))
    # The compliance is linear; under the real load the beams are not (the
    # piston rod's axial force changes its bending stiffness).
    nonlinear = static_solution(free, pose, wrench, gravity=False).plate_displacement
    linear = C @ wrench
    bar.update()
    bar.close()
    return {
        "engine": f"Exudyn {version()}",
        "elements_per_member": elements,
        "wrench": [float(x) for x in wrench],
        "rows": rows,
        "compliance_error_max": max(r["compliance_error"] for r in rows),
        "reaction_error_max": max(r["reaction_error"] for r in rows),
        "rigid_actuator_error_max": max(r["rigid_actuator_error"] for r in rows),
        "mesh_study": {
            "pose": [float(x) for x in pose],
            "elements": list(study.elements),
            "error_vs_ours": [
                float((np.abs(Ck - C) / row).max()) for Ck in study.compliances
            ],
            "order": study.order,
            "discretisation_error": study.error,
            "extrapolated_error_vs_ours": float(
                (np.abs(study.extrapolated - C) / row).max()
            ),
        },
        "shear_effect": dict(
            zip(("x", "y", "z", "rx", "ry", "rz"), (float(x) for x in shear_change))
        ),
        "load_nonlinearity": {
            "pose": [float(x) for x in pose],
            "linear_deflection": [float(x) for x in linear],
            "exudyn_deflection": [float(x) for x in nonlinear],
            "relative_change": float(
                np.abs(nonlinear - linear).max() / np.abs(linear).max()
            ),
        },
        "compliances": {"ours": C.tolist(), "exudyn": study.compliances[-1].tolist()},
    }
