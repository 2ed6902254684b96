"""Validation: error measures, the MuJoCo cross-check and the reports."""

__all__: list[str] = []
