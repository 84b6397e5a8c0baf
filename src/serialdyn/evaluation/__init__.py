"""Evaluation: numbers from the terms. numpy evaluation through CasADi (numeric), and the
generated C compiled, cached and called from Python (compiled, cache, caller).

May import: serialdyn.errors, serialdyn.geometry, serialdyn.descriptions, serialdyn.mechanics,
serialdyn.c.
"""
