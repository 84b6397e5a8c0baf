"""The recursive formulations (Newton–Euler, composite rigid bodies) against the Lagrangian
expressions of the core and against Pinocchio, on random chains (also used by the C tests).
"""

import casadi as ca
import numpy as np
import pytest
from pin_oracle import Oracle

import serialdyn as sd
from serialdyn import crba, newton_euler
from serialdyn.chain import Joint, make_chain, validated_body
from serialdyn.spatial import constant_matrix, rpy
from serialdyn.symbols import Symbols

SEEDS = range(6)


def random_inertia(rng, scale=1.0):
    """A physical centroidal inertia: principal moments that obey the triangle inequality."""
    rotation, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    moments = scale * rng.uniform(0.5, 1.0, 3)
    inertia = rotation @ np.diag(moments) @ rotation.T
    return (inertia + inertia.T) / 2


def random_chain(seed, n=None, friction=True):
    """Revolute and prismatic joints with random placements, axes (some exact ±x, ±y, ±z),
    masses, mass centres, inertias, viscous and Coulomb friction and armature (zero when not
    ``friction``: the same seed gives the same chain otherwise)."""
    rng = np.random.default_rng(seed)
    n = n or int(rng.integers(2, 7))
    symbols, joints, bodies = Symbols(), [], []
    for k in range(n):
        if rng.random() < 0.4:
            axis = np.zeros(3)
            axis[rng.integers(3)] = rng.choice([-1.0, 1.0])
        else:
            axis = rng.normal(size=3)
            axis /= np.linalg.norm(axis)
        extras = [ca.SX(float(x) if friction else 0.0) for x in rng.uniform(0.0, 0.5, 3)]
        joints.append(Joint(
            f"j{k + 1}", "prismatic" if rng.random() < 0.3 else "revolute",
            rpy(*(ca.SX(float(a)) for a in rng.uniform(-np.pi, np.pi, 3))),
            constant_matrix(rng.uniform(-0.4, 0.4, (3, 1))), constant_matrix(axis.reshape(3, 1)), *extras))
        body = sd.Body(float(rng.uniform(0.5, 3.0)), rng.uniform(-0.2, 0.2, 3).tolist(),
                       random_inertia(rng, 0.05).tolist())
        bodies.append(validated_body(body, symbols, f"bodies[{k}]"))
    gravity = constant_matrix(rng.normal(scale=5.0, size=(3, 1)))
    return make_chain(f"random{seed}", joints, bodies, gravity, symbols, source=f"random chain, seed {seed}")


def state(rng, n):
    return [rng.uniform(-2.0, 2.0, n) for _ in range(3)]


def evaluate(inputs, expressions, values):
    return [np.array(x) for x in ca.Function("f", inputs, expressions).call(values)]


def assert_close(actual, expected, tol=1e-12):
    scale = max(1.0, float(np.abs(expected).max()))
    np.testing.assert_allclose(actual, expected, rtol=0, atol=tol * scale)


@pytest.mark.parametrize("seed", SEEDS)
def test_recursions_match_the_lagrangian_expressions(seed):
    chain = random_chain(seed)
    eom = sd.derive(chain)
    th, dth, ddth = eom.theta, eom.dtheta, eom.ddtheta
    recursive = [newton_euler.tau(chain, th, dth, ddth), newton_euler.coriolis(chain, th, dth),
                 newton_euler.gravity(chain, th), crba.gravity(chain, th), crba.mass_matrix(chain, th),
                 newton_euler.bias(chain, th, dth), newton_euler.coriolis_matrix(chain, th, dth)]
    lagrangian = [eom.tau, eom.coriolis, eom.gravity, eom.gravity, eom.I, eom.bias, eom.C]
    rng = np.random.default_rng(100 + seed)
    for _ in range(5):
        values = state(rng, chain.n)
        for got, want in zip(evaluate([th, dth, ddth], recursive, values),
                             evaluate([th, dth, ddth], lagrangian, values)):
            assert_close(got, want)


def test_recursions_match_the_lagrangian_expressions_symbolically():
    """The seed's planar arm with every length, mass and inertia a symbol, and g."""
    chain = sd.planar(3)
    eom = sd.derive(chain)
    th, dth, ddth, p = eom.theta, eom.dtheta, eom.ddtheta, eom.params
    difference = ca.vertcat(ca.vec(crba.mass_matrix(chain, th) - eom.I),
                            newton_euler.tau(chain, th, dth, ddth) - eom.tau,
                            crba.gravity(chain, th) - eom.gravity)
    rng = np.random.default_rng(3)
    for _ in range(5):
        values = state(rng, 3) + [rng.uniform(0.5, 2.0, p.shape[0])]
        assert np.abs(evaluate([th, dth, ddth, p], [difference], values)[0]).max() < 1e-12


@pytest.mark.parametrize("seed", SEEDS)
def test_friction_and_armature_enter_tau_and_I_as_the_lagrangian_says(seed):
    chain, plain = random_chain(seed), random_chain(seed, friction=False)
    eom = sd.derive(chain)
    th, dth, ddth = eom.theta, eom.dtheta, eom.ddtheta
    b, f, J = (np.array([float(getattr(j, key)) for j in chain.joints]) for key in ("viscous", "coulomb", "armature"))
    q, dq, ddq = state(np.random.default_rng(seed), chain.n)
    extra, inertia = evaluate([th, dth, ddth], [
        newton_euler.tau(chain, th, dth, ddth) - newton_euler.tau(plain, th, dth, ddth),
        crba.mass_matrix(chain, th) - crba.mass_matrix(plain, th)], [q, dq, ddq])
    assert_close(extra.reshape(-1), b * dq + f * np.sign(dq) + J * ddq)
    assert_close(inertia, np.diag(J))


@pytest.mark.parametrize("seed", SEEDS)
def test_recursions_match_pinocchio(seed):
    chain = random_chain(seed)
    oracle = Oracle.from_chain(chain)
    eom = sd.derive(chain)
    th, dth, ddth = eom.theta, eom.dtheta, eom.ddtheta
    ours = [newton_euler.tau(chain, th, dth, ddth), crba.mass_matrix(chain, th), crba.gravity(chain, th),
            newton_euler.coriolis(chain, th, dth), newton_euler.coriolis_matrix(chain, th, dth)]
    rng = np.random.default_rng(11)
    for _ in range(3):
        q, dq, ddq = state(rng, chain.n)
        tau, inertia, gravity, coriolis, C = evaluate([th, dth, ddth], ours, [q, dq, ddq])
        assert_close(tau.reshape(-1), oracle.inverse_dynamics(q, dq, ddq), 1e-10)
        assert_close(inertia, oracle.mass_matrix(q), 1e-10)
        assert_close(gravity.reshape(-1), oracle.gravity(q), 1e-10)
        assert_close(coriolis.reshape(-1), oracle.coriolis(q, dq), 1e-10)
        assert_close(C, oracle.C(q, dq), 1e-10)
