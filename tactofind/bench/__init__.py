"""Benchmark tables and their shared helpers (provenance, mean +- SE, episode loops)."""
