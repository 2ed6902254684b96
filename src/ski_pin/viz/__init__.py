"""Views: matplotlib figures and self-contained meshcat replays."""

__all__: list[str] = []
