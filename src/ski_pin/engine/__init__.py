"""The engine: closed-chain kinematics, dynamics and compliance of any machine."""

__all__: list[str] = []
