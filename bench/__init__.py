"""Benchmarks (`wireclear bench`): one module per benchmark, each printing medians and p95 and
ratios measured in the same run. May import every other package."""
