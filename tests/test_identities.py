"""Physical identities of the derived terms on random chains (revolute and prismatic)."""

import numpy as np
import pytest

import serialdyn as sd
from random_chains import random_chain, random_state

SIZES = [1, 2, 3, 5, 8, 12]


@pytest.fixture(scope="module", params=SIZES, ids=lambda n: f"n{n}")
def eom(request):
    rng = np.random.default_rng(request.param)
    return sd.derive(random_chain(request.param, rng, friction=True, armature=True))


@pytest.fixture
def states(eom):
    rng = np.random.default_rng(100 + eom.n)
    return [random_state(rng, eom.n) for _ in range(3)]


def test_mass_matrix_symmetric_positive_definite(eom, states):
    for theta, _, _ in states:
        I = eom.mass_matrix(theta)
        np.testing.assert_allclose(I, I.T, rtol=0, atol=1e-12 * np.abs(I).max())
        assert np.linalg.eigvalsh(I).min() > 0


def test_Idot_minus_2C_skew_symmetric(eom, states):
    for theta, dtheta, _ in states:
        N = eom.evaluate("Idot", theta=theta, dtheta=dtheta) - 2 * eom.evaluate("C", theta=theta, dtheta=dtheta)
        np.testing.assert_allclose(N, -N.T, atol=1e-11 * max(1, np.abs(N).max()))


def test_Idot_is_the_time_derivative_of_I(eom, states):
    step = 1e-6
    for theta, dtheta, _ in states:
        fd = (eom.mass_matrix(theta + step * dtheta) - eom.mass_matrix(theta - step * dtheta)) / (2 * step)
        np.testing.assert_allclose(eom.evaluate("Idot", theta=theta, dtheta=dtheta), fd, atol=1e-6 * max(1, np.abs(fd).max()))


def test_kinetic_energy_is_the_quadratic_form(eom, states):
    for theta, dtheta, _ in states:
        T = eom.evaluate("T", theta=theta, dtheta=dtheta)
        assert T == pytest.approx(0.5 * dtheta @ eom.mass_matrix(theta) @ dtheta, rel=1e-12)


def test_coriolis_matrix_times_rates_is_h_minus_half_gamma(eom, states):
    for theta, dtheta, _ in states:
        Cdq = eom.evaluate("C", theta=theta, dtheta=dtheta) @ dtheta
        h = eom.evaluate("h", theta=theta, dtheta=dtheta)
        gamma = eom.evaluate("gamma", theta=theta, dtheta=dtheta)
        np.testing.assert_allclose(Cdq, h - gamma / 2, atol=1e-11 * max(1, np.abs(h).max()))
        np.testing.assert_allclose(eom.evaluate("coriolis", theta=theta, dtheta=dtheta), h - gamma / 2,
                                   atol=1e-11 * max(1, np.abs(h).max()))


def test_h_is_Idot_times_rates(eom, states):
    for theta, dtheta, _ in states:
        np.testing.assert_allclose(eom.evaluate("h", theta=theta, dtheta=dtheta),
                                   eom.evaluate("Idot", theta=theta, dtheta=dtheta) @ dtheta, atol=1e-10)


def test_gamma_from_Iprime(eom, states):
    for theta, dtheta, _ in states:
        np.testing.assert_allclose(eom.evaluate("gamma", theta=theta, dtheta=dtheta),
                                   eom.evaluate("Iprime", theta=theta, dtheta=dtheta).T @ dtheta, atol=1e-10)


def test_columns_of_I_are_unit_accelerations(eom, states):
    zero = np.zeros(eom.n)
    for theta, _, _ in states:
        g = eom.evaluate("gravity", theta=theta)
        columns = [eom.inverse_dynamics(theta, zero, e) - g for e in np.eye(eom.n)]
        np.testing.assert_allclose(np.array(columns).T, eom.mass_matrix(theta), atol=1e-10)


def test_gravity_is_the_gradient_of_V(eom, states):
    step = 1e-6
    for theta, _, _ in states:
        fd = [(eom.evaluate("V", theta=theta + step * e) - eom.evaluate("V", theta=theta - step * e)) / (2 * step)
              for e in np.eye(eom.n)]
        np.testing.assert_allclose(eom.evaluate("gravity", theta=theta), fd, atol=1e-6)


def test_friction_is_the_gradient_of_the_dissipation_function(eom, states):
    import casadi as ca

    for _, dtheta, _ in states:
        grad = ca.Function("g", [eom.dtheta], [ca.gradient(eom.D, eom.dtheta)])(dtheta)
        np.testing.assert_allclose(eom.evaluate("friction", dtheta=dtheta), np.array(grad).ravel(), rtol=1e-14)


def test_forward_dynamics_inverts_inverse_dynamics(eom, states):
    for theta, dtheta, ddtheta in states:
        tau = eom.inverse_dynamics(theta, dtheta, ddtheta)
        np.testing.assert_allclose(eom.forward_dynamics(theta, dtheta, tau), ddtheta, atol=1e-9)


def _rk4(eom, x, tau, step):
    n = eom.n

    def f(x):
        return np.concatenate([x[n:], eom.forward_dynamics(x[:n], x[n:], tau)])

    k1 = f(x)
    k2 = f(x + step / 2 * k1)
    k3 = f(x + step / 2 * k2)
    k4 = f(x + step * k3)
    return x + step / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def test_power_balance_along_a_simulated_step(eom, states):
    """d(T + V)/dt = θ̇ᵀ (τ - friction), the derivative by central differences of RK4 steps."""
    step = 1e-4
    n = eom.n
    for theta, dtheta, ddtheta in states[:2]:
        tau = eom.inverse_dynamics(theta, dtheta, ddtheta)
        x = np.concatenate([theta, dtheta])

        def energy(x):
            return eom.evaluate("T", theta=x[:n], dtheta=x[n:]) + eom.evaluate("V", theta=x[:n])

        dEdt = (energy(_rk4(eom, x, tau, step)) - energy(_rk4(eom, x, tau, -step))) / (2 * step)
        power = dtheta @ (tau - eom.evaluate("friction", dtheta=dtheta))
        assert dEdt == pytest.approx(power, rel=1e-6, abs=1e-6)


def test_batched_evaluation_matches_single_states(eom):
    rng = np.random.default_rng(7)
    theta, dtheta, ddtheta = (rng.uniform(-1, 1, size=(4, eom.n)) for _ in range(3))
    tau = eom.inverse_dynamics(theta, dtheta, ddtheta)
    I = eom.mass_matrix(theta)
    assert tau.shape == (4, eom.n) and I.shape == (4, eom.n, eom.n)
    for k in range(4):
        np.testing.assert_allclose(tau[k], eom.inverse_dynamics(theta[k], dtheta[k], ddtheta[k]), rtol=1e-14)
        np.testing.assert_allclose(I[k], eom.mass_matrix(theta[k]), rtol=1e-14)
    T = eom.evaluate("T", theta=theta, dtheta=dtheta)
    assert T.shape == (4,)
