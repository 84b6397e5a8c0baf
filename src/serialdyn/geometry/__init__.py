"""Geometry shared by every stage: rotations and vectors in CasADi SX with exact 0 and ±1.

May import: serialdyn.errors only.
"""
