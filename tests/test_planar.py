"""Planar arms against closed forms worked out by hand (not the seed's printed ones)."""

import numpy as np
import pytest

import serialdyn as sd

c, s = np.cos, np.sin


@pytest.fixture(scope="module")
def arm3():
    return sd.derive(sd.planar(3))


@pytest.fixture(scope="module")
def arm2():
    return sd.derive(sd.planar(2))


def values(eom, rng):
    """Random positive parameter values, by name."""
    return {name: rng.uniform(0.5, 2.0) for name in eom.param_names}


def test_planar3_has_the_seeds_symbols(arm3):
    assert arm3.param_names == ("a1", "a2", "a3", "m1", "m2", "m3", "I1", "I2", "I3", "g")


def test_planar2_against_the_textbook_two_link_arm(arm2):
    """Spong's two-link arm with l_ci = a_i / 2."""
    rng = np.random.default_rng(1)
    for _ in range(5):
        p = values(arm2, rng)
        theta, dtheta, ddtheta = (rng.uniform(-2, 2, 2) for _ in range(3))
        a1, a2, m1, m2, I1, I2, g = (p[k] for k in ("a1", "a2", "m1", "m2", "I1", "I2", "g"))
        l1, l2 = a1 / 2, a2 / 2
        q2 = theta[1]
        d11 = m1 * l1**2 + m2 * (a1**2 + l2**2 + 2 * a1 * l2 * c(q2)) + I1 + I2
        d12 = m2 * (l2**2 + a1 * l2 * c(q2)) + I2
        d22 = m2 * l2**2 + I2
        I = np.array([[d11, d12], [d12, d22]])
        hh = -m2 * a1 * l2 * s(q2)
        coriolis = np.array([hh * (2 * dtheta[0] * dtheta[1] + dtheta[1] ** 2), -hh * dtheta[0] ** 2])
        grav = np.array([(m1 * l1 + m2 * a1) * g * c(theta[0]) + m2 * l2 * g * c(theta[0] + q2),
                         m2 * l2 * g * c(theta[0] + q2)])
        np.testing.assert_allclose(arm2.mass_matrix(theta, p), I, rtol=1e-13)
        np.testing.assert_allclose(arm2.evaluate("coriolis", theta=theta, dtheta=dtheta, params=p), coriolis,
                                   rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(arm2.evaluate("gravity", theta=theta, params=p), grav, rtol=1e-13)
        np.testing.assert_allclose(arm2.inverse_dynamics(theta, dtheta, ddtheta, p),
                                   I @ ddtheta + coriolis + grav, rtol=1e-12)


def seed_inertia(p, theta):
    """The seed's 3R generalized inertia, corrected by hand (mass centres at midpoints)."""
    a1, a2, a3, m1, m2, m3, I1, I2, I3 = (p[k] for k in ("a1", "a2", "a3", "m1", "m2", "m3", "I1", "I2", "I3"))
    c2, c3, c23 = c(theta[1]), c(theta[2]), c(theta[1] + theta[2])
    I11 = (I1 + I2 + I3 + m1 * a1**2 / 4 + m2 * (a1**2 + a2**2 / 4 + a1 * a2 * c2)
           + m3 * (a1**2 + a2**2 + a3**2 / 4 + 2 * a1 * a2 * c2 + a1 * a3 * c23 + a2 * a3 * c3))
    I12 = (I2 + I3 + m2 * (a2**2 / 4 + a1 * a2 * c2 / 2)
           + m3 * (a2**2 + a3**2 / 4 + a1 * a2 * c2 + a1 * a3 * c23 / 2 + a2 * a3 * c3))
    I13 = I3 + m3 * (a3**2 / 4 + a1 * a3 * c23 / 2 + a2 * a3 * c3 / 2)
    I22 = I2 + I3 + m2 * a2**2 / 4 + m3 * (a2**2 + a3**2 / 4 + a2 * a3 * c3)
    I23 = I3 + m3 * (a3**2 / 4 + a2 * a3 * c3 / 2)
    I33 = I3 + m3 * a3**2 / 4
    return np.array([[I11, I12, I13], [I12, I22, I23], [I13, I23, I33]])


def seed_kinetic_energy(p, theta, dtheta):
    """T from the seed's mass-centre velocities ċ_i = Σ_{j<i} ω_j E a_j + ½ ω_i E a_i."""
    a = [p["a1"], p["a2"], p["a3"]]
    m = [p["m1"], p["m2"], p["m3"]]
    inertia = [p["I1"], p["I2"], p["I3"]]
    angles, omegas = np.cumsum(theta), np.cumsum(dtheta)
    E_a = [a[i] * np.array([-s(angles[i]), c(angles[i])]) for i in range(3)]
    T = 0.0
    for i in range(3):
        cdot = sum(omegas[j] * E_a[j] for j in range(i)) + 0.5 * omegas[i] * E_a[i]
        T += 0.5 * (m[i] * cdot @ cdot + inertia[i] * omegas[i] ** 2)
    return T


def seed_potential(p, theta):
    a1, a2, a3, m1, m2, m3, g = (p[k] for k in ("a1", "a2", "a3", "m1", "m2", "m3", "g"))
    s1, s12, s123 = s(theta[0]), s(theta[0] + theta[1]), s(sum(theta))
    return g * (m1 * a1 * s1 / 2 + m2 * (a1 * s1 + a2 * s12 / 2) + m3 * (a1 * s1 + a2 * s12 + a3 * s123 / 2))


def seed_gravity(p, theta):
    a1, a2, a3, m1, m2, m3, g = (p[k] for k in ("a1", "a2", "a3", "m1", "m2", "m3", "g"))
    c1, c12, c123 = c(theta[0]), c(theta[0] + theta[1]), c(sum(theta))
    return g * np.array([
        m1 * a1 * c1 / 2 + m2 * (a1 * c1 + a2 * c12 / 2) + m3 * (a1 * c1 + a2 * c12 + a3 * c123 / 2),
        m2 * a2 * c12 / 2 + m3 * (a2 * c12 + a3 * c123 / 2),
        m3 * a3 * c123 / 2,
    ])


def test_planar3_against_the_seeds_example_corrected(arm3):
    rng = np.random.default_rng(3)
    for _ in range(5):
        p = values(arm3, rng)
        theta, dtheta, ddtheta = (rng.uniform(-2, 2, 3) for _ in range(3))
        I = seed_inertia(p, theta)
        np.testing.assert_allclose(arm3.mass_matrix(theta, p), I, rtol=1e-13)
        assert arm3.evaluate("T", theta=theta, dtheta=dtheta, params=p) == pytest.approx(
            seed_kinetic_energy(p, theta, dtheta), rel=1e-13)
        assert arm3.evaluate("V", theta=theta, params=p) == pytest.approx(seed_potential(p, theta), rel=1e-13)
        np.testing.assert_allclose(arm3.evaluate("gravity", theta=theta, params=p), seed_gravity(p, theta), rtol=1e-13)


def test_planar3_rates_terms_against_finite_differences_of_the_closed_form(arm3):
    """h = İθ̇ and γ = [∂(Iθ̇)/∂θ]ᵀθ̇ from the hand-derived I by central differences."""
    rng = np.random.default_rng(4)
    p = values(arm3, rng)
    theta, dtheta, ddtheta = (rng.uniform(-2, 2, 3) for _ in range(3))
    step = 1e-6
    Idot = (seed_inertia(p, theta + step * dtheta) - seed_inertia(p, theta - step * dtheta)) / (2 * step)
    Iprime = np.array([(seed_inertia(p, theta + step * e) - seed_inertia(p, theta - step * e)) @ dtheta / (2 * step)
                       for e in np.eye(3)]).T
    h, gamma = Idot @ dtheta, Iprime.T @ dtheta
    np.testing.assert_allclose(arm3.evaluate("h", theta=theta, dtheta=dtheta, params=p), h, rtol=1e-7)
    np.testing.assert_allclose(arm3.evaluate("gamma", theta=theta, dtheta=dtheta, params=p), gamma, rtol=1e-7, atol=1e-9)
    tau = seed_inertia(p, theta) @ ddtheta + h - gamma / 2 + seed_gravity(p, theta)
    np.testing.assert_allclose(arm3.inverse_dynamics(theta, dtheta, ddtheta, p), tau, rtol=1e-7)


def test_numeric_planar_arm_matches_the_symbolic_one(arm3):
    p = {"a1": 1.0, "a2": 0.8, "a3": 0.5, "m1": 3.0, "m2": 2.0, "m3": 1.0,
         "I1": 0.3, "I2": 0.2, "I3": 0.1, "g": 9.81}
    numeric = sd.derive(sd.planar(lengths=[1.0, 0.8, 0.5], masses=[3.0, 2.0, 1.0], inertias=[0.3, 0.2, 0.1]))
    assert numeric.param_names == ()
    theta, dtheta, ddtheta = np.array([0.3, -0.4, 1.1]), np.array([1.0, 2.0, -0.5]), np.array([0.2, 0.1, 0.3])
    np.testing.assert_allclose(numeric.inverse_dynamics(theta, dtheta, ddtheta),
                               arm3.inverse_dynamics(theta, dtheta, ddtheta, p), rtol=1e-13)


def test_mixed_planar_arm_and_mass_centre_fraction():
    eom = sd.derive(sd.planar(lengths=[1.0, "L"], masses=[1.0, 2.0], inertias=[0.0, 0.0], com=[0.25, 1.0]))
    assert eom.param_names == ("L",)
    theta = np.array([0.0, 0.0])
    # Stretched along X, no rod inertia: I11 = m1 (a1/4)^2 + m2 (a1 + L)^2.
    assert eom.mass_matrix(theta, params=[2.0])[0, 0] == pytest.approx(1.0 / 16 + 2.0 * 9.0)


def test_pendulum_with_friction_and_rotor_inertia():
    """τ = (m a²/4 + I + J) θ̈ + b θ̇ + f sign θ̇ + ½ m g a cos θ, worked by hand."""
    eom = sd.derive(sd.planar(lengths=["a"], masses=["m"], inertias=["I"], gravity="g",
                              viscous=["b"], coulomb=["f"], armature=["J"]))
    rng = np.random.default_rng(9)
    for _ in range(4):
        p = {k: rng.uniform(0.5, 2) for k in eom.param_names}
        q, v, a = (rng.uniform(-2, 2, 1) for _ in range(3))
        expected = ((p["m"] * p["a"] ** 2 / 4 + p["I"] + p["J"]) * a + p["b"] * v + p["f"] * np.sign(v)
                    + 0.5 * p["m"] * p["g"] * p["a"] * np.cos(q))
        np.testing.assert_allclose(eom.inverse_dynamics(q, v, a, p), expected, rtol=1e-13)
        dissipated = v @ eom.evaluate("friction", dtheta=v, params=p)
        assert dissipated == pytest.approx(p["b"] * v[0] ** 2 + p["f"] * abs(v[0]))


def test_numpy_counts_and_arrays_are_taken_as_ints_and_lists():
    """sd.planar(np.int64(2), lengths=np.array([...])) is the planar arm of ints and lists, as
    sd.dh takes numpy columns; a 2-D array is refused on one line."""
    arrays = sd.derive(sd.planar(np.int64(2), lengths=np.array([1.0, 0.8]), masses=np.array([2.0, 1.0]),
                                 inertias=np.array([0.2, 0.1])))
    lists = sd.derive(sd.planar(2, lengths=[1.0, 0.8], masses=[2.0, 1.0], inertias=[0.2, 0.1]))
    x = np.array([0.3, -0.2])
    assert np.array_equal(arrays.inverse_dynamics(x, x, x), lists.inverse_dynamics(x, x, x))
    with pytest.raises(sd.SerialdynError, match=r"^lengths: array\(\[\[0\., 0\.\], \[0\., 0\.\]\]\) is not a list"):
        sd.planar(lengths=np.zeros((2, 2)))
