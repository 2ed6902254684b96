"""How the identified model's prediction error falls with noise and excitation length.

The plant is :mod:`ski_pin.validation.plants` (MuJoCo, 13 kg the model is
not told of, drive friction); each excitation is optimised by
:func:`ski_pin.identification.excitation`; the error is the largest over the
actuators of max |predicted - plant| / peak |plant| on a different motion
(one carving turn), with friction. Prints a Markdown table (the one in
docs/identification.md) and, with --json, the numbers.

Usage::

    python scripts/identification_study.py [--quick] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from ski_pin import Leg, carving
from ski_pin.identification import Measurements, excitation, identify
from ski_pin.validation.plants import plant_forces


def run(noises, durations) -> list[dict]:
    leg = Leg("left")
    test = carving(1000.0)
    _, truth = plant_forces(test, noise=0.0)
    rows = []
    for duration in durations:
        traj = excitation(leg, duration=duration, evaluations=40, seed=0)
        for noise in noises:
            noisy, _ = plant_forces(traj, noise=noise)
            m = Measurements.from_arrays(
                traj.time, traj.pose, noisy, leg.actuator_names, smoothing=None
            )
            idf = identify(leg, m)
            err = np.abs(idf.predict(test) - truth).max(0) / np.abs(truth).max(0)
            rows.append(
                {
                    "excitation_s": duration,
                    "noise": noise,
                    "worst_error": float(err.max()),
                    "worst_actuator": leg.actuator_names[int(err.argmax())],
                    "condition_number": idf.condition_number,
                }
            )
            print(f"{duration:g} s, noise {100 * noise:g} %: {100 * err.max():.3g} %",
                  file=sys.stderr)  # fmt: skip
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="two cells only")
    ap.add_argument("--json", default=None, help="also write the rows here")
    args = ap.parse_args(argv)
    noises = (0.005,) if args.quick else (0.001, 0.005, 0.02)
    durations = (6.0, 12.0) if args.quick else (6.0, 12.0, 20.0)
    rows = run(noises, durations)
    print("| excitation | " + " | ".join(f"noise {100 * n:g} %" for n in noises) + " |")
    print("|---|" + "---|" * len(noises))
    for d in durations:
        cells = [r for r in rows if r["excitation_s"] == d]
        text = [
            f"{100 * r['worst_error']:.3g} % ({r['worst_actuator']})" for r in cells
        ]
        print(f"| {d:g} s | " + " | ".join(text) + " |")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
