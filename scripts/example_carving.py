"""Example: actuator forces, reactions and plate deflection of a carving turn.

Run ``python scripts/example_carving.py``; it prints a short summary and
writes ``out/example_carving.html`` (a replay you can open in a browser).
"""

from pathlib import Path

import numpy as np

import ski_pin as sp
from ski_pin.viz.replay import record_html


def main(out_dir: str = "out") -> dict:
    leg = sp.Leg("left")
    turn = sp.carving(rate_hz=200.0)
    load = sp.carving_skier(turn)

    # Closed-form inverse kinematics, then the rigid and the compliant dynamics.
    actuators = leg.inverse_kinematics(turn.pose, turn.time)
    rigid = leg.inverse_dynamics(turn, load=load)
    compliant = leg.inverse_dynamics(turn, load=load, reaction_split="compliant")

    peak_force = np.abs(rigid.actuator_forces).max(axis=0)
    hinge = rigid.reaction("pru_front_hinge").force_world
    sag_mm = 1e3 * np.abs(compliant.end_effector_deflection[:, :3]).max()
    print(
        "peak actuator forces:",
        ", ".join(f"{n} {f:.1f}" for n, f in zip(leg.actuator_names, peak_force)),
        "(N; N m for pitch and steer)",
    )
    print(f"peak front-hinge reaction: {np.linalg.norm(hinge, axis=1).max():.1f} N")
    print(f"peak plate deflection under the skier: {sag_mm:.3f} mm")
    path = Path(out_dir) / "example_carving.html"
    record_html(leg, turn, path, forces=rigid, overwrite=True)
    print(f"replay: {path}")
    return {
        "actuators": actuators,
        "peak_force": peak_force,
        "sag_mm": sag_mm,
        "replay": path,
    }


if __name__ == "__main__":
    main()
