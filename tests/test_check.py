"""sd.check on the seed's planar 3R: formulas derived by hand here are ok, the seed's wrong ones wrong."""

import subprocess
import sys
import time

import casadi as ca
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
import numpy as np
import pytest
import sympy
from sympy import Rational as R, cos, sin

import serialdyn as sd

a1, a2, a3, m1, m2, m3, I1, I2, I3, g = sympy.symbols("a1 a2 a3 m1 m2 m3 I1 I2 I3 g", real=True)
theta = sympy.Matrix(sympy.symbols("theta1:4", real=True))
dtheta = sympy.Matrix(sympy.symbols("dtheta1:4", real=True))
ddtheta = sympy.Matrix(sympy.symbols("ddtheta1:4", real=True))
t1, t2, t3 = theta
c2, c3, c23 = cos(t2), cos(t3), cos(t2 + t3)


def hand_inertia():
    """I(θ) of the planar 3R, mass centres at midpoints, worked out on paper."""
    I11 = (I1 + I2 + I3 + R(1, 4) * m1 * a1**2 + m2 * (a1**2 + R(1, 4) * a2**2 + a1 * a2 * c2)
           + m3 * (a1**2 + a2**2 + R(1, 4) * a3**2 + 2 * a1 * a2 * c2 + a1 * a3 * c23 + a2 * a3 * c3))
    I12 = (I2 + I3 + m2 * (R(1, 4) * a2**2 + R(1, 2) * a1 * a2 * c2)
           + m3 * (a2**2 + R(1, 4) * a3**2 + a1 * a2 * c2 + R(1, 2) * a1 * a3 * c23 + a2 * a3 * c3))
    I13 = I3 + m3 * (R(1, 4) * a3**2 + R(1, 2) * a1 * a3 * c23 + R(1, 2) * a2 * a3 * c3)
    I22 = I2 + I3 + R(1, 4) * m2 * a2**2 + m3 * (a2**2 + R(1, 4) * a3**2 + a2 * a3 * c3)
    I23 = I3 + m3 * (R(1, 4) * a3**2 + R(1, 2) * a2 * a3 * c3)
    I33 = I3 + R(1, 4) * m3 * a3**2
    return sympy.Matrix([[I11, I12, I13], [I12, I22, I23], [I13, I23, I33]])


def hand_formulas():
    """Every checkable entry, by sympy calculus on the hand-written I(θ) and V(θ)."""
    I = hand_inertia()
    V = (R(1, 2) * m1 * g * a1 * sin(t1) + m2 * g * (a1 * sin(t1) + R(1, 2) * a2 * sin(t1 + t2))
         + m3 * g * (a1 * sin(t1) + a2 * sin(t1 + t2) + R(1, 2) * a3 * sin(t1 + t2 + t3)))
    Idot = sum((I.diff(theta[k]) * dtheta[k] for k in range(3)), sympy.zeros(3, 3))
    Iprime = (I * dtheta).jacobian(theta)
    h = Idot * dtheta
    gamma = Iprime.T * dtheta
    gravity = sympy.Matrix([V.diff(t) for t in theta])
    tau = I * ddtheta + h - gamma / 2 + gravity
    out = {"T": (dtheta.T * I * dtheta)[0] / 2, "V": V}
    for i in range(3):
        out.update({f"h{i + 1}": h[i], f"gamma{i + 1}": gamma[i], f"dVdtheta{i + 1}": gravity[i],
                    f"tau{i + 1}": tau[i]})
        for j in range(3):
            out.update({f"I[{i + 1},{j + 1}]": I[i, j], f"Idot{i + 1}{j + 1}": Idot[i, j],
                        f"Iprime{i + 1}{j + 1}": Iprime[i, j]})
    return out


# The seed's printed formulas, transcribed (sen -> sin), with what is wrong in each.
SEED_WRONG = {
    "I11": "I1 + I2 + I3 + 1/4 m1 a1^2 + m2 (a1^2 + 1/4 a2^2 + a1 a2 c2)"
           " + m3 (a1^2 + a2^2 + 1/4 a3^2 + 2 a1 a3 c2 + a1 a3 c23 + a2 a3 c3)",   # 2 a1 a3 c2 for 2 a1 a2 c2
    "I12": "I2 + I3 + 1/2 [m2 (1/2 a2^2 + a1 a2 c2)] + [m3 (2 a2^2 + 1/2 a3^2 + 2 a1 a2 c2 + a1 a3 c23"
           " + 2 a2 a3 c3)]",                                                       # the 1/2 misses m3's bracket
    "I13": "I3 + 1/2 (1/2 a3^2 + a1 a3 c23 + a2 a3 c3)",                            # m3 missing
    "I23": "I3 + 1/2 m3 (a3^2 + a2 a3 c3)",                                         # a3^2 for a3^2/2
    "Idot12": "1/2 {-m2 a1 a2 s2 dtheta2 - m3 [2 a1 a2 s2 dtheta2 + a1 a3 s23 (dtheta2 + dtheta3)"
              " + a2 a3 s3 dtheta3]}",                                              # printed as the first "İ22"
    "h1": "-[m2 a1 a2 s2 + m3 (2 a1 a2 s2 + a1 a3 s23)] dtheta1 dtheta2 - m3 (a1 a3 s23 + a2 a3 s3) dtheta1 dtheta3"
          " - 1/2 [m2 a1 a2 s2 + m3 (2 a1 a2 s2 + a1 a3 s23)] dtheta2^2 - m3 (a1 a3 s23) dtheta2 dtheta3"
          " - 1/2 m3 (a1 a3 s23) dtheta3^2",
    "h2": "1/2 [m2 a1 a2 s2 + m3 (2 a1 a2 s2 + a1 a3 s23)] dtheta1 dtheta2 - 1/2 m3 (a1 a3 s3 + a2 a3 s3) dtheta1 dtheta3"
          " - m3 a2 a3 s3 dtheta2 dtheta3 - 1/2 m3 a2 a3 s3 dtheta3^2",
    "h3": "-1/2 m3 a1 a3 s23 dtheta1 dtheta3 - 1/2 m3 (a1 a3 s23 + a2 a3 s3) dtheta1 dtheta3"
          " - 1/2 m3 a2 a3 s3 dtheta2 dtheta3",
    "Iprime22": "-1/2 m2 a1 a2 s2 + m3 (2 a1 a2 s2 + a1 a3 s23) dtheta1",
    "Iprime23": "-1/2 m3 (a1 a2 s23 + 2 a2 a3 s3) dtheta1 - m3 a2 a3 s3 dtheta2 - 1/2 m3 a2 a3 s3 dtheta3",
    "gamma2": "-[m2 a1 a2 s2 + m3 (2 a1 a2 s2 + a1 a3 s23)] dtheta1^2"
              " - [m2 a1 a2 s2 + m3 (2 a1 a2 s2 + a1 a3 s23)] dtheta1^2 dtheta2^2 - m3 a1 a3 s23 theta1^2 theta3^2",
    "gamma3": "-m3 (a1 a2 s23 + a2 a3 s3) dtheta1^2 - m3 (a1 a3 s23 + 2 a2 a3 s23 + 2 a2 a3 s3) dtheta1^2 dtheta2^2"
              " - m3 (a1 a3 s23 + a2 a3 s3) dtheta1 dtheta3 - m3 a2 a3 s3 dtheta3^2 - m3 a2 a3 s3 dtheta2 dtheta3",
    "dVdtheta1": "1/2 m1 g a1 c1 + m2 g (a1 c1 + 1/2 a2 c12) + m3 g (a1 c1 + a2 c12 + 1/2 a2 c123)",
    "dVdtheta2": "1/2 m2 g a2 + m3 g (a2 c12 + 1/2 a3 c123)",
}
SEED_RIGHT = {
    "I22": "I2 + I3 + 1/4 m2 a2^2 + m3 (a2^2 + 1/4 a3^2 + a2 a3 c3)",
    "I33": "I3 + 1/4 m3 a3^2",
    "V": "1/2 m1 g a1 sin(theta1) + m2 g [a1 sin(theta1) + 1/2 a2 sin(theta1 + theta2)]"
         " + m3 g [a1 sin(theta1) + a2 sin(theta1 + theta2) + 1/2 a3 sin(theta1 + theta2 + theta3)]",
    "Idot11": "-m2 a1 a2 s2 dtheta2 - m3 [2 a1 a2 s2 dtheta2 + a1 a3 s23 (dtheta2 + dtheta3) + a2 a3 s3 dtheta3]",
    "Idot13": "-1/2 m3 [a1 a3 s23 (dtheta2 + dtheta3) + a2 a3 s3 dtheta3]",         # printed as "İ12"
    "Idot22": "-m3 a2 a3 s3 dtheta3",
    "Idot23": "-1/2 m3 a2 a3 s3 dtheta3",
    "Idot33": "0",
    "Iprime11": "0",
    "Iprime12": "-[m2 a1 a2 s2 + m3 (2 a1 a2 s2 + a1 a3 s23)] dtheta1 - 1/2 [m2 a1 a2 s2 + m3 (2 a1 a2 s2"
                " + a1 a3 s23)] dtheta2 - 1/2 m3 a1 a3 s23 dtheta3",
    "Iprime13": "-m3 (a1 a3 s23 + a2 a3 s3) dtheta1 - 1/2 m3 (a1 a3 s23 + 2 a2 a3 s3) dtheta2"
                " - 1/2 m3 (a1 a3 s23 + a2 a3 s3) dtheta3",
    "Iprime21": "0",
    "Iprime31": "0",
    "Iprime32": "-1/2 m3 a1 a3 s23 dtheta1",
    "Iprime33": "-1/2 m3 (a1 a3 s23 + a2 a3 s3) dtheta1 - 1/2 m3 a2 a3 s3 dtheta2",
    "gamma1": "0",
    "dVdtheta3": "1/2 m3 g a3 c123",
}


@pytest.fixture(scope="module")
def arm3():
    return sd.derive(sd.planar(3))


def test_hand_derived_formulas_are_ok(arm3):
    formulas = hand_formulas()
    report = sd.check(arm3, formulas)
    assert report.wrong == [] and report.ok == list(formulas)
    assert all(r.difference == "0" and r.point is None for r in report)


def test_each_wrong_formula_of_the_seed_is_wrong(arm3):
    report = sd.check(arm3, SEED_WRONG)
    assert report.wrong == list(SEED_WRONG)
    truth = hand_formulas()
    names = [str(s) for s in (*theta, *dtheta, *ddtheta)] + list(arm3.param_names)
    for r in report:
        assert r.difference != "0"
        # the point is one where the seed's formula and the hand-derived entry really differ
        values = {sympy.Symbol(k, real=True): v for k, v in r.point.items()}
        assert sorted(r.point) == sorted(names)
        key = r.name if not r.name.startswith("I") or r.name.startswith(("Idot", "Iprime")) else \
            f"I[{r.name[1]},{r.name[2]}]"
        right = float(truth[key].subs(values))
        assert r.derived_value == pytest.approx(right, rel=1e-9, abs=1e-12)
        assert r.formula_value == pytest.approx(float(r.formula.subs(values)), rel=1e-9, abs=1e-12)
        assert abs(r.formula_value - right) > 1e-6


def test_the_seeds_right_formulas_are_ok(arm3):
    report = sd.check(arm3, SEED_RIGHT)
    assert report.wrong == [] and report.ok == list(SEED_RIGHT)


def test_the_difference_is_simplified(arm3):
    report = sd.check(arm3, {"I23": SEED_WRONG["I23"], "I13": SEED_WRONG["I13"]})
    assert report["I23"].difference == r"\frac{1}{4} m_{3} a_{3}^{2}"
    assert "c_{23}" in report["I13"].difference


def test_verdicts_are_exact_not_numeric(arm3):
    report = sd.check(arm3, {
        "I33": "I3 + 1/4 m3 a3^2 + 1e-13 m3",                     # passes any numeric screen
        "I22": "I2 + I3 + 1/4 m2 a2^2 + m3 (a2^2 + 1/4 a3^2 + a2 a3 c3 (s2^2 + c2^2))",
        "I13": "I3 + m3 (1/4 a3^2 + 1/2 a1 a3 (c2 c3 - s2 s3) + 1/2 a2 a3 c3)",
        "T": (dtheta.T * hand_inertia() * dtheta)[0] / 2 + sin(t1 + t2) ** 2 + cos(t1 + t2) ** 2 - 1,
    })
    assert report.wrong == ["I33"] and report.ok == ["I22", "I13", "T"]
    assert report["I33"].difference == r"1 \cdot 10^{-13} m_{3}"


def test_formulas_may_be_sympy_or_casadi(arm3):
    theta2, m3_, a3_, I3_ = ca.SX.sym("theta2"), ca.SX.sym("m3"), ca.SX.sym("a3"), ca.SX.sym("I3")
    report = sd.check(arm3, {
        "I33": I3_ + 0.25 * m3_ * a3_**2,
        "I23": arm3.I[1, 2],
        "Idot22": sympy.Symbol("m3") * 0,
        "I[1,1]": sympy.sympify("I1 + I2 + I3") + theta2 * 0,
        "T": 0.5 * arm3.dtheta.T @ arm3.I @ arm3.dtheta,
    })
    assert report.ok == ["I33", "I23", "T"] and report.wrong == ["Idot22", "I[1,1]"]


def test_numeric_chain_and_friction():
    arm = sd.derive(sd.planar(lengths=[1.0, 0.7], masses=[1.3, 0.9], inertias=[0.1, 0.05]))
    report = sd.check(arm, {"I22": "0.05 + 0.9 * 0.7^2 / 4", "I12": "0.05 + 0.9(0.7^2/4 + 0.35 c2)",
                            "I11": "1.485"})
    assert report.ok == ["I22", "I12"] and report.wrong == ["I11"]
    rubbed = sd.derive(sd.planar(2, viscous=["b1", "b2"]))
    tau1 = hand_tau1_two_link()
    report = sd.check(rubbed, {"tau1": tau1 + " + b1 dtheta1", "tau2": "0"})
    assert report.ok == ["tau1"]
    # the seed's phi_n = dPi^A/dtheta' - dPi^D/dtheta' would give twice the viscous torque
    assert sd.check(rubbed, {"tau1": tau1 + " + 2 b1 dtheta1"}).wrong == ["tau1"]


def hand_tau1_two_link():
    return ("(I1 + I2 + 1/4 m1 a1^2 + m2 (a1^2 + 1/4 a2^2 + a1 a2 c2)) ddtheta1"
            " + (I2 + m2 (1/4 a2^2 + 1/2 a1 a2 c2)) ddtheta2 - m2 a1 a2 s2 dtheta1 dtheta2"
            " - 1/2 m2 a1 a2 s2 dtheta2^2 + 1/2 m1 g a1 c1 + m2 g (a1 c1 + 1/2 a2 c12)")


def test_report_displays(arm3):
    report = sd.check(arm3, {"I33": SEED_RIGHT["I33"], "I23": SEED_WRONG["I23"]})
    page = report._repr_html_()
    assert "<table>" in page and "<b>wrong</b>" in page and r"$\frac{1}{4} m_{3} a_{3}^{2}$" in page
    text = repr(report)
    assert "1 ok, 1 wrong" in text and "I23: WRONG" in text and "I33: ok" in text
    assert report["I33"].ok and not report["I23"].ok and len(report) == 2
    with pytest.raises(KeyError):
        report["I11"]


@pytest.mark.parametrize("formulas, message", [
    (["I11"], "formulas: .* is not a dict"),
    ({"J11": "0"}, r"formulas: key 'J11' is not a term or entry"),
    ({"tau": "0"}, r"formulas: key 'tau' names the whole 3x1 term; expected one of its entries"),
    ({"I11": object()}, r"formulas\['I11'\]: .* is not a formula"),
    ({"I11": "m1 + x"}, r"formulas\['I11'\], column 6: 'x' is not a name"),
    ({"h1": "c1 - cos(theta01)"}, r"formulas\['h1'\], column 10: 'theta01' is not a name"),   # was numpy's TypeError
    ({"I11": ca.SX.sym("q", 2)}, r"formulas\['I11'\]: a casadi.SX of shape \(2, 1\)"),
    ({"I11": sympy.Symbol("q")}, r"formulas\['I11'\]: symbol 'q' is not a name"),
])
def test_bad_input(arm3, formulas, message):
    with pytest.raises(sd.SerialdynError, match=message):
        sd.check(arm3, formulas)


def test_points_are_where_they_differ(arm3):
    report = sd.check(arm3, {"h3": SEED_WRONG["h3"]})
    point = report["h3"].point
    value = arm3.evaluate("h", theta=[point[f"theta{i}"] for i in (1, 2, 3)],
                          dtheta=[point[f"dtheta{i}"] for i in (1, 2, 3)],
                          params={k: point[k] for k in arm3.param_names})
    assert report["h3"].derived_value == pytest.approx(float(np.ravel(value)[2]))


def test_bad_equations_and_tolerances(arm3):
    with pytest.raises(sd.SerialdynError, match=r"eom: 3 is not equations of motion"):
        sd.check(3, {})
    for rtol in (-1, 1, "0.1", float("nan"), True):
        with pytest.raises(sd.SerialdynError, match=r"rtol: .* is not a tolerance"):
            sd.check(arm3, {}, rtol=rtol)


def test_rtol_accepts_typed_numbers():
    arm = sd.derive(sd.planar(lengths=[1.0, 0.7], masses=[1.3, 0.9], inertias=[0.1, 0.05]))
    exact = arm.evaluate("I", theta=[0, 0])[1, 1]          # 0.16025
    typed = {"I22": f"{exact:.4g}"}
    assert sd.check(arm, typed).wrong == ["I22"]
    assert sd.check(arm, typed, rtol=1e-3).ok == ["I22"]
    assert sd.check(arm, {"I22": "0.17"}, rtol=1e-3).wrong == ["I22"]


@pytest.mark.parametrize("formula, verdict", [
    ("1/(c1^2 + s1^2 - 1)", "divides by zero"),
    ("sin(1e300) + I3", "wrong"),
    ("sqrt(a1 - 5)", "wrong"),
    ("(1e300 + a1)^8", "wrong"),
    (sympy.Function("f")(a1), "is not a function"),
    (10**400, "beyond the range of doubles"),
    (float("inf"), "is not a formula"),
])
def test_every_formula_gets_a_verdict_or_a_serialdyn_error(arm3, formula, verdict):
    if verdict == "wrong":
        assert sd.check(arm3, {"I33": formula}).wrong == ["I33"]
    else:
        with pytest.raises(sd.SerialdynError, match=verdict):
            sd.check(arm3, {"I33": formula})


def test_discoverable():
    assert {"check", "CheckReport", "as_sympy"} <= set(dir(sd))
    doc = sd.check.__doc__
    assert all(word in doc for word in ("rtol", "I[1,1]", "dVdtheta1", "CheckReport", "report.wrong"))
    code = "import sys, serialdyn; assert 'sympy' not in sys.modules and 'check' in dir(serialdyn)"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_entries_as_sympy(arm3):
    assert sympy.simplify(sd.as_sympy(arm3, "I[1,1]") - hand_inertia()[0, 0]) == 0
    assert sd.as_sympy(arm3, "I").shape == (3, 3)
    assert sympy.simplify(sd.as_sympy(arm3, arm3.I[2, 2]) - hand_inertia()[2, 2]) == 0
    with pytest.raises(sd.SerialdynError, match="is not a term or entry"):
        sd.as_sympy(arm3, "J11")


# Fuzzing: any text or number as a formula gets a verdict or a SerialdynError, quickly.
_TOKENS = ["a1", "a2", "m2", "I1", "g", "c1", "s12", "c2", "theta1", "dtheta2", "ddtheta1", "θ1", "θ\u03072",
           "θ\u03081", "pi", "sin", "cos", "sqrt", "sign", "+", "-", "*", "/", "^", "**", "(", ")", "[", "]", "{",
           "0", "1", "8", "2.5", "1e300", "1e-320", "1e999", "0.3333333333333333", "x", "$", "·", "e", ".", ""]
_ATOMS = st.sampled_from(["a1", "m2", "c1", "s2", "s12", "dtheta1", "θ1", "1", "0", "1e300", "-8", "c1^2 + s1^2 - 1"])


def _combined(children):
    return st.one_of(
        st.tuples(children, st.sampled_from(["+", "-", " ", "*", "/"]), children).map(" ".join),
        st.tuples(children, st.sampled_from(["8", "-8", "1/3", "0", "2"])).map(lambda t: f"({t[0]})^{t[1]}"),
        st.tuples(st.sampled_from(["sin", "cos", "sqrt", "sign"]), children).map(lambda t: f"{t[0]}({t[1]})"))


_SYMPY_ATOMS = st.sampled_from([a1, m1, t1, dtheta[0], sympy.Symbol("c12"), sympy.Symbol("q"), sympy.Integer(0),
                                 sympy.Float("1e300"), sympy.Rational(1, 3), sympy.pi, sympy.I, sympy.oo])


def _sympy_combined(children):
    return st.one_of(
        st.tuples(children, children).map(lambda t: t[0] + t[1]),
        st.tuples(children, children).map(lambda t: t[0] * t[1]),
        st.tuples(children, st.sampled_from([-1, 2, 8, sympy.Rational(1, 2)])).map(lambda t: t[0] ** t[1]),
        st.tuples(st.sampled_from([sympy.sin, sympy.cos, sympy.exp, sympy.Function("f"),
                                   lambda x: sympy.Derivative(x, a1, evaluate=False)]),
                  children).map(lambda t: t[0](t[1])))


FORMULAS = st.one_of(st.lists(st.sampled_from(_TOKENS), max_size=25).map(" ".join),
                     st.recursive(_ATOMS, _combined, max_leaves=12),
                     st.recursive(_SYMPY_ATOMS, _sympy_combined, max_leaves=8),
                     st.text(max_size=30), st.floats(), st.integers(-10**400, 10**400))


@pytest.fixture(scope="module")
def arm2():
    return sd.derive(sd.planar(2))


@settings(max_examples=200, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow],
          database=None)
@given(formula=FORMULAS)
def test_any_formula_gets_a_verdict_or_a_serialdyn_error(arm2, formula):
    start = time.perf_counter()
    try:
        report = sd.check(arm2, {"I11": formula})
        assert len(report) == 1
    except sd.SerialdynError:
        pass
    assert time.perf_counter() - start < 10


def test_rtol_on_a_numeric_robot():
    puma = sd.derive(sd.load("examples/puma560_standard.toml"))
    assert sd.check(puma, {"I[5,5]": "0.1713"}).wrong == ["I[5,5]"]
    assert sd.check(puma, {"I[5,5]": "0.1713"}, rtol=1e-3).ok == ["I[5,5]"]
