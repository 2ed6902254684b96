"""Machines built on the engine: the ski simulator and the Stewart platform."""

__all__: list[str] = []
