"""Badly scaled and singular chains keep 1e-10 relative agreement with Pinocchio."""

import numpy as np
import pinocchio as pin
import pytest

from serialdyn.descriptions.files import from_dict
import serialdyn as sd
from random_chains import random_inertia
from test_dh import pinocchio_from_table, relative


def scaled_table(rng, n, mass_range, length_range, convention):
    links = []
    for _ in range(n):
        mass = float(np.exp(rng.uniform(*np.log(mass_range))))
        length = lambda: float(np.exp(rng.uniform(*np.log(length_range)))) * rng.choice([-1, 1])  # noqa: E731
        inertia = random_inertia(rng, mass) * (length_range[1] / 0.2) ** 2 * rng.uniform(0.01, 1)
        links.append({
            "a": length(), "alpha": float(rng.choice([0, np.pi / 2, -np.pi / 2, rng.uniform(-3, 3)])),
            "d": length(), "theta": float(rng.uniform(-3, 3)),
            "joint": "prismatic" if rng.random() < 0.2 else "revolute",
            "mass": mass, "com": [length() * 0.5 for _ in range(3)],
            "inertia": [inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2]],
        })
    return {"type": "dh", "convention": convention, "gravity": [0, 0, -9.81], "links": links}


CASES = [((1e-3, 1e-2), (1e-3, 1e-2)), ((1e2, 1e3), (1.0, 10.0)), ((1e-3, 1e3), (1e-3, 10.0))]


@pytest.mark.parametrize("masses, lengths", CASES, ids=["tiny", "huge", "mixed"])
@pytest.mark.parametrize("convention", ["standard", "modified"])
def test_scaled_chains_against_pinocchio(masses, lengths, convention):
    rng = np.random.default_rng([CASES.index((masses, lengths)), len(convention)])
    table = scaled_table(rng, 6, masses, lengths, convention)
    eom = sd.derive(from_dict(table))
    model = pinocchio_from_table(table)
    data = model.createData()
    configurations = [np.zeros(eom.n), np.full(eom.n, np.pi / 2), rng.uniform(-3, 3, eom.n)]
    for q in configurations:
        v, a = rng.uniform(-2, 2, eom.n), rng.uniform(-2, 2, eom.n)
        assert relative(eom.mass_matrix(q), pin.crba(model, data, q)) < 1e-10
        assert relative(eom.inverse_dynamics(q, v, a), pin.rnea(model, data, q, v, a)) < 1e-10
        assert relative(eom.evaluate("gravity", theta=q), pin.computeGeneralizedGravity(model, data, q)) < 1e-10
        assert relative(eom.evaluate("C", theta=q, dtheta=v), pin.computeCoriolisMatrix(model, data, q, v)) < 1e-10


def test_stretched_planar_arm_is_still_exact():
    """θ = 0: the arm is straight, I is at its most ill-conditioned, and h - γ/2 vanishes at rest."""
    eom = sd.derive(sd.planar(lengths=[1e-3, 10, 1e-3], masses=[1e3, 1e-3, 1e3], inertias=[1e-6, 1e-2, 1e-6]))
    q = np.zeros(3)
    I = eom.mass_matrix(q)
    assert np.linalg.eigvalsh(I).min() > 0
    np.testing.assert_array_equal(eom.evaluate("coriolis", theta=q, dtheta=np.zeros(3)), np.zeros(3))
    tau = eom.inverse_dynamics(q, np.ones(3), np.ones(3))
    # A backward-stable solve loses no more than the condition number says.
    error = np.abs(eom.forward_dynamics(q, np.ones(3), tau) - 1).max()
    assert error < 1e-15 * np.linalg.cond(I)


def test_casadi_batches_keep_a_bounded_number_of_mapped_functions():
    """One mapped casadi.Function per batch size is kept, MAPPED_KEPT at most: a process that
    evaluates ever new sizes does not grow without bound, and evicted sizes still evaluate."""
    from serialdyn.evaluation import numeric
    eom = sd.derive(sd.planar(lengths=[1.0, 0.8], masses=[2.0, 1.0], inertias=[0.2, 0.1]))
    reg = sd.regressor(eom)
    rng = np.random.default_rng(4)
    for count in range(1, 3 * numeric.MAPPED_KEPT):
        theta, dtheta, ddtheta = rng.uniform(-1, 1, (3, count, 2))
        tau = eom.inverse_dynamics(theta, dtheta, ddtheta)
        np.testing.assert_allclose(tau[-1], eom.inverse_dynamics(theta[-1], dtheta[-1], ddtheta[-1]), rtol=1e-12)
        np.testing.assert_allclose(reg.evaluate(theta, dtheta, ddtheta)[-2:] @ reg.values, tau[-1], rtol=1e-10, atol=1e-12)
    assert len(eom.evaluator._mapped) <= numeric.MAPPED_KEPT
    assert all(len(e._mapped) <= numeric.MAPPED_KEPT for e in reg._evaluators.values())
    theta = rng.uniform(-1, 1, (1, 2))    # the first size again, dropped long ago
    np.testing.assert_allclose(eom.inverse_dynamics(theta, theta, theta)[0], eom.inverse_dynamics(theta[0], theta[0], theta[0]))
