"""Notation: the terms as people write them. Exact conversion to SymPy (to_sympy), textbook
LaTeX and plain text (printing), entry names (entries), and reading and checking formulas
that people type (formula, checking).

May import: serialdyn.errors, serialdyn.geometry, serialdyn.descriptions, serialdyn.mechanics.
"""
