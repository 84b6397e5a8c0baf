"""Textbook LaTeX: the notation, and that what is printed is the entry (read back and evaluated)."""

import re

import casadi as ca
import numpy as np
import pytest
import sympy

import serialdyn as sd
from serialdyn.notation import entries
from serialdyn.notation.formula import Names, parse
from serialdyn.notation.printing import repr_html, repr_latex

TERMS = ("I", "Idot", "Iprime", "h", "gamma", "gravity", "C", "tau", "T", "V")


@pytest.fixture(scope="module")
def arm3():
    return sd.derive(sd.planar(3))


@pytest.fixture(scope="module")
def numeric2():
    return sd.derive(sd.planar(lengths=[1.0, 0.7], masses=[1.3, 0.9], inertias=[0.1, 0.05]))


def unlatex(tex):
    """The printed LaTeX as a formula string for serialdyn.notation.formula (an independent reading)."""
    rules = [(r"\\left\(", "("), (r"\\right\)", ")"), (r"\\frac\{(\d+)\}\{(\d+)\}", r"(\1/\2)"),
             (r"\\ddot\{\\theta\}_\{(\d+)\}", r"ddtheta\1"), (r"\\dot\{\\theta\}_\{(\d+)\}", r"dtheta\1"),
             (r"\\theta_\{(\d+)\}", r"theta\1"), (r" \\cdot 10\^\{(-?\d+)\}", r"e\1"),
             (r"\\(cos|sin)", r"\1 "), (r"([A-Za-z]+)_\{(\d+)\}", r"\1\2"), (r"\^\{(\d+)\}", r"^\1")]
    for pattern, replacement in rules:
        tex = re.sub(pattern, replacement, tex)
    assert "\\" not in tex, tex
    return tex


def entries_of(eom, term):
    rows, cols = eom.expression(term).shape
    if (rows, cols) == (1, 1):
        return [term]
    return [f"{term}{i + 1}" if cols == 1 else f"{term}[{i + 1},{j + 1}]" for i in range(rows) for j in range(cols)]


def read_back(eom, name):
    """(printed, derived) values of an entry at random points: its LaTeX read as a formula
    and evaluated by SymPy, against the entry's SX evaluated by CasADi."""
    formula = parse(unlatex(eom.latex(name)), Names(eom.n, eom.param_names), name)
    inputs = ca.vertcat(eom.theta, eom.dtheta, eom.ddtheta, eom.params)
    symbols = [sympy.Symbol(inputs[k].name(), real=True) for k in range(inputs.numel())]
    printed = sympy.lambdify(symbols, formula, "numpy")
    derived = ca.Function("derived", [inputs], [entries.entry(eom, name)])
    rng = np.random.default_rng(3)
    out = []
    for _ in range(3):
        point = np.concatenate([rng.uniform(-2, 2, 3 * eom.n), rng.uniform(0.5, 2, eom.params.numel())])
        out.append((float(printed(*point)), float(derived(point))))
    return np.array(out)


def test_textbook_notation(arm3):
    assert arm3.latex("I33") == r"I_{3} + \frac{1}{4} m_{3} a_{3}^{2}"
    assert arm3.latex("dVdtheta3") == r"\frac{1}{2} m_{3} g a_{3} c_{123}"
    assert arm3.latex("I[2,2]") == (r"I_{2} + I_{3} + \frac{1}{4} m_{2} a_{2}^{2} + "
                                    r"m_{3} \left(a_{2}^{2} + \frac{1}{4} a_{3}^{2} + a_{2} a_{3} c_{3}\right)")
    I11 = arm3.latex("I11")
    assert "a_{1} a_{3} c_{23}" in I11 and r"\cos" not in I11 and "s_{2}" not in I11


def test_grouped_by_products_of_joint_rates(arm3):
    for name in ("h1", "gamma3", "tau1", "T"):
        tex = arm3.latex(name)
        outside = tex
        while r"\left(" in outside:  # drop everything inside parentheses
            outside = re.sub(r"\\left\((?:(?!\\left\().)*?\\right\)", "", outside)
        products = re.findall(r"((?:\\(?:dd|d)ot\{\\theta\}_\{\d\}(?:\^\{2\})? ?)+)", outside)
        products = [p.strip() for p in products]
        assert products and len(products) == len(set(products)), (name, products)


@pytest.mark.parametrize("term", TERMS)
def test_printed_entries_are_the_entries(arm3, term):
    for name in entries_of(arm3, term):
        values = read_back(arm3, name)
        np.testing.assert_allclose(values[:, 0], values[:, 1], rtol=1e-12, atol=1e-12, err_msg=name)


def test_matrices_print_as_bmatrix(arm3):
    tex = arm3.latex("I")
    assert tex.startswith(r"\begin{bmatrix}") and tex.endswith(r"\end{bmatrix}")
    assert tex.count(r" \\ ") == 2 and tex.count(" & ") == 6
    assert arm3.latex("tau").count(r" \\ ") == 2


def test_numeric_robots_print_rounded_numbers(numeric2):
    tex = numeric2.latex("tau1")
    numbers = re.findall(r"\d+\.\d+", tex)
    assert numbers and all(len(n.replace(".", "").lstrip("0")) <= 4 for n in numbers)
    for name in ("I11", "I12", "tau1", "tau2", "V"):
        values = read_back(numeric2, name)
        np.testing.assert_allclose(values[:, 0], values[:, 1], rtol=2e-3, atol=2e-3, err_msg=name)


def test_spatial_robot_uses_sums_of_parallel_joints():
    puma = sd.derive(sd.load("examples/puma560_standard.toml"))
    tex = puma.latex("dVdtheta3")
    assert "c_{23}" in tex and "s_{23}" in tex and r"\cos" not in tex
    values = read_back(puma, "dVdtheta2")
    np.testing.assert_allclose(values[:, 0], values[:, 1], rtol=2e-3, atol=1e-3)


def test_friction_prints(numeric2):
    eom = sd.derive(sd.planar(2, viscous=["b1", "b2"], coulomb=[0.1, 0.2]))
    tex = eom.latex("tau1")
    assert r"b_{1} \dot{\theta}_{1}" in tex and r"0.1 \operatorname{sign}" in tex


def test_jupyter_display(arm3):
    tex = repr_latex(arm3)
    assert arm3._repr_latex_() == tex and arm3._repr_html_() == repr_html(arm3)
    assert tex.startswith(r"$$\begin{aligned} \tau_{1} &= ") and tex.count(r"\tau_") == 3
    assert arm3.latex("tau3") in tex
    page = repr_html(arm3)
    assert "planar3r" in page and "<b>Equations of motion</b>" in page and r"\tau_{2} &amp;=" in page
    big = sd.derive(sd.planar(9))
    assert repr_latex(big).startswith(r"$$\mathbf{I}(\boldsymbol{\theta})") and "aligned" not in repr_latex(big)


def test_bad_names(arm3):
    with pytest.raises(sd.SerialdynError, match="is not a term or entry"):
        arm3.latex("forward_dynamics")
    with pytest.raises(sd.SerialdynError, match="is not a term or entry"):
        arm3.latex("J11")
    with pytest.raises(sd.SerialdynError, match="is not an entry of I"):
        arm3.latex("I[4,1]")
