"""Every validation rule of the descriptions and the numeric inputs, with its message."""

import json
import sys
from pathlib import Path
import time

import casadi as ca
import numpy as np
import pytest

import serialdyn as sd
from serialdyn.descriptions.symbols import MAGNITUDE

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
    with pytest.warns(sd.PhysicalConsistencyWarning,
                      match=r"bodies\[0\]\.inertia: principal moments \[1\.0, 1\.0, 3\.0\] violate the triangle inequality "
                            r"of a rigid body: the largest, 3\.0, exceeds the sum of the other two, 2\.0") as caught:
        sd.dh([ROW], bodies=[broken])
    assert caught[0].filename == __file__, "the warning points at the user's call"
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
    ([{**ROW, "a": 1e51}], r"rows\[0\]\.a: 1e\+51 is beyond ±1e\+50; expected a finite number of magnitude at most 1e\+50"),
    ([{**ROW, "a": "1e49 * 100"}], r"rows\[0\]\.a: '1e49 \* 100' is beyond ±1e\+50"),
    ([{**ROW, "d": 10**5000}], r"rows\[0\]\.d: an integer of thousands of digits is beyond ±1e\+50"),
    ([{**ROW, "a": "ᵃ"}], r"rows\[0\]\.a: 'ᵃ' contains 'ᵃ' \(U\+1D43\); expected ASCII names and numbers"),
    ([{**ROW, "a": "2 * α"}], r"rows\[0\]\.a: '2 \* α' contains 'α' \(U\+03B1\)"),
    ([{**ROW, "a": "True + 1"}], r"rows\[0\]\.a: 'True \+ 1' uses 'True'"),
    ([{**ROW, "a": "NaN"}], r"rows\[0\]\.a: 'NaN' is not finite; expected a finite number"),
    ([{**ROW, "a": "-inf"}], r"rows\[0\]\.a: 'inf' is not finite"),
    ([{**ROW, "name": 3}], r"rows\[0\]\.name: 3 is not a joint name; expected a non-empty string"),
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


def transform(rotation, translation=(0, 0, 0)):
    out = np.eye(4, dtype=object)
    out[:3, :3], out[:3, 3] = rotation, translation
    return out.tolist()


@pytest.mark.parametrize("base, message", [
    (transform(2 * np.eye(3)), r"base: rotation \[\[2\.0, 0\.0, 0\.0\].* is not orthonormal \(max \|RᵀR - 1\| = 3\); "
                                r"expected a rotation, orthonormal to 1e-09"),
    (np.zeros((4, 4)), r"base\[3\]: .* is not the bottom row of a rigid transform; expected \[0, 0, 0, 1\]"),
    (np.eye(4) + np.diag([0, 0, 0, 1.0]), r"base\[3\]: .* expected \[0, 0, 0, 1\]"),
    ([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0.5, 1]], r"base\[3\]: "),
    (transform(np.diag([1, 1, -1])), r"base: rotation .* has determinant -1, a reflection; expected a rotation \(det \+1\)"),
    (transform([[0.7071, -0.7071, 0], [0.7071, 0.7071, 0], [0, 0, 1]]), r"is not orthonormal \(max \|RᵀR - 1\| = 1\.9e-05\)"),
    (transform([["c", 0, 0], [0, 1, 0], [0, 0, 1]]), r"base: rotation \[\['c', 0\.0, 0\.0\], .* holds symbols; expected numbers"),
])
def test_base_is_a_rigid_transform(base, message):
    with raises(message):
        sd.dh([ROW], bodies=[BODY], base=base)


def test_rigid_bases_load():
    """Rotations computed in double precision, and symbolic translations."""
    c, s = np.cos(0.3), np.sin(0.3)
    sd.dh([ROW], bodies=[BODY], base=transform([[c, -s, 0], [s, c, 0], [0, 0, 1]], ("h", 0, 1.5)))
    sd.dh([ROW], bodies=[BODY], base=transform([[0.7071067812, -0.7071067812, 0], [0.7071067812, 0.7071067812, 0], [0, 0, 1]]))


def test_dh_lengths_keep_their_signs():
    chain = sd.dh([{**ROW, "a": -0.25, "d": -0.5}, ROW], bodies=[BODY, BODY])
    assert np.array(ca.DM(chain.joints[1].translation)).reshape(3).tolist() == [-0.25, 0.0, -0.5]


def test_numbers_up_to_the_magnitude_bound_give_finite_dynamics():
    big = MAGNITUDE
    planar = sd.planar(lengths=[big] * 3, masses=[big] * 3, inertias=[big] * 3, viscous=[big] * 3,
                       armature=[big] * 3, gravity=big)
    rows = [{"a": big, "alpha": 0.4 * k, "d": -big, "theta": 0, "joint": ("revolute", "prismatic")[k % 2],
             "viscous": big, "coulomb": big, "armature": big} for k in range(6)]
    bodies = [sd.Body(big, [big, -big, big], [big, big, big, 0, 0, 0])] * 6
    spatial = sd.dh(rows, bodies=bodies, gravity=[big, -big, big])
    rng = np.random.default_rng(3)
    for chain in (planar, spatial):
        eom = sd.derive(chain)
        q, v, a = (rng.uniform(-1e3, 1e3, eom.n) for _ in range(3))
        for value in (eom.mass_matrix(q), eom.evaluate("gravity", theta=q), eom.inverse_dynamics(q, v, a)):
            assert np.all(np.isfinite(value))


@pytest.mark.parametrize("text", ["-" * 100000 + "1", "a+" * 100000 + "a", "(" * 100000 + "1" + ")" * 100000])
def test_huge_expressions_are_refused_quickly(text):
    start = time.perf_counter()
    with raises(r"rows\[0\]\.a: .* has \d+ characters; expected a name or an expression of at most 200"):
        sd.dh([{**ROW, "a": text}], bodies=[BODY])
    assert time.perf_counter() - start < 1.0


def test_long_expressions_within_the_bound_evaluate():
    chain = sd.dh([{**ROW, "a": "-" * 198 + "1", "d": "+".join(["a"] * 100)}], bodies=[BODY])
    assert chain.param_names == ("a",)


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
    ({"n": 2, "masses": [1, -2]}, r"masses\[1\]: -2\.0 is negative; expected a number >= 0"),
    ({"lengths": [1, -0.5]}, r"lengths\[1\]: -0\.5 is negative; expected a number >= 0"),
    ({"n": 2, "inertias": [-1, 1]}, r"inertias\[0\]: -1\.0 is negative"),
    ({"n": 2, "masses": [10**400, 1]}, r"masses\[0\]: an integer of 401 digits is beyond ±1e\+50"),
    ({"n": 2, "name": 7}, r"name: 7 is not a name; expected a string"),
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
    (lambda e: e.mass_matrix(np.zeros((0, 2))), r"theta: shape \(0, 2\); expected \(2,\) or \(N, 2\) with N >= 1"),
    (lambda e: e.mass_matrix(["a", "b"]), r"theta: \['a', 'b'\] is not numeric"),
    (lambda e: e.mass_matrix([0, np.nan]), r"theta: .* holds NaN or infinity"),
    (lambda e: e.mass_matrix([0, 1j]), r"theta: \[0, 1j\] is not numeric; expected an array of 2 floats"),
    (lambda e: e.mass_matrix([True, False]), r"theta: \[True, False\] is not numeric"),
    (lambda e: e.mass_matrix(np.array([0, 1], dtype=object)), r"theta: .* is not numeric"),
    (lambda e: e.inverse_dynamics(np.zeros((3, 2)), np.zeros((4, 2)), np.zeros((3, 2))),
     r"dtheta: 4 states where the other inputs have 3"),
    (lambda e: e.mass_matrix([0, 0], params=[1.0]), r"params: .* given, but the chain has no symbolic parameters"),
    (lambda e: e.evaluate("M2", theta=[0, 0]), r"name: 'M2' is not a term"),
    (lambda e: e.function("inertia"), r"name: 'inertia' is not a term"),
    # names of the wrong type, a dict lookup's TypeError before
    (lambda e: e.function(["tau"]), r"name: \['tau'\] is not a term"),
    (lambda e: e.evaluate(["tau"], theta=[0, 0], dtheta=[0, 0], ddtheta=[0, 0]), r"name: \['tau'\] is not a term"),
    (lambda e: e.evaluate({}, theta=[0, 0]), r"name: \{\} is not a term"),
    (lambda e: e.expression(["I"]), r"name: \['I'\] is not a term"),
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
    for suffix in (".toml", ".json", ".urdf", ".xml"):   # a NUL, which open() meets with a ValueError
        with raises(r"path: '.*\\x00.*' cannot be read \(embedded null byte\); expected"):
            sd.load(str(tmp_path / "a\0b") + suffix)
    for suffix in (".toml", ".json", ".urdf", ".xml"):   # an OSError of stat, not of open
        with raises(r"path: '.*\.\.\. cannot be read \(File name too long\); expected"):
            sd.load(tmp_path / ("a" * 5000 + suffix))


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
    # indices past int()'s 4300 digits, and digits other than ASCII ('١' is Arabic-Indic 1)
    for name in ("h" + "1" * 5000, "I[" + "1" * 5000 + ",1]", "J(tool)[" + "1" * 5000 + ",1]", "h\u0661"):
        with raises(r"name: .* is not a term or entry"):
            entry(eom, name)
    with raises(r"formulas: key .* is not a term or entry"):
        sd.check(eom, {"J(tool)[" + "4" * 5000 + ",1]": "0"})


def test_a_long_entry_name_is_refused_quickly():
    """Runs of spaces in a frame's name had two readings each (frame or padding): quadratic."""
    eom = sd.derive(sd.planar(2))
    from serialdyn.notation.entries import entry

    start = time.perf_counter()
    for name in ("J(a" + " " * 100_000 + "b", "J(" + "a " * 50_000, "J(a" + " " * 50_000 + "," + " " * 50_000):
        with raises(r"name: .* is not a term or entry"):
            entry(eom, name)
    assert time.perf_counter() - start < 2.0
    assert ca.is_equal(entry(eom, "J( tool )[4,1]"), entry(eom, "J(tool)[4,1]"), 2)   # padding read as before


def test_entry_names_of_a_one_joint_chain():
    """n = 1: I is still a matrix (I11, I[1,1]) and h a vector (h1), though both are 1x1."""
    from serialdyn.notation.entries import entry_names, parse

    eom = sd.derive(sd.planar(1))
    assert parse(eom, "I11") == ("I", 0, 0) and parse(eom, "I[1,1]") == ("I", 0, 0)
    assert parse(eom, "h1") == ("h", 0, 0)
    assert entry_names(eom, "I") == ["I[1,1]"] and entry_names(eom, "h") == ["h1"]
    assert entry_names(eom, "T") == ["T"]
    assert sd.check(eom, {"I11": "I1 + 1/4 m1 a1^2"}).ok == ["I11"]


PUMA_TEXT = (Path(__file__).parent.parent / "examples" / "puma560_standard.toml").read_text()


@pytest.mark.parametrize("content, suffix, message", [
    (b'type = "planar"\nn = 2\nname = "\xff\xfe"\n', ".toml", r"x\.toml: byte 0xff at offset 30 is not UTF-8; expected a UTF-8 text file"),
    (b"\xc3(", ".json", r"x\.json: byte 0xc3 at offset 0 is not UTF-8"),
    (b"a = " + b"[" * 100000, ".toml", r"x\.toml: nested too deeply to read; expected a chain file"),
    (b"[" * 100000, ".json", r"x\.json: nested too deeply to read"),
    (b'type = "planar"\nn = ' + b"7" * 5000, ".toml", r"x\.toml: holds an integer of more than 4300 digits; expected numbers within ±1e\+50"),
    (b'{"type": "planar", "n": ' + b"7" * 5000 + b"}", ".json", r"x\.json: holds an integer of more than 4300 digits"),
    (b'type = "planar"\nlengths = [1, 1]\nmasses = [1' + b"0" * 400 + b', 1]', ".toml",
     r"masses\[0\]: an integer of 401 digits is beyond ±1e\+50"),
    (b'type = "planar"\nn = 1' + b"0" * 400, ".toml", r"n: 1000000000.* is not a number of links"),
    (PUMA_TEXT.replace('alpha = "pi/2"', 'alpha = "' + "-" * 100000 + '1"', 1).encode(), ".toml",
     r"links\[0\]\.alpha: .* has 100001 characters; expected a name or an expression of at most 200"),
    (PUMA_TEXT.replace('alpha = "pi/2"', 'alpha = "' + "a+" * 100000 + 'a"', 1).encode(), ".toml",
     r"links\[0\]\.alpha: .* has 200001 characters"),
    (PUMA_TEXT.replace("mass = 17.4", "mass = -17.4").encode(), ".toml", r"links\[1\]\.mass: -17\.4 is not a mass"),
    (b'{"type": "planar", "n": 2, "n": 3}', ".json", r"x\.json: key 'n' appears twice in one object; expected each key once"),
    (b'type = "planar"\nn = 2\nn = 3', ".toml", r"x\.toml: not valid TOML"),
    (PUMA_TEXT.replace('name = "puma560"', "name = 560").encode(), ".toml", r"name: 560 is not a name; expected a string"),
])
@pytest.mark.filterwarnings("ignore::serialdyn.PhysicalConsistencyWarning")
def test_hostile_files(tmp_path, content, suffix, message):
    path = tmp_path / f"x{suffix}"
    path.write_bytes(content)
    start = time.perf_counter()
    with raises(message):
        sd.load(path)
    assert time.perf_counter() - start < 2.0


def test_oversized_files(tmp_path, monkeypatch):
    monkeypatch.setattr(sys.modules["serialdyn.descriptions.xmlfile"], "MAX_FILE_BYTES", 100)
    path = tmp_path / "big.toml"
    path.write_text('type = "planar"\nn = 2\n' + "#" * 100)
    with raises(r"big\.toml: larger than 100 bytes; expected a chain file"):
        sd.load(path)


def test_oversized_robot_files_and_includes(tmp_path, monkeypatch):
    """At most MAX_FILE_BYTES for a URDF, and for an MJCF with its includes together."""
    monkeypatch.setattr(sys.modules["serialdyn.descriptions.xmlfile"], "MAX_FILE_BYTES", 300)
    urdf = tmp_path / "big.urdf"
    urdf.write_text('<robot name="r"><link name="a"/></robot>' + "<!--" + "x" * 300 + "-->")
    with raises(r"big\.urdf: larger than 300 bytes \(with the files that include it: at most 300 together\)"):
        sd.load(urdf)
    part = '<mujoco><worldbody><body name="b{0}"><joint name="j{0}"/><geom size="0.1"/></body></worldbody></mujoco>'
    for k in range(3):
        (tmp_path / f"part{k}.xml").write_text(part.format(k))
    (tmp_path / "model.xml").write_text("<mujoco>" + "".join(f'<include file="part{k}.xml"/>' for k in range(3))
                                        + "</mujoco>")
    with raises(r"part2\.xml: larger than \d+ bytes \(with the files that include it: at most 300 together\)"):
        sd.load(tmp_path / "model.xml")


@pytest.mark.parametrize("path", [None, 3, b"arm.toml", ["arm.toml"]])
def test_load_needs_a_path(path):
    with raises(r"path: .* is not a path; expected a str or pathlib\.Path"):
        sd.load(path)


def test_a_string_number_is_an_expression_in_descriptions():
    """Lenient by design: a description's string is an expression, and "9.81" is one."""
    assert sd.planar(lengths=["1.5"], masses=[2], inertias=[0.1], gravity="9.81").param_names == ()


@pytest.mark.parametrize("params, message", [
    (["1"] * 7, r"params: \['1', '1', .* is not numeric; expected 7 numbers for \['a1', 'a2'"),
    ({"a1": "1", "a2": 1, "m1": 1, "m2": 1, "I1": 1, "I2": 1, "g": 1}, r"params: \{'a1': '1', .* is not numeric"),
    (np.ones((7, 1)), r"params: shape \(7, 1\); expected \(7,\), one value for each of \['a1'"),
    (np.ones(14).reshape(2, 7), r"params: shape \(2, 7\); expected \(7,\)"),
    ([True] * 7, r"params: \[True, .* is not numeric"),
    ([1j] * 7, r"is not numeric"),
    ([[1, 2], [3]], r"is not numeric"),
    ([1e60] + [1] * 6, r"params: a1 = 1e\+60 is beyond ±1e\+50"),
])
def test_params_are_numbers_one_per_name(params, message):
    eom = sd.derive(sd.planar(2))
    with raises(message):
        eom.mass_matrix([0, 0], params=params)


def test_one_parameter_may_be_given_as_a_number():
    eom = sd.derive(sd.planar(lengths=[1], masses=["m"], inertias=[0.1]))
    assert eom.mass_matrix([0], params=2.0)[0, 0] == eom.mass_matrix([0], params=[2.0])[0, 0] == 0.6
