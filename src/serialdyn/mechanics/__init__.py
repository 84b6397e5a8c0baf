"""Mechanics: from a Chain to its symbolic equations of motion. Body twists (kinematics),
inertia dyads and energies (energy), the Euler–Lagrange terms (lagrange), the recursions
that compute them cheaply (crba, christoffel, newton_euler), the regressor τ = Y π of the
inertial parameters (regressor), and the registry of terms (terms) that every surface
consults.

May import: serialdyn.errors, serialdyn.geometry, serialdyn.descriptions.
"""
