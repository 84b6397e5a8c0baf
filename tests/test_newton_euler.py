"""The recursive formulations (Newton–Euler, composite rigid bodies, the Coriolis matrix's
composites) against the Lagrangian expressions of the core and against Pinocchio, on random
chains (also used by the C tests).
"""

import dataclasses

import casadi as ca
import numpy as np
import pytest
from pin_oracle import Oracle
from random_chains import random_chain

import serialdyn as sd
from serialdyn.geometry import rotations
from serialdyn.mechanics import christoffel, crba, newton_euler, spatial

SEEDS = range(6)


def chain_for(seed):
    """A random chain of 2 to 6 joints, revolute and prismatic, with friction and armature;
    about a third of its axes exact ±x, ±y or ±z (the sparse rotations, and sin(-θ))."""
    rng = np.random.default_rng(seed)
    chain = random_chain(int(rng.integers(2, 7)), rng, friction=True, armature=True)
    joints = []
    for joint in chain.joints:
        if rng.random() < 0.35:
            axis = np.zeros(3)
            axis[rng.integers(3)] = rng.choice([-1.0, 1.0])
            joint = dataclasses.replace(joint, axis=ca.SX(axis))
        joints.append(joint)
    return dataclasses.replace(chain, joints=tuple(joints), name=f"random{seed}", source=f"random chain, seed {seed}")


def without_friction(chain):
    zero = ca.SX(0)
    return dataclasses.replace(chain, joints=tuple(
        dataclasses.replace(j, viscous=zero, coulomb=zero, armature=zero) for j in chain.joints))


def state(rng, n):
    return [rng.uniform(-2.0, 2.0, n) for _ in range(3)]


def evaluate(inputs, expressions, values):
    return [np.array(x) for x in ca.Function("f", inputs, expressions).call(values)]


def assert_close(actual, expected, tol=1e-12):
    scale = max(1.0, float(np.abs(expected).max()))
    np.testing.assert_allclose(actual, expected, rtol=0, atol=tol * scale)


@pytest.mark.parametrize("seed", SEEDS)
def test_recursions_match_the_lagrangian_expressions(seed):
    chain = chain_for(seed)
    eom = sd.derive(chain)
    th, dth, ddth = eom.theta, eom.dtheta, eom.ddtheta
    recursive = [newton_euler.tau(chain, th, dth, ddth), newton_euler.coriolis(chain, th, dth),
                 crba.gravity(chain, th), crba.mass_matrix(chain, th),
                 christoffel.coriolis_matrix(chain, th, dth), newton_euler.coriolis_matrix(chain, th, dth)]
    lagrangian = [eom.tau, eom.coriolis, eom.gravity, eom.I, eom.C, eom.C]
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
    chain = chain_for(seed)
    plain = without_friction(chain)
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
    chain = chain_for(seed)
    oracle = Oracle.from_chain(chain)
    eom = sd.derive(chain)
    th, dth, ddth = eom.theta, eom.dtheta, eom.ddtheta
    ours = [newton_euler.tau(chain, th, dth, ddth), crba.mass_matrix(chain, th), crba.gravity(chain, th),
            newton_euler.coriolis(chain, th, dth), christoffel.coriolis_matrix(chain, th, dth),
            newton_euler.coriolis_matrix(chain, th, dth)]
    rng = np.random.default_rng(11)
    for _ in range(3):
        q, dq, ddq = state(rng, chain.n)
        tau, inertia, gravity, coriolis, C, C_by_jacobian = evaluate([th, dth, ddth], ours, [q, dq, ddq])
        assert_close(C_by_jacobian, oracle.C(q, dq), 1e-10)
        assert_close(tau.reshape(-1), oracle.inverse_dynamics(q, dq, ddq), 1e-10)
        assert_close(inertia, oracle.mass_matrix(q), 1e-10)
        assert_close(gravity.reshape(-1), oracle.gravity(q), 1e-10)
        assert_close(coriolis.reshape(-1), oracle.coriolis(q, dq), 1e-10)
        assert_close(C, oracle.C(q, dq), 1e-10)


@pytest.mark.parametrize("rot", [rotations.rot_x, rotations.rot_y, rotations.rot_z])
def test_the_double_angle_congruence_is_r_s_r_transposed(rot):
    """spatial.congruence by double angles, for a symbolic angle and a float-noise right angle,
    against the products; a signed permutation is left to the products, which cost nothing."""
    q, entries = ca.SX.sym("q"), ca.SX.sym("s", 6)
    S = ca.blockcat([[entries[0], entries[3], entries[4]], [entries[3], entries[1], entries[5]],
                     [entries[4], entries[5], entries[2]]])
    values = [0.7, np.random.default_rng(0).uniform(-1, 1, 6)]
    for R in (rot(q), rot(ca.SX(1.5708))):
        assert spatial.turning_plane(R) is not None
        got, want = evaluate([q, entries], [spatial.congruence(R, S), R @ S @ R.T], values)
        assert_close(got, want, 1e-15)
    assert spatial.turning_plane(rot(ca.SX(np.pi / 2))) is None
    assert spatial.turning_plane(ca.SX(ca.DM(np.linalg.qr(np.random.default_rng(1).normal(size=(3, 3)))[0]))) is None
