"""Design studies of the ski simulator: sweeps, tolerances, optimisation.

- :class:`Study`: vary TOML keys of the parameters over ranges and evaluate
  each design's metrics (workspace coverage, actuator peaks, compliance,
  natural frequency, deflection: :mod:`ski_pin.studies.metrics`);
- samplers: :meth:`Study.grid`, :meth:`Study.latin_hypercube`,
  :meth:`Study.saltelli` and :func:`tolerances`;
- executors: serial, local processes, or Dask (:func:`local_cluster`, a
  ``LocalCluster`` on 127.0.0.1 with no dashboard, or a ``distributed.Client``
  on any cluster);
- results as a pandas DataFrame, written to Parquet as they come
  (``resume=``);
- :func:`optimise` (differential evolution through the same executor),
  :func:`sobol_indices` (SALib) and :func:`tolerance_study` (Monte Carlo of
  manufacturing errors).
"""

from ski_pin.studies.executors import local_cluster, run_tasks
from ski_pin.studies.metrics import METRIC_GROUPS, MOTIONS, Evaluation, evaluate
from ski_pin.studies.optimise import OptimisationResult, optimise
from ski_pin.studies.samplers import (
    TOLERANCE_KEYS,
    grid,
    latin_hypercube,
    saltelli,
    tolerances,
)
from ski_pin.studies.sensitivity import sobol_indices
from ski_pin.studies.study import Study, design_id, run_designs
from ski_pin.studies.tolerance import pose_errors, tolerance_study

__all__ = [
    "METRIC_GROUPS",
    "MOTIONS",
    "TOLERANCE_KEYS",
    "Evaluation",
    "OptimisationResult",
    "Study",
    "design_id",
    "evaluate",
    "grid",
    "latin_hypercube",
    "local_cluster",
    "optimise",
    "pose_errors",
    "run_designs",
    "run_tasks",
    "saltelli",
    "sobol_indices",
    "tolerance_study",
    "tolerances",
]
