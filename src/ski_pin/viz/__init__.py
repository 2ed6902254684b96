"""Views: matplotlib figures and self-contained meshcat replays."""
