"""Sobol sensitivity indices of a study's metrics, with SALib."""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

from ski_pin.exceptions import InputError
from ski_pin.studies.samplers import salib_problem

__all__ = ["sobol_indices"]


def sobol_indices(
    parameters: Mapping[str, tuple[float, float]],
    results,
    metrics: Sequence[str],
):
    """First-order and total Sobol indices of each metric on each parameter.

    ``results`` must come from the designs of
    :func:`ski_pin.studies.samplers.saltelli` on the same ``parameters``, in
    their order (the ``sample_index`` column). Returns a DataFrame with
    ``metric, parameter, S1, S1_conf, ST, ST_conf``.
    """
    import pandas as pd
    from SALib.analyze import sobol

    problem = salib_problem(parameters)
    d = problem["num_vars"]
    df = results.sort_values("sample_index")
    n_rows = len(df)
    if n_rows % (d + 2):
        raise InputError(
            f"{n_rows} results are not a Saltelli sample of {d} parameters "
            f"(a multiple of d + 2 = {d + 2}); run the study on saltelli(...)"
        )
    out = []
    for m in metrics:
        if m not in df:
            raise InputError(f"no metric {m!r} in the results")
        y = df[m].to_numpy(dtype=float)
        bad = np.flatnonzero(~np.isfinite(y) | (df["error_class"] != "").to_numpy())
        if bad.size:
            raise InputError(
                f"metric {m!r}: {bad.size} designs have no value (first: sample "
                f"{int(df['sample_index'].iloc[bad[0]])}); Sobol indices need all"
            )
        if np.ptp(y) <= 1e-12 * max(1.0, float(np.abs(y).max())):
            # No variance to apportion: every index is zero, and said so.
            for name in problem["names"]:
                out.append(
                    {"metric": m, "parameter": name, "S1": 0.0, "S1_conf": 0.0,
                     "ST": 0.0, "ST_conf": 0.0,
                     "note": "constant over the designs: no variance"}
                )  # fmt: skip
            continue
        res = sobol.analyze(problem, y, calc_second_order=False, print_to_console=False)
        for k, name in enumerate(problem["names"]):
            out.append(
                {
                    "metric": m,
                    "parameter": name,
                    "S1": float(res["S1"][k]),
                    "S1_conf": float(res["S1_conf"][k]),
                    "ST": float(res["ST"][k]),
                    "ST_conf": float(res["ST_conf"][k]),
                    "note": "",
                }
            )
    return pd.DataFrame(out)
