"""Benchmarks and their baselines: each times stewart_opt against the strongest script a user
would write (numpy, scipy, pymoo) in one run and prints the ratios; `performance_page` renders
docs/performance.md's tables from the reports.

Imports from `model`, `nlp`, `study` and `certify`; only the command line imports it.
"""
