"""Identification: the equations of motion as linear in the inertial parameters, τ = Y π.
sd.regressor and sd.Regressor (model; Y itself and the energy regressors are built by
mechanics.regressor, so that the C generator can emit them too), the base parameters
β = K π that data can determine (base; symbolic: K exact in symbolic lengths), and their
least-squares estimate from measured trajectories (estimation; energy: without accelerations,
by the energy theorem); stacking evaluates at N states.

May import: serialdyn.errors, serialdyn.geometry, serialdyn.descriptions, serialdyn.mechanics,
serialdyn.c, serialdyn.notation, serialdyn.evaluation.
"""
