"""Gait stages on a :class:`pipeline.Trial`: preprocessing, and the analyses built on it."""
