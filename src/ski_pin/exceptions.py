"""Errors raised by ski_pin.

Every error names what was wrong, where it happened and the limit it broke.
All derive from :class:`SkiPinError`, so ``except SkiPinError`` catches them.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "ClosureFileError",
    "ConvergenceError",
    "InputError",
    "MissingExtraError",
    "ParameterError",
    "SimulationDivergedError",
    "SingularConfigurationError",
    "SkiPinError",
    "StrokeLimitError",
    "TrajectoryFormatError",
    "UnderactuatedError",
    "UnknownNameError",
    "UnreachablePoseError",
    "choices_hint",
]


class SkiPinError(Exception):
    """Base class of every ski_pin error."""


class ParameterError(SkiPinError, ValueError):
    """A mechanism parameter breaks a rule.

    Parameters
    ----------
    field
        Dotted name of the parameter, e.g. ``"geometry.rod_length"``.
    value
        The offending value.
    rule
        The rule it breaks, in words.
    """

    def __init__(self, field: str, value: Any, rule: str) -> None:
        self.field = field
        self.value = value
        self.rule = rule
        shown = "" if value is None else f" = {value!r}"
        super().__init__(f"parameter {field}{shown}: {rule}")


class StrokeLimitError(SkiPinError, ValueError):
    """An actuator coordinate leaves its stroke.

    Parameters
    ----------
    actuator
        Actuator name (``L1`` ... ``steer`` on the ski leg).
    index
        Sample index in the trajectory (0 for a single pose).
    time
        Sample time [s], or ``None`` for a bare pose.
    value
        The actuator coordinate [m or rad].
    lower, upper
        The stroke [m or rad].
    chain
        The chain's label (the ski machine's ``"left leg"``), or ``None``.
    hint
        A remedy, appended to the message.
    """

    def __init__(
        self,
        actuator: str,
        index: int,
        time: float | None,
        value: float,
        lower: float,
        upper: float,
        chain: str | None = None,
        hint: str = "",
    ) -> None:
        self.actuator = actuator
        self.hint = hint
        self.chain = chain
        self.index = index
        self.time = time
        self.value = value
        self.lower = lower
        self.upper = upper
        when = f"sample {index}" + ("" if time is None else f" (t = {time:.6g} s)")
        who = (
            f"actuator {actuator}" if chain is None else f"{chain} actuator {actuator}"
        )
        super().__init__(
            f"{who} leaves its stroke at {when}: "
            f"{value:.6g} is outside [{lower:.6g}, {upper:.6g}]"
            + (f" ({hint})" if hint else "")
        )

    def with_hint(self, hint: str) -> StrokeLimitError:
        """The same error with a remedy appended to its message."""
        return StrokeLimitError(
            self.actuator, self.index, self.time, self.value, self.lower,
            self.upper, self.chain, hint,
        )  # fmt: skip


class UnreachablePoseError(SkiPinError, ValueError):
    """A pose lies outside the workspace of a chain.

    Parameters
    ----------
    chain
        The chain that cannot close, e.g. ``"front PRU rod"``.
    index
        Sample index.
    time
        Sample time [s] or ``None``.
    detail
        What cannot be reached, with the numbers.
    """

    def __init__(self, chain: str, index: int, time: float | None, detail: str) -> None:
        self.chain = chain
        self.index = index
        self.time = time
        self.detail = detail
        when = f"sample {index}" + ("" if time is None else f" (t = {time:.6g} s)")
        super().__init__(f"{chain} cannot reach at {when}: {detail}")


class SingularConfigurationError(SkiPinError, ValueError):
    """The mechanism is at (or too near) a singular configuration."""


class UnderactuatedError(SkiPinError, ValueError):
    """The motion asks for forces along freedoms no actuator drives.

    Attributes
    ----------
    freedoms
        The joints the unbalanced generalised force acts on, largest first.
    residual
        ``(N,)`` per-sample norm of the unbalanced force [N, N m].
    """

    def __init__(self, message: str, freedoms: tuple[str, ...], residual) -> None:
        self.freedoms = freedoms
        self.residual = residual
        super().__init__(message)


class ConvergenceError(SkiPinError, RuntimeError):
    """An iterative solver did not converge.

    Parameters
    ----------
    what
        Which solve, e.g. ``"loop closure"``.
    iterations
        Iterations performed.
    residual
        Final residual norm.
    tolerance
        Requested tolerance.
    """

    def __init__(self, what: str, iterations: int, residual: float, tolerance: float):
        self.what = what
        self.iterations = iterations
        self.residual = residual
        self.tolerance = tolerance
        super().__init__(
            f"{what} did not converge in {iterations} iterations: "
            f"residual {residual:.3e} > tolerance {tolerance:.1e}"
        )


class TrajectoryFormatError(SkiPinError, ValueError):
    """A trajectory file is malformed.

    Parameters
    ----------
    path
        The file.
    line
        1-based line number (``None`` if the whole file is at fault).
    column
        Column name or ``None``.
    problem
        What is wrong.
    """

    def __init__(self, path: str, line: int | None, column: str | None, problem: str):
        self.path = path
        self.line = line
        self.column = column
        self.problem = problem
        where = str(path)
        if line is not None:
            where += f", line {line}"
        if column is not None:
            where += f", column {column!r}"
        super().__init__(f"{where}: {problem}")


class ClosureFileError(SkiPinError, ValueError):
    """A loop-closure sidecar file is malformed or names unknown frames."""


class InputError(SkiPinError, ValueError):
    """An argument of a call is malformed or out of range.

    The message names the argument, what was wrong with it, where (sample,
    step, time) and the allowed range.
    """


class UnknownNameError(SkiPinError, KeyError):
    """A joint, frame, body, closure or member name the model does not have."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class SimulationDivergedError(SkiPinError, FloatingPointError):
    """A forward simulation left the finite numbers (names the step and time)."""


class MissingExtraError(SkiPinError, ImportError):
    """An optional dependency is not installed.

    Parameters
    ----------
    extra
        The extra that installs it, e.g. ``"exudyn"``.
    what
        What needs it.
    """

    def __init__(self, extra: str, what: str):
        self.extra = extra
        super().__init__(
            f"{what} needs the optional extra {extra!r}: pip install 'ski_pin[{extra}]'"
        )


def choices_hint(name: str, choices) -> str:
    """``"; the choices are a, b, c (did you mean 'b'?)"`` for an unknown name."""
    import difflib

    options = [str(c) for c in choices]
    near = difflib.get_close_matches(str(name), options, n=1)
    hint = f" (did you mean {near[0]!r}?)" if near else ""
    return f"; the choices are {', '.join(options)}{hint}"
