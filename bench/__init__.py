"""Benchmarks (`make bench`): speed figures printed as a table, ratios against a baseline in the same run."""
