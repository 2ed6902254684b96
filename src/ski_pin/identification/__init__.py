"""Identification of a closed chain from its measurements (docs/identification.md)."""
