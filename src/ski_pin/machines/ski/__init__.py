"""The 12-DOF 2(P-(2PRU-PRPR)-2R) ski simulator (``docs/machine.md``)."""

__all__: list[str] = []
