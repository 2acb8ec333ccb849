"""Experiments: train, evaluate, evolve, benchmark. Return data; the CLI draws it."""
