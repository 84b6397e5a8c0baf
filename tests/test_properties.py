"""Property-based tests: the identities hold on any physical chain hypothesis can draw."""

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import serialdyn as sd
from random_chains import random_chain

SETTINGS = settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def chains(draw, max_n=10):
    n = draw(st.integers(1, max_n))
    seed = draw(st.integers(0, 2**32 - 1))
    prismatic = draw(st.sampled_from([0.0, 0.3, 1.0]))
    friction = draw(st.booleans())
    return random_chain(n, np.random.default_rng(seed), prismatic=prismatic, friction=friction, armature=friction)


def state(n, seed):
    rng = np.random.default_rng(seed)
    return tuple(rng.uniform(-2, 2, n) for _ in range(3))


@SETTINGS
@given(chains(), st.integers(0, 1000))
def test_identities_on_random_chains(chain, seed):
    eom = sd.derive(chain)
    theta, dtheta, ddtheta = state(eom.n, seed)
    I = eom.mass_matrix(theta)
    scale = max(1.0, np.abs(I).max())
    np.testing.assert_allclose(I, I.T, atol=1e-12 * scale)
    assert np.linalg.eigvalsh(I).min() > 0
    N = eom.evaluate("Idot", theta=theta, dtheta=dtheta) - 2 * eom.evaluate("C", theta=theta, dtheta=dtheta)
    np.testing.assert_allclose(N, -N.T, atol=1e-10 * max(1.0, np.abs(N).max()))
    T = eom.evaluate("T", theta=theta, dtheta=dtheta)
    assert abs(T - 0.5 * dtheta @ I @ dtheta) <= 1e-11 * max(1.0, T)
    h, gamma = eom.evaluate("h", theta=theta, dtheta=dtheta), eom.evaluate("gamma", theta=theta, dtheta=dtheta)
    np.testing.assert_allclose(eom.evaluate("C", theta=theta, dtheta=dtheta) @ dtheta, h - gamma / 2,
                               atol=1e-10 * max(1.0, np.abs(h).max()))
    tau = eom.inverse_dynamics(theta, dtheta, ddtheta)
    np.testing.assert_allclose(eom.forward_dynamics(theta, dtheta, tau), ddtheta,
                               atol=1e-8 * max(1.0, np.linalg.cond(I) * 1e-4))
    bias = eom.inverse_dynamics(theta, dtheta, np.zeros(eom.n))
    np.testing.assert_allclose(tau - bias, I @ ddtheta, atol=1e-10 * max(1.0, np.abs(tau).max()))


_VALUES = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-5, 5), st.text(max_size=8),
                    st.lists(st.floats(-10, 10), max_size=4), st.none(), st.booleans())
_KEYS = st.sampled_from(["a", "alpha", "d", "theta", "joint", "mass", "com", "inertia", "viscous", "coulomb",
                         "armature", "name", "type", "n", "lengths", "masses", "gravity", "convention", "extra"])


@settings(max_examples=200, deadline=None)
@given(st.dictionaries(_KEYS, _VALUES, max_size=6),
       st.lists(st.dictionaries(_KEYS, _VALUES, max_size=10), max_size=3),
       st.sampled_from(["dh", "planar", None, "urdf"]))
def test_chain_files_raise_only_serialdyn_errors(tmp_path_factory, top, links, kind):
    data = dict(top)
    if kind:
        data["type"] = kind
    if links:
        data["links"] = links
    path = tmp_path_factory.mktemp("fuzz") / "chain.json"
    path.write_text(json.dumps(data))
    try:
        sd.load(path)
    except sd.SerialdynError:
        pass


@settings(max_examples=200, deadline=None)
@given(st.text(max_size=200))
def test_arbitrary_text_files_raise_only_serialdyn_errors(tmp_path_factory, text):
    folder = tmp_path_factory.mktemp("text")
    for suffix in (".toml", ".json"):
        path = folder / f"chain{suffix}"
        path.write_text(text)
        try:
            sd.load(path)
        except sd.SerialdynError:
            pass


_FORMULA_TOKENS = st.sampled_from(["a1", "a2", "m1", "m2", "I1", "g", "c1", "s12", "c2", "theta1", "dtheta2",
                                   "ddtheta1", "sin", "cos", "sqrt", "pi", "0", "1", "2", "0.5", "1/4",
                                   "+", "-", "*", "/", "^", "(", ")", "[", "]", " ", "x", "m2a1", "#", "e9"])


@pytest.fixture(scope="module")
def planar2():
    return sd.derive(sd.planar(2))


@settings(max_examples=300, deadline=None)
@given(st.lists(_FORMULA_TOKENS, max_size=25).map("".join))
def test_formulas_raise_only_serialdyn_errors(planar2, text):
    try:
        report = sd.check(planar2, {"I11": text})
    except sd.SerialdynError:
        return
    assert report.ok + report.wrong == ["I11"]


_NAMES = st.sampled_from(["base", "l1", "l2", "l3", "j1", "j2", ""])
_NUMBERS = st.sampled_from(["0", "1", "-1", "0.5 0 0", "1 0 0", "0 0 1", "nan", "1e400", "x", "", "0 0 0", "1 2"])


@st.composite
def urdf_documents(draw):
    links = draw(st.lists(_NAMES, max_size=4))
    parts = ['<robot name="r">']
    for link in links:
        inertial = draw(st.booleans())
        parts.append(f'<link name="{link}">' + (
            f'<inertial><mass value="{draw(_NUMBERS)}"/><origin xyz="{draw(_NUMBERS)}" rpy="{draw(_NUMBERS)}"/>'
            f'<inertia ixx="{draw(_NUMBERS)}" iyy="{draw(_NUMBERS)}" izz="{draw(_NUMBERS)}" ixy="0" ixz="0" iyz="0"/>'
            "</inertial>" if inertial else "") + "</link>")
    for k in range(draw(st.integers(0, 4))):
        kind = draw(st.sampled_from(["revolute", "continuous", "prismatic", "fixed", "floating", "planar", "ball"]))
        mimic = '<mimic joint="j1"/>' if draw(st.booleans()) and draw(st.booleans()) else ""
        parts.append(f'<joint name="{draw(_NAMES)}{k}" type="{kind}"><parent link="{draw(_NAMES)}"/>'
                     f'<child link="{draw(_NAMES)}"/><origin xyz="{draw(_NUMBERS)}" rpy="{draw(_NUMBERS)}"/>'
                     f'<axis xyz="{draw(_NUMBERS)}"/>{mimic}</joint>')
    parts.append("</robot>")
    text = "".join(parts)
    if draw(st.booleans()):
        cut = draw(st.integers(0, len(text)))
        text = text[:cut]
    return text


@settings(max_examples=300, deadline=None)
@given(urdf_documents(), st.sampled_from([None, "l1", "l2", "l3", "nowhere"]))
def test_urdf_files_raise_only_serialdyn_errors(tmp_path_factory, text, tip):
    path = tmp_path_factory.mktemp("urdf") / "robot.urdf"
    path.write_text(text)
    try:
        chain = sd.from_urdf(path, tip=tip)
    except sd.SerialdynError:
        return
    sd.derive(chain).mass_matrix(np.zeros(chain.n))


@SETTINGS
@given(chains(), st.integers(0, 1000))
def test_newton_euler_and_composite_bodies_agree_with_the_lagrangian(chain, seed):
    import casadi as ca

    from serialdyn.mechanics import crba, newton_euler

    eom = sd.derive(chain)
    theta, dtheta, ddtheta = state(eom.n, seed)
    q, dq, ddq = eom.theta, eom.dtheta, eom.ddtheta
    recursive = ca.Function("r", [q, dq, ddq], [newton_euler.tau(chain, q, dq, ddq), crba.mass_matrix(chain, q),
                                                crba.gravity(chain, q), newton_euler.coriolis(chain, q, dq)])
    tau, I, gravity, coriolis = (np.array(x) for x in recursive(theta, dtheta, ddtheta))
    scale = max(1.0, np.abs(eom.inverse_dynamics(theta, dtheta, ddtheta)).max())
    np.testing.assert_allclose(tau.ravel(), eom.inverse_dynamics(theta, dtheta, ddtheta), atol=1e-11 * scale)
    np.testing.assert_allclose(I, eom.mass_matrix(theta), atol=1e-12 * max(1.0, np.abs(I).max()))
    np.testing.assert_allclose(gravity.ravel(), eom.evaluate("gravity", theta=theta), atol=1e-11 * scale)
    np.testing.assert_allclose(coriolis.ravel(), eom.evaluate("coriolis", theta=theta, dtheta=dtheta),
                               atol=1e-11 * scale)


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("compiled")


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(chains(max_n=6), st.integers(0, 1000))
def test_generated_c_equals_the_python_result(cache, chain, seed):
    eom = sd.derive(chain)
    fast = eom.compile(cache=cache)
    rng = np.random.default_rng(seed)
    theta, dtheta, ddtheta = (rng.uniform(-2, 2, (5, eom.n)) for _ in range(3))
    tau = eom.inverse_dynamics(theta, dtheta, ddtheta)
    np.testing.assert_allclose(fast.inverse_dynamics(theta, dtheta, ddtheta), tau, rtol=1e-12, atol=1e-12 * np.abs(tau).max())
    np.testing.assert_allclose(fast.mass_matrix(theta), eom.mass_matrix(theta), rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(fast.forward_dynamics(theta, dtheta, tau), ddtheta, rtol=1e-8, atol=1e-8)
