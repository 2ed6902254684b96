"""The 6-UPS Stewart-Gough platform, the second machine."""

__all__: list[str] = []
