"""Every validation rule of the descriptions and the numeric inputs, with its message."""

import json

import casadi as ca
import numpy as np
import pytest

import serialdyn as sd

ROW = {"a": 0.1, "alpha": 0, "d": 0, "theta": 0}
BODY = sd.Body(1.0, [0, 0, 0], [0.1, 0.1, 0.1, 0, 0, 0])


def raises(match):
    return pytest.raises(sd.SerialdynError, match=match)


def test_error_is_a_value_error():
    assert issubclass(sd.SerialdynError, ValueError)


@pytest.mark.parametrize("mass, message", [
    (-1.0, r"bodies\[0\]\.mass: -1\.0 is not a mass; expected a number >= 0"),
    (float("nan"), r"bodies\[0\]\.mass: nan is not finite"),
    (float("inf"), r"bodies\[0\]\.mass: inf is not finite"),
    ([1.0], r"bodies\[0\]\.mass: \[1\.0\] is not a parameter; expected a number, a name or a casadi\.SX"),
    (True, r"bodies\[0\]\.mass: True is not a parameter"),
])
def test_bad_masses(mass, message):
    with raises(message):
        sd.dh([ROW], bodies=[sd.Body(mass, [0, 0, 0], [0.1, 0.1, 0.1, 0, 0, 0])])


@pytest.mark.parametrize("inertia, message", [
    ([[1, 0.5, 0], [0, 1, 0], [0, 0, 1]], r"bodies\[0\]\.inertia: entries \[0\]\[1\] = 0\.5 and \[1\]\[0\] = 0 differ; expected a symmetric"),
    ([1, 1, -1, 0, 0, 0], r"bodies\[0\]\.inertia: principal moments .* include a negative one"),
    ([1, 2], r"bodies\[0\]\.inertia: \[1, 2\] is not a 3x3 matrix; expected 3 rows of 3 or the six entries"),
    ([[1, 0], [0, 1], [0, 0]], r"bodies\[0\]\.inertia\[0\]: \[1, 0\] has 2 entries; expected 3"),
])
def test_bad_inertias(inertia, message):
    with raises(message):
        sd.dh([ROW], bodies=[sd.Body(1.0, [0, 0, 0], inertia)])


def test_massless_bodies_load_with_or_without_rotational_inertia():
    # A motor rotor lumped into a link (roboticstoolbox's PUMA 560 link 1) is m = 0, I != 0.
    chain = sd.dh([ROW, ROW], bodies=[sd.Body(0.0, [0, 0, 0], [0, 0, 0, 0, 0, 0]), BODY])
    assert float(chain.bodies[0].mass) == 0.0
    with pytest.warns(sd.PhysicalConsistencyWarning, match=r"moments \[0\.0, 0\.0, 0\.35\]"):
        chain = sd.dh([ROW, ROW], bodies=[sd.Body(0.0, [0, 0, 0], [0, 0.35, 0, 0, 0, 0]), BODY])
    assert float(chain.bodies[0].inertia[1, 1]) == 0.35


def test_triangle_inequality_warns_and_strict_raises():
    broken = sd.Body(1.0, [0, 0, 0], [1, 1, 3, 0, 0, 0])
    with pytest.warns(sd.PhysicalConsistencyWarning, match=r"bodies\[0\]\.inertia: principal moments \[1\.0, 1\.0, 3\.0\] violate the triangle inequality"):
        sd.dh([ROW], bodies=[broken])
    with raises(r"bodies\[0\]\.inertia: principal moments .* violate the triangle inequality .*strict=True"):
        sd.dh([ROW], bodies=[broken], strict=True)
    assert issubclass(sd.PhysicalConsistencyWarning, UserWarning)


def test_round_off_asymmetry_is_accepted_and_removed():
    chain = sd.dh([ROW], bodies=[sd.Body(1.0, [0, 0, 0], [[0.1, 1e-19, 0], [0, 0.1, 0], [0, 0, 0.1]])])
    inertia = chain.bodies[0].inertia
    assert float(inertia[0, 1]) == float(inertia[1, 0]) == 0.5e-19


def test_symbolic_inertia_must_still_be_symmetric():
    with raises(r"expected a symmetric matrix"):
        sd.dh([ROW], bodies=[sd.Body(1.0, [0, 0, 0], [["Ixx", "Ixy", 0], [0, "Iyy", 0], [0, 0, "Izz"]])])


def test_bad_com():
    with raises(r"bodies\[0\]\.com: \[0, 0\] has 2 entries; expected 3"):
        sd.dh([ROW], bodies=[sd.Body(1.0, [0, 0], [0.1, 0.1, 0.1, 0, 0, 0])])


@pytest.mark.parametrize("rows, message", [
    ([], r"rows: \[\] is not a DH table; expected a non-empty list"),
    ([{"a": 0, "alpha": 0, "d": 0}], r"rows\[0\]: keys .* lack \['theta'\]"),
    ([{**ROW, "offset": 1}], r"rows\[0\]: keys .* have unknown \['offset'\]"),
    ([{**ROW, "joint": "spherical"}], r"rows\[0\]\.joint: 'spherical' is not a joint type; expected one of \('revolute', 'prismatic'\)"),
    ([{**ROW, "viscous": -1}], r"rows\[0\]\.viscous: -1\.0 is negative; expected a number >= 0"),
    ([[0, 0, 0, 0]], r"rows\[0\]: \[0, 0, 0, 0\] is not a mapping"),
    ([{**ROW, "a": "2 +"}], r"rows\[0\]\.a: '2 \+' is not a number, a name or an arithmetic expression"),
    ([{**ROW, "a": "sqrt(2)"}], r"rows\[0\]\.a: 'sqrt\(2\)' uses 'sqrt\(2\)'; expected numbers, names, pi"),
    ([{**ROW, "a": "theta1"}], r"rows\[0\]\.a: 'theta1' is not usable as a parameter name"),
    ([{**ROW, "a": "1e400"}], r"rows\[0\]\.a: '1e400' is not finite"),
    ([{**ROW, "d": "0/0"}], r"rows\[0\]\.d: '0/0' is not finite"),
])
def test_bad_dh_rows(rows, message):
    with raises(message):
        sd.dh(rows, bodies=[BODY] * len(rows))


def test_bad_convention_and_body_count():
    with raises(r"convention: 'craig' is unknown; expected one of \('standard', 'modified'\)"):
        sd.dh([ROW], convention="craig", bodies=[BODY])
    with raises(r"bodies: .* does not match the 2 rows; expected one sd\.Body per row"):
        sd.dh([ROW, ROW], bodies=[BODY])
    with raises(r"bodies\[0\]: 3 is not a Body"):
        sd.dh([ROW], bodies=[3])


def test_bad_gravity_and_base():
    with raises(r"gravity: \[0, 0\] has 2 entries; expected 3"):
        sd.dh([ROW], bodies=[BODY], gravity=[0, 0])
    with raises(r"base: .* is not a 4x4 transform"):
        sd.dh([ROW], bodies=[BODY], base=[[1, 0, 0]])


def test_duplicate_names_and_mixed_symbols():
    with raises(r"joints\[1\]\.name: 'shoulder' is used twice"):
        sd.dh([{**ROW, "name": "shoulder"}, {**ROW, "name": "shoulder"}], bodies=[BODY, BODY])
    with raises(r"two different symbols are both named 'm'"):
        sd.dh([ROW, ROW], bodies=[sd.Body(ca.SX.sym("m"), [0, 0, 0], [0, 0, 0, 0, 0, 0]),
                                  sd.Body(ca.SX.sym("m"), [0, 0, 0], [0, 0, 0, 0, 0, 0])])
    with raises(r"is a casadi\.MX; expected a casadi\.SX"):
        sd.dh([{**ROW, "a": ca.MX.sym("a")}], bodies=[BODY])
    with raises(r"has shape \(2, 1\); expected a scalar"):
        sd.dh([{**ROW, "a": ca.SX.sym("a", 2)}], bodies=[BODY])


def test_same_name_is_the_same_symbol():
    chain = sd.dh([{**ROW, "a": "L"}, {**ROW, "a": "L"}], bodies=[BODY, BODY])
    assert chain.param_names == ("L",)


@pytest.mark.parametrize("kwargs, message", [
    ({"n": 0}, r"n: 0 is not a number of links; expected an integer from 1 to 1000"),
    ({"n": 2.5}, r"n: 2\.5 is not a number of links"),
    ({"n": 10**9}, r"n: 1000000000 is not a number of links; expected an integer from 1 to 1000"),
    ({}, r"n: None was given and no lists"),
    ({"n": 3, "lengths": [1, 2]}, r"lengths: 2 entries for 3 links; expected 3"),
    ({"lengths": [1, 2], "masses": [1, 2, 3]}, r"masses: 3 entries for 2 links"),
    ({"n": 2, "masses": [1, -2]}, r"bodies\[1\]\.mass: -2\.0 is not a mass"),
    ({"n": 2, "com": [0.5]}, r"com: 1 entries for 2 links"),
    ({"n": 2, "viscous": [0.1, -0.1]}, r"viscous\[1\]: -0\.1 is negative"),
    ({"n": 2, "coulomb": 0.3}, r"coulomb: 0\.3 is not a list; expected 2 values"),
])
def test_bad_planar_arguments(kwargs, message):
    with raises(message):
        sd.planar(**kwargs)


def test_derive_needs_a_chain():
    with raises(r"chain: 'robot\.urdf' is not a serialdyn\.Chain"):
        sd.derive("robot.urdf")


@pytest.fixture(scope="module")
def arm():
    return sd.derive(sd.planar(lengths=[1, 1], masses=[1, 1], inertias=[0.1, 0.1]))


@pytest.mark.parametrize("call, message", [
    (lambda e: e.mass_matrix([0, 0, 0]), r"theta: shape \(3,\); expected \(2,\) or \(N, 2\)"),
    (lambda e: e.mass_matrix([[0, 0, 0]]), r"theta: shape \(1, 3\); expected \(2,\) or \(N, 2\)"),
    (lambda e: e.mass_matrix(["a", "b"]), r"theta: \['a', 'b'\] is not numeric"),
    (lambda e: e.mass_matrix([0, np.nan]), r"theta: .* holds NaN or infinity"),
    (lambda e: e.mass_matrix([0, 1j]), r"theta: \[0, 1j\] is not numeric; expected an array of 2 floats"),
    (lambda e: e.mass_matrix(np.array([0, 1], dtype=object)), r"theta: .* is not numeric"),
    (lambda e: e.inverse_dynamics(np.zeros((3, 2)), np.zeros((4, 2)), np.zeros((3, 2))),
     r"dtheta: 4 states where the other inputs have 3"),
    (lambda e: e.mass_matrix([0, 0], params=[1.0]), r"params: .* given, but the chain has no symbolic parameters"),
    (lambda e: e.evaluate("M2", theta=[0, 0]), r"name: 'M2' is not a term"),
    (lambda e: e.function("inertia"), r"name: 'inertia' is not a term"),
])
def test_bad_numeric_inputs(arm, call, message):
    with raises(message):
        call(arm)


def test_bad_params():
    eom = sd.derive(sd.planar(2))
    with raises(r"params: missing; the chain has symbols"):
        eom.mass_matrix([0, 0])
    with raises(r"params: 2 values; expected 7"):
        eom.mass_matrix([0, 0], params=[1, 2])
    with raises(r"params: unknown names \['mass'\], missing"):
        eom.mass_matrix([0, 0], params={"mass": 1})


@pytest.mark.parametrize("content, suffix, message", [
    ("not = [valid", ".toml", r"x\.toml: not valid TOML"),
    ("{", ".json", r"x\.json: not valid JSON"),
    ('type = "spatial"', ".toml", r"type: 'spatial' is not a chain type; expected 'dh' or 'planar'"),
    ('type = "planar"\nn = 2\nlinks = 3', ".toml", r"file: unknown keys \['links'\]"),
    ('type = "dh"', ".toml", r"links: None; expected a non-empty list"),
    ('type = "dh"\n[[links]]\na = 0', ".toml", r"links\[0\]\.mass: missing"),
    (json.dumps([1, 2]), ".json", r"file: top level is \[1, 2\]"),
    ("", ".yaml", r"path: '.*x\.yaml' has suffix '\.yaml'; expected \.toml, \.json, \.urdf or \.xml \(MJCF\)"),
])
def test_bad_files(tmp_path, content, suffix, message):
    path = tmp_path / f"x{suffix}"
    path.write_text(content)
    with raises(message):
        sd.load(path)


def test_urdf_options_on_other_files(tmp_path):
    path = tmp_path / "arm.toml"
    path.write_text('type = "planar"\nn = 2\n')
    with raises(r"tip: 'link2' given for arm\.toml; expected it only with a \.urdf"):
        sd.load(path, tip="link2")
    with raises(r"snap: 0\.001 given for arm\.toml"):
        sd.load(path, snap=1e-3)


def test_missing_file(tmp_path):
    with raises(r"cannot be read"):
        sd.load(tmp_path / "absent.toml")


def test_bad_entry_names():
    eom = sd.derive(sd.planar(2))
    from serialdyn.notation.entries import entry

    with raises(r"name: 'I3' is ambiguous|name: 'I3' is not an entry"):
        entry(eom, "I3")
    with raises(r"name: 'h3' is not an entry of h, which is 2x1"):
        entry(eom, "h3")
    with raises(r"name: 'I\[1,3\]' is not an entry of I"):
        entry(eom, "I[1,3]")
    with raises(r"name: 'q1' is not a term or entry"):
        entry(eom, "q1")


def test_entry_names_of_a_one_joint_chain():
    """n = 1: I is still a matrix (I11, I[1,1]) and h a vector (h1), though both are 1x1."""
    from serialdyn.notation.entries import entry_names, parse

    eom = sd.derive(sd.planar(1))
    assert parse(eom, "I11") == ("I", 0, 0) and parse(eom, "I[1,1]") == ("I", 0, 0)
    assert parse(eom, "h1") == ("h", 0, 0)
    assert entry_names(eom, "I") == ["I[1,1]"] and entry_names(eom, "h") == ["h1"]
    assert entry_names(eom, "T") == ["T"]
    assert sd.check(eom, {"I11": "I1 + 1/4 m1 a1^2"}).ok == ["I11"]
