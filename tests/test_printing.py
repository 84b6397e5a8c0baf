"""Textbook LaTeX: the notation, and that what is printed is the entry (read back and evaluated)."""

import re

import casadi as ca
import numpy as np
import pytest
import sympy

import serialdyn as sd
from pin_oracle import EXAMPLE_ROBOTS
from serialdyn.cli import SHOWN
from serialdyn.notation import entries
from serialdyn.notation.formula import Names, parse
from serialdyn.notation.printing import parameter_tex, plain, repr_html, repr_latex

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
             (r"\\theta_\{(\d+)\}", r"theta\1"), (r" \\cdot 10\^\{(-?\d+)\}", r"e\1"), (r"\\mathrm\{(\w+)\}", r"\1"),
             (r"\\(cos|sin)", r"\1 "), (r"([A-Za-z]+)_\{(\w+)\}", r"\1\2"), (r"\^\{(\d+)\}", r"^\1")]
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


def test_numeric_robots_print_numbers_that_read_back(numeric2):
    tex = numeric2.latex("tau1")
    assert r"\frac" not in tex and "0.16025" in tex     # one style: decimals, exact (0.05 + 0.9 0.7^2/4)
    for name in ("I11", "I12", "tau1", "tau2", "V"):
        values = read_back(numeric2, name)
        np.testing.assert_allclose(values[:, 0], values[:, 1], rtol=1e-14, atol=1e-14, err_msg=name)


def test_spatial_robot_uses_sums_of_parallel_joints():
    puma = sd.derive(sd.load("examples/puma560_standard.toml"))
    tex = puma.latex("dVdtheta3")
    assert "c_{23}" in tex and "s_{23}" in tex and r"\cos" not in tex
    values = read_back(puma, "dVdtheta2")
    np.testing.assert_allclose(values[:, 0], values[:, 1], rtol=1e-13, atol=1e-13)


def test_parameter_names_never_read_as_shorthands():
    arm = sd.derive(sd.planar(2, lengths=["l1", "l2"], com=["lc1/l1", "lc2/l2"], masses=["c2", "m2"]))
    tex = arm.latex("I22")
    assert "l_{c2}" in tex and "lc_{2}" not in tex
    assert r"\mathrm{c2}" in arm.latex("I11") and "c_{2}" in arm.latex("I11")
    assert parameter_tex("alpha1") == r"\alpha_{1}" and parameter_tex("Izz3") == "I_{zz3}"
    assert parameter_tex("s") == "s" and parameter_tex("s_1") == r"\mathrm{s\_1}"
    texts = {name: plain(arm, name) for name in ("I11", "I12", "I22", "tau1")}
    assert "lc2" in texts["I22"] and "c2 " in texts["I11"]
    assert sd.check(arm, texts).wrong == []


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
    for name in ("forward_dynamics", "forward_dynamics1"):
        with pytest.raises(sd.SerialdynError, match=r"is not a term or entry \(forward dynamics is numeric") as error:
            arm3.latex(name)
        assert "forward_dynamics" not in str(error.value).split("expected one of")[1]   # not listed as valid
    with pytest.raises(sd.SerialdynError, match="is not a term or entry"):
        arm3.latex("J11")
    with pytest.raises(sd.SerialdynError, match="is not an entry of I"):
        arm3.latex("I[4,1]")


def test_every_term_the_errors_list_has_entries_that_print_and_check():
    """The derivatives' names hold underscores (tau_wrt_dtheta): each listed term is a name
    that latex, show and sd.check take, with its entries."""
    eom = sd.derive(sd.planar(2))
    for term in entries.TERMS:
        assert entries.entry_names(eom, term)
    # Spong's 2R with mass centres at mid-link: ∂τ/∂θ̇ = 2C, C12 = -½ m2 a1 a2 s2 (θ̇1 + θ̇2)
    twice_c12 = "-m2 a1 a2 s2 dtheta1 - m2 a1 a2 s2 dtheta2"
    assert sd.check(eom, {"tau_wrt_dtheta[1,2]": twice_c12, "tau_wrt_dtheta12": twice_c12}).wrong == []
    assert sd.check(eom, {"tau_wrt_dtheta[1,2]": twice_c12 + " + 1"}).wrong == ["tau_wrt_dtheta[1,2]"]
    assert "s_{2}" in eom.latex("tau_wrt_theta[1,2]")


# What `serialdyn show` prints is text that sd.check reads back: exact, no round-off terms.
PUMA = ("examples/puma560_standard.toml", "examples/puma560_modified.toml")


def printed(eom, terms):
    return {name: plain(eom, name) for term in terms for name in entries.entry_names(eom, term)}


def assert_round_trip(eom, texts):
    """sd.check finds every printed entry right (exactly, or up to the round-off of a numeric
    chain's constants), and the printed formula evaluates to the entry to 1e-12."""
    report = sd.check(eom, texts)
    assert report.wrong == []
    inputs = ca.vertcat(eom.theta, eom.dtheta, eom.ddtheta, eom.params)
    symbols = [sympy.Symbol(inputs[k].name(), real=True) for k in range(inputs.numel())]
    points = np.random.default_rng(5).uniform(-2, 2, (3, inputs.numel()))
    values = {}
    for verdict in report:
        derived = ca.Function("derived", [inputs], [entries.entry(eom, verdict.name)])
        text = sympy.lambdify(symbols, verdict.formula, "numpy")
        values[verdict.name] = [(float(text(*p)), float(derived(p))) for p in points]
    both = np.array(list(values.values()))
    scale = np.abs(both[:, :, 1]).max()
    for name, pairs in values.items():
        pairs = np.array(pairs)
        np.testing.assert_allclose(pairs[:, 0], pairs[:, 1], rtol=1e-12, atol=1e-12 * scale, err_msg=name)


def numbers(text):
    return re.findall(r"(?<![\w.])\d+\.?\d*(?:e-?\d+)?", text)


@pytest.mark.parametrize("path", PUMA)
def test_puma_prints_what_check_reads_back(path):
    puma = sd.derive(sd.load(path))
    texts = printed(puma, SHOWN)
    assert_round_trip(puma, texts)
    joined = " ".join(texts.values())
    assert "/" not in joined and "cdot" not in joined and "e-1" not in joined.replace("e-1 ", "")
    # at most 15 significant digits: the round-off of CasADi's folded constants is not printed
    assert all(len(n.split("e")[0].replace(".", "").strip("0")) <= 15 for n in numbers(joined))
    assert texts["gamma6"] == "0" if path.endswith("standard.toml") else True


def test_panda_inertia_prints_what_check_reads_back():
    panda = sd.derive(sd.from_urdf(EXAMPLE_ROBOTS / "panda_description/urdf/panda.urdf", tip="panda_hand"))
    # rows 3 to 7: the long entries of the first two rows take a minute to print and check
    texts = {f"I[{i},{j}]": plain(panda, f"I[{i},{j}]") for i in range(3, 8) for j in range(i, 8)}
    assert_round_trip(panda, texts)


def test_symbolic_chain_prints_what_check_reads_back(arm3):
    texts = printed(arm3, SHOWN)
    assert "1/4 m1 a1^2" in texts["I[1,1]"] and "." not in " ".join(texts.values())
    assert_round_trip(arm3, texts)


def test_latex_of_any_expression(arm3):
    assert arm3.latex(arm3.I[2, 2]) == arm3.latex("I33")
    assert arm3.latex(ca.vertcat(arm3.I[2, 2], 0)).startswith(r"\begin{bmatrix}")
