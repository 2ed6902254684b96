"""Optimise a design: scipy's differential evolution on a study's parameters.

The population of each generation is evaluated as one batch through the
study's executor (serial, local processes or Dask), so an optimisation
scales out as a study does. Constraints are either penalties on metrics
(``{"coverage": (0.95, None)}``) or scipy ``NonlinearConstraint`` objects
whose function takes a design's metrics row.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence, Union

import numpy as np

from ski_pin.exceptions import InputError
from ski_pin.studies.study import Study, Task, evaluate_task

__all__ = ["OptimisationResult", "PENALTY", "optimise"]

Objective = Union[str, Callable[[Mapping[str, Any]], float]]
#: Penalty weight per unit of (relative) constraint violation.
PENALTY = 1e6


@dataclass(frozen=True)
class OptimisationResult:
    """The best design found.

    Attributes
    ----------
    design
        ``{key: value}`` of the best design.
    objective
        Its objective value (penalties included, zero when feasible).
    metrics
        Its metrics row.
    evaluations
        Every design evaluated, as a DataFrame.
    scipy
        scipy's ``OptimizeResult``.
    """

    design: dict[str, float]
    objective: float
    metrics: dict[str, Any]
    evaluations: Any
    scipy: Any


def _value(objective: Objective, row: Mapping[str, Any]) -> float:
    if row.get("error_class"):
        return np.inf
    if callable(objective):
        return float(objective(row))
    if objective not in row:
        raise InputError(f"objective {objective!r} is not a metric of the study")
    return float(row[objective])


def _penalty(bounds: Mapping[str, tuple[float | None, float | None]], row) -> float:
    total = 0.0
    for metric, (lo, hi) in bounds.items():
        if metric not in row:
            raise InputError(f"constraint on {metric!r}: not a metric of the study")
        v = float(row[metric])
        if not np.isfinite(v):
            return np.inf
        for bound, sign in ((lo, 1.0), (hi, -1.0)):
            if bound is not None:
                gap = sign * (bound - v)
                if gap > 0:
                    total += gap / max(abs(bound), 1e-12)
    return PENALTY * total


def optimise(
    study: Study,
    objective: Objective,
    constraints: Mapping[str, tuple[float | None, float | None]] | Sequence[Any] = (),
    executor: Any = None,
    workers: int | None = None,
    maxiter: int = 30,
    popsize: int = 10,
    seed: int = 0,
    tol: float = 1e-6,
    polish: bool = False,
) -> OptimisationResult:
    """Minimise ``objective`` (a metric name or ``row -> float``) over the study.

    ``constraints``: ``{metric: (low, high)}`` penalties (either bound may be
    ``None``), or ``scipy.optimize.NonlinearConstraint`` objects whose
    ``fun`` takes the metrics row.
    """
    import pandas as pd
    from scipy.optimize import NonlinearConstraint, differential_evolution

    from ski_pin.studies.executors import run_tasks

    keys = list(study.parameters)
    bounds = [study.parameters[k] for k in keys]
    cache: dict[tuple[float, ...], dict[str, Any]] = {}
    rows: list[dict[str, Any]] = []

    def rows_of(xs: list[np.ndarray]) -> list[dict[str, Any]]:
        todo = {tuple(map(float, x)) for x in xs} - set(cache)
        tasks = [
            Task(len(rows) + i, dict(zip(keys, x)), study.nominal, study.evaluation)
            for i, x in enumerate(sorted(todo))
        ]
        for row in run_tasks(evaluate_task, tasks, executor, workers):
            cache[tuple(float(row[k]) for k in keys)] = row
            rows.append(row)
        return [cache[tuple(map(float, x))] for x in xs]

    penalties: Mapping[str, Any] = (
        constraints if isinstance(constraints, Mapping) else {}
    )
    scipy_constraints = [] if isinstance(constraints, Mapping) else list(constraints)
    for c in scipy_constraints:
        if not isinstance(c, NonlinearConstraint):
            raise InputError(f"a constraint must be a NonlinearConstraint, got {c!r}")

    def score(row: Mapping[str, Any]) -> float:
        return _value(objective, row) + _penalty(penalties, row)

    def mapper(_fn: Callable, xs) -> list[float]:
        return [score(r) for r in rows_of([np.asarray(x) for x in xs])]

    wrapped = [
        NonlinearConstraint(
            lambda x, f=c.fun: f(rows_of([np.asarray(x)])[0]), c.lb, c.ub
        )
        for c in scipy_constraints
    ]
    res = differential_evolution(
        lambda x: score(rows_of([np.asarray(x)])[0]),
        bounds,
        maxiter=maxiter,
        popsize=popsize,
        seed=seed,
        tol=tol,
        polish=polish,
        updating="deferred",
        workers=mapper,
        constraints=wrapped or (),
    )
    best = rows_of([np.asarray(res.x)])[0]
    return OptimisationResult(
        dict(zip(keys, map(float, res.x))),
        float(res.fun),
        best,
        pd.DataFrame(rows),
        res,
    )
