"""Joint centres from markers and the constrained pose filter (thesis ch. 4.4.1)."""
