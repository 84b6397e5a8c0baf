"""Identification: the equations of motion as linear in the inertial parameters, τ = Y π.
The regressor Y and the energy regressors (regressor), the base parameters β = K π that
the data can determine (base), and their least-squares estimate from measured
trajectories (estimation).

May import: serialdyn.errors, serialdyn.geometry, serialdyn.descriptions, serialdyn.mechanics,
serialdyn.c, serialdyn.notation, serialdyn.evaluation.
"""
