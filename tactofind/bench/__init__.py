"""Benchmark tables and the one bench layer under them: ``runner`` (units on a pool, the
tables' run and render), ``records`` (the per-scene record store), ``stats`` (mean ± SE, the
Markdown tables), ``provenance`` (commit, versions, machine) and ``threads``."""
