"""What a machine tells the engine about itself: the hooks it may override.

The engine never asks which machine it has. A machine is a
:class:`~ski_pin.engine.mechanism.Mechanism` subclass that sets these
attributes in its constructor and overrides these methods where it knows
better than the generic route (a closed-form inverse kinematics, named
transmission angles). :class:`~ski_pin.engine.mechanism.Mechanism` itself
implements every hook with the generic default, so the protocol holds for
any chain; ``machines/ski`` (the leg) and ``machines/stewart`` (the
platform) implement their own.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ski_pin.engine.model import ParallelModule

__all__ = ["MachineHooks"]


@runtime_checkable
class MachineHooks(Protocol):
    """The attributes and methods a machine may supply.

    Attributes
    ----------
    label
        The chain's name in error messages (``"left leg"``), or ``None``.
    characteristic_length
        Length making rotations commensurate with translations in the
        conditioning [m] (the generic default is 1 m).
    parallel_module
        The parallel module of the mobility analysis, or ``None``.
    """

    label: str | None
    characteristic_length: float
    parallel_module: ParallelModule | None

    def closed_configuration(
        self, poses: ArrayLike, times: Any = None, check_limits: bool = True
    ) -> NDArray[np.float64]:
        """Closed tree configurations ``(nq,)`` or ``(N, nq)`` of poses."""
        ...

    def inverse_kinematics(
        self, poses: ArrayLike, times: Any = None, check_limits: bool = True
    ) -> NDArray[np.float64]:
        """Actuator coordinates ``(n_act,)`` or ``(N, n_act)`` [m, rad] of poses."""
        ...

    def forward_kinematics(
        self, actuators: ArrayLike, q_guess: ArrayLike | None = None
    ) -> NDArray[np.float64]:
        """The end-effector pose ``(6,)`` of actuator coordinates."""
        ...

    def transmission(
        self, pose: NDArray[np.float64], q: NDArray[np.float64]
    ) -> tuple[dict[str, float], str] | None:
        """Named transmission angles [rad] and a near-singular reason, or None."""
        ...
