"""Regenerate the committed urdf/ folder from the default parameters."""

import sys
from pathlib import Path

from ski_pin.cli import main

if __name__ == "__main__":
    out = Path(__file__).resolve().parents[1] / "urdf"
    sys.exit(main(["urdf", "--out", str(out), "--force"]))
