"""The closed-chain regressor: actuator forces linear in the inertial parameters.

Pinocchio's joint-torque regressor gives the tree's torques as
``tau = Y(q, v, a) pi``, with ``pi`` the ten inertial parameters of every
joint's body (``pin.Inertia.toDynamicParameters``: m, m c_x, m c_y, m c_z,
I_xx, I_xy, I_yy, I_xz, I_yz, I_zz about the joint origin, joint axes). The
closed chain satisfies ``tau = S u + J^T lambda`` (the actuation equation of
:mod:`ski_pin.engine.actuation`), whose actuator part ``u`` is unique and
linear in ``tau``: each column of ``Y`` goes through the same solve, so
``u = Y_act(q, v, a) pi - u_load`` with ``u_load`` the actuator forces that
balance a known end-effector load. The closure multipliers never enter: only
``u`` is kept.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ski_pin.engine.kinematics import KinematicState
from ski_pin.engine.trajectory import Load

__all__ = [
    "PARAMETER_KINDS",
    "PARAMETER_UNITS",
    "Regressor",
    "actuator_projection",
    "body_names",
    "closed_chain_regressor",
    "nominal_parameters",
]

#: Names of the ten parameters of a body, in Pinocchio's order.
PARAMETER_KINDS = ("m", "mx", "my", "mz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")
#: Their units (mass, first moment, second moment about the joint origin).
PARAMETER_UNITS = ("kg", "kg*m", "kg*m", "kg*m") + ("kg*m^2",) * 6


@dataclass(frozen=True)
class Regressor:
    """``u + u_load = Y pi`` over samples.

    Attributes
    ----------
    Y
        ``(N, n_act, 10 n_bodies)`` the closed-chain regressor [N or N m per
        unit parameter].
    load_forces
        ``(N, n_act)`` the actuator forces that a known end-effector load
        needs with no inertia at all (``-u_load``; zero without a load):
        the model's force is ``Y pi + load_forces``.
    bodies
        ``(n_bodies,)`` the body of each block of ten columns.
    joints
        The Pinocchio joint id of each body.
    """

    Y: NDArray[np.float64]
    load_forces: NDArray[np.float64]
    bodies: tuple[str, ...]
    joints: tuple[int, ...]

    @property
    def names(self) -> list[str]:
        """``kind[body]`` of each column, e.g. ``m[ski_plate]``."""
        return [f"{k}[{b}]" for b in self.bodies for k in PARAMETER_KINDS]


def body_names(mech) -> tuple[tuple[str, ...], tuple[int, ...]]:
    """Each moving joint's body (its first body frame) and the joint ids."""
    model = mech.model
    names, joints = [], []
    for j in range(1, model.njoints):
        frames = [
            f.name
            for f in model.frames
            if f.parentJoint == j and f.type == pin.FrameType.BODY
        ]
        names.append(frames[0] if frames else model.names[j])
        joints.append(j)
    return tuple(names), tuple(joints)


def nominal_parameters(mech) -> NDArray[np.float64]:
    """``(10 n_bodies,)`` the mechanism's own inertial parameters."""
    _, joints = body_names(mech)
    return np.concatenate(
        [mech.model.inertias[j].toDynamicParameters() for j in joints]
    )


def closed_chain_regressor(
    mech, state: KinematicState, pose: NDArray[np.float64], load: Load | None = None
) -> Regressor:
    """The regressor of ``mech`` at the samples of ``state`` (closed q, v, a).

    ``pose`` ``(N, 6)`` locates the load (world force and moment at the end
    effector); ``load`` is optional.
    """
    model = mech.model
    data = model.createData()
    n = state.q.shape[0]
    nv = model.nv
    names, joints = body_names(mech)
    Yt = np.empty((n, nv, 10 * len(joints)))
    for i in range(n):
        Yt[i] = pin.computeJointTorqueRegressor(
            model, data, state.q[i], state.v[i], state.a[i]
        )
    J = state.closure_jacobians
    if J is None:
        J = np.stack([mech.closure_jacobian(q) for q in state.q])
    tau_load = np.zeros((n, nv))
    if load is not None:
        f, m = load.samples(n)
        w = np.hstack([f, m])
        fid = mech.frame_id(mech.end_effector_frame)
        for i in range(n):
            pin.computeJointJacobians(model, data, state.q[i])
            pin.updateFramePlacements(model, data)
            JE = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
            tau_load[i] = -JE.T @ w[i]
    rhs = np.concatenate([Yt, tau_load[..., None]], axis=2)
    u = actuator_projection(mech, J, state.independent_rows) @ rhs
    return Regressor(u[..., :-1], u[..., -1], names, joints)


def actuator_projection(mech, J, rows) -> NDArray[np.float64]:
    """``(N, n_act, nv)``: ``u = P tau`` for every torque ``tau`` the tree needs.

    With the independent closure rows ``J_s`` the system ``[S, J_s^T]
    [u; mu] = tau`` is square (the multipliers ``mu`` are dropped); where
    it is not (redundant actuation), the pseudo-inverse of ``[S, J^T]``.
    """
    S = mech.selection
    n, nv = J.shape[0], J.shape[2]
    na = S.shape[1]
    if rows is not None and na + len(rows) == nv:
        A = np.concatenate(
            [np.broadcast_to(S, (n, nv, na)), J[:, rows].transpose(0, 2, 1)], axis=2
        )
        try:
            return np.linalg.inv(A)[:, :na, :]
        except np.linalg.LinAlgError:
            pass
    A = np.concatenate([np.broadcast_to(S, (n, nv, na)), J.transpose(0, 2, 1)], axis=2)
    return np.linalg.pinv(A, rcond=1e-10)[:, :na, :]
