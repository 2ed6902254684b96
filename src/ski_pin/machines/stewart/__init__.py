"""The 6-UPS Stewart-Gough platform, the second machine."""
