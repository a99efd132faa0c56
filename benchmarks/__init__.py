"""Benchmarks and reference computations behind ``seatopt bench`` and BENCHMARKS.md."""
