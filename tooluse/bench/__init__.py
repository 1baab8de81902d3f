"""Benchmarks: experiments that measure the planner's parts and write results with provenance."""
