"""Random but physical chains for identity and oracle tests."""

import casadi as ca
import numpy as np

from serialdyn.descriptions.chain import Body, Joint, make_chain, validated_body
from serialdyn.descriptions.symbols import Symbols


def random_rotation(rng):
    q = rng.normal(size=4)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def random_inertia(rng, mass):
    """A rigid body's inertia: that of random point masses, so the triangle inequality holds."""
    points = rng.normal(scale=0.2, size=(4, 3))
    weights = rng.uniform(0.1, 1.0, size=4)
    weights *= mass / weights.sum()
    points -= weights @ points / mass
    return sum(w * (p @ p * np.eye(3) - np.outer(p, p)) for w, p in zip(weights, points))


def random_chain(n, rng, prismatic=0.3, friction=False, armature=False):
    """n joints, each revolute or prismatic, with random placements, axes and bodies."""
    symbols = Symbols()
    joints, bodies = [], []
    for i in range(n):
        axis = rng.normal(size=3)
        kind = "prismatic" if rng.random() < prismatic else "revolute"
        joints.append(Joint(
            f"j{i + 1}", kind, ca.SX(random_rotation(rng)), ca.SX(rng.normal(scale=0.4, size=3)),
            ca.SX(axis / np.linalg.norm(axis)),
            ca.SX(rng.uniform(0.1, 1.0) if friction else 0),
            ca.SX(rng.uniform(0.1, 1.0) if friction else 0),
            ca.SX(rng.uniform(0.1, 1.0) if armature else 0),
        ))
        mass = rng.uniform(0.5, 5.0)
        body = Body(mass, rng.normal(scale=0.2, size=3).tolist(), random_inertia(rng, mass).tolist())
        bodies.append(validated_body(body, symbols, f"bodies[{i}]"))
    gravity = ca.SX(rng.normal(size=3) * 3)
    return make_chain(f"random{n}", joints, bodies, gravity, symbols)


def random_state(rng, n, scale=1.0):
    return tuple(rng.uniform(-scale, scale, size=n) for _ in range(3))
