"""Identification of a closed chain from its measurements (docs/identification.md)."""

from ski_pin.identification.calibration import Calibration, calibrate
from ski_pin.identification.compliance import (
    ComplianceIdentification,
    identify_compliance,
)
from ski_pin.identification.excitation import condition_number, excitation
from ski_pin.identification.fit import Identification, identify
from ski_pin.identification.measurements import Measurements

__all__ = [
    "Calibration",
    "ComplianceIdentification",
    "Identification",
    "Measurements",
    "calibrate",
    "condition_number",
    "excitation",
    "identify",
    "identify_compliance",
]
