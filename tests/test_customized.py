"""The customized form: every printout, read back by serialdyn's own formula reader and run
line by line, gives the derived term (the Euler–Lagrange one, derived independently of the
recursions the printout follows) at random states to 1e-12."""

import re
import subprocess
import sys
import warnings
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import serialdyn as sd
from serialdyn.notation import customized as cu
from pin_oracle import EXAMPLE_ROBOTS

EXAMPLES = Path(__file__).parent.parent / "examples"
TERMS = ("tau", "I", "h", "gamma", "gravity", "C")


def _puma():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sd.PhysicalConsistencyWarning)
        return sd.load(EXAMPLES / "puma560_standard.toml")


CHAINS = {
    "planar3r": lambda: sd.planar(3),
    "puma560": _puma,
    "panda": lambda: sd.load(EXAMPLE_ROBOTS / "panda_description/urdf/panda.urdf", tip="panda_hand"),
}


@pytest.fixture(scope="module", params=list(CHAINS))
def eom(request):
    return sd.derive(CHAINS[request.param]())


def states(eom, count=4, seed=7):
    rng = np.random.default_rng(seed)
    theta, dtheta, ddtheta = (rng.uniform(-2, 2, (count, eom.n)) for _ in range(3))
    params = {name: rng.uniform(0.5, 2.0) for name in eom.param_names}
    return theta, dtheta, ddtheta, params


def derived(eom, term, theta, dtheta, ddtheta, params):
    values = np.array([params[k] for k in eom.param_names]) if params else None
    return eom.evaluate(term, theta=theta, dtheta=dtheta, ddtheta=ddtheta, params=values)


def printed(eom, form, theta, dtheta, ddtheta, params):
    values = cu.evaluate(eom, form.text, theta, dtheta, ddtheta, params)
    return np.stack([values[name] for name in form.entries], axis=-1)


@pytest.mark.parametrize("term", TERMS)
def test_every_printout_reads_back_to_the_derived_term(eom, term):
    theta, dtheta, ddtheta, params = states(eom)
    form = eom.customized(term)
    expected = derived(eom, term, theta, dtheta, ddtheta, params)
    got = printed(eom, form, theta, dtheta, ddtheta, params).reshape(expected.shape)
    scale = max(1.0, np.abs(expected).max())
    assert np.abs(got - expected).max() <= 1e-12 * scale


@pytest.mark.parametrize("term", ["J(tool)", "J(tool, local)", "Jdot(tool)", "pose(tool)"])
def test_a_frame_s_terms_print_and_read_back(eom, term):
    """A frame's terms have the customized form too (serialdyn show --form customized, and
    the auto form of a large entry), J_{41} in LaTeX."""
    theta, dtheta, ddtheta, params = states(eom)
    form = eom.customized(term)
    values = np.array([params[k] for k in eom.param_names]) if params else None
    kind = {"J": "frame_jacobian", "Jdot": "frame_jacobian_dot_dtheta", "pose": "frame_pose"}[term.split("(")[0]]
    extra = {"reference": "local"} if "local" in term else {}
    inputs = (theta, dtheta) if kind == "frame_jacobian_dot_dtheta" else (theta,)
    expected = getattr(eom, kind)("tool", *inputs, params=values, **extra)
    got = printed(eom, form, theta, dtheta, ddtheta, params).reshape(expected.shape)
    assert np.abs(got - expected).max() <= 1e-12 * max(1.0, np.abs(expected).max())
    symbol = {"J": "J_{41}", "Jdot": r"(\dot{J} \dot{\theta})_{4}", "pose": "T_{14}"}[term.split("(")[0]]
    assert f"{symbol} &= " in form.latex


def test_one_entry_prints_only_what_it_reads(eom):
    theta, dtheta, ddtheta, params = states(eom, seed=8)
    whole, one = eom.customized("tau"), eom.customized(f"tau{eom.n}")
    assert one.entries == (f"tau{eom.n}",) and len(one.lines) < len(whole.lines)
    assert one.c_operations is None and whole.c_operations > 0
    expected = derived(eom, "tau", theta, dtheta, ddtheta, params)[:, -1]
    assert np.allclose(printed(eom, one, theta, dtheta, ddtheta, params)[:, 0], expected, rtol=1e-12, atol=1e-12)


def test_lines_are_short_and_end_in_the_entries(eom):
    form = eom.customized("tau")
    assert max(len(line.text) for line in form.lines) <= 2 * cu.LINE + 8
    assert [line.name for line in form.lines[-eom.n:]] == [f"tau{i + 1}" for i in range(eom.n)]
    # the recursion's names: ω and the joint moments of the links
    names = {line.name for line in form.lines}
    assert {"w2_z", "n2_z"} & names or {"w2_x", "n1_z"} <= names


def test_the_recursion_names_follow_the_seed_3r():
    form = sd.derive(sd.planar(3)).customized("tau")
    lines = dict(line.split(" = ", 1) for line in form.text.splitlines())
    assert lines["w3_z"] == "w2_z + dtheta3"            # ω_3 = ω_2 + θ̇_3 on a planar chain
    assert lines["dw2_z"] == "ddtheta1 + ddtheta2"
    assert lines["tau3"] == "N3_z"                      # the last joint carries its body only


def test_latex_is_an_align_block_of_the_same_lines():
    form = sd.derive(sd.planar(3)).customized("tau")
    latex = form.latex
    assert latex.startswith("\\begin{align}\n") and latex.endswith("\n\\end{align}")
    rows = latex.split("\n")[1:-1]
    assert len(rows) == len(form.lines) and all(" &= " in row for row in rows)
    assert r"\omega_{3z} &= \omega_{2z} + \dot{\theta}_{3}" in latex and r"\tau_{1} &= n_{1z}" in latex
    assert form._repr_latex_() == "$$" + latex.replace("{align}", "{aligned}") + "$$"
    assert latex.count(r"\left(") == latex.count(r"\right)")


def test_operations_of_the_printed_form_beside_the_c():
    eom = sd.derive(_puma())
    friction = eom.customized("friction")
    assert friction.operations == eom.n == friction.c_operations     # b_i θ̇_i
    for term in ("I", "h", "gamma", "gravity"):
        form = eom.customized(term)
        # the printout is the C's expression graph, shared nodes once, but each of the
        # recursion's steps apart: the C merges equal subexpressions across them (ca.cse),
        # which took the PUMA's I from 227 to 211 operations
        assert 0 < form.operations <= 1.1 * form.c_operations + 2, term
    assert "operations (generated C: " in str(eom.customized("tau")).splitlines()[0]


@pytest.mark.parametrize("value", [0.1, 1 / 3, 0.0028799999999999997, 6.02214076e23, 1e-300, 5e-324, 2.0, 9.81,
                                   -1.5e-8, 123456789012345.0])
def test_numbers_are_the_shortest_decimal_of_the_same_double(value):
    text = cu.number(abs(value))
    assert float(text) == abs(value) and len(text) <= len(repr(abs(value)))
    form_value = cu.read(sd.derive(sd.planar(1)), f"x = {text}")[0][1]
    assert float(form_value) == abs(value)


def test_numbers_that_are_integers_print_without_a_point():
    assert cu.number(2.0) == "2" and cu.number(0.0) == "0"


def test_a_printout_reads_names_only_after_they_are_defined():
    eom = sd.derive(sd.planar(2))
    with pytest.raises(sd.SerialdynError, match="read before it is given a value"):
        cu.evaluate(eom, "y = x + 1\nx = theta1", np.zeros((1, 2)))
    with pytest.raises(sd.SerialdynError, match="line 2.*not an assignment"):
        cu.read(eom, "x = theta1\nx + 1")
    with pytest.raises(sd.SerialdynError, match="line 1, column 5"):
        cu.read(eom, "x = zz + theta1")


def test_intermediate_names_never_take_a_name_of_the_chain(tmp_path):
    link = ('[[links]]\na = "t1"\nalpha = 0\nd = 0\ntheta = 0\nmass = "m1"\ncom = [0, 0, 0]\n'
            'inertia = [0, 0, "w2_z", 0, 0, 0]\n')
    (tmp_path / "two.toml").write_text('name = "two"\ntype = "dh"\ngravity = [0, -9.81, 0]\n' + link + link)
    eom = sd.derive(sd.load(tmp_path / "two.toml"))
    form = eom.customized("tau")
    names = [line.name for line in form.lines]
    assert {"t1", "w2_z"}.isdisjoint(names) and "w2_z_" in names and len(set(names)) == len(names)
    theta, dtheta, ddtheta, params = states(eom)
    expected = derived(eom, "tau", theta, dtheta, ddtheta, params)
    assert np.allclose(printed(eom, form, theta, dtheta, ddtheta, params), expected, rtol=1e-12, atol=1e-12)


def test_show_form_customized_on_the_command_line():
    result = subprocess.run([sys.executable, "-m", "serialdyn.cli", "show", str(EXAMPLES / "planar3r.toml"), "tau",
                             "--form", "customized"], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    header, *lines = result.stdout.strip().splitlines()
    assert re.fullmatch(r"# tau: \d+ lines, \d+ operations \(generated C: \d+\)", header)
    eom = sd.derive(sd.load(EXAMPLES / "planar3r.toml"))
    theta, dtheta, ddtheta, params = states(eom)
    values = cu.evaluate(eom, "\n".join(lines), theta, dtheta, ddtheta, params)
    expected = derived(eom, "tau", theta, dtheta, ddtheta, params)
    got = np.stack([values[f"tau{i + 1}"] for i in range(3)], -1)
    assert np.allclose(got, expected, rtol=1e-12, atol=1e-12)


# The scale guard
def test_the_expansion_bound_bounds_the_expansion():
    import sympy

    from serialdyn.notation.entries import entry, entry_names
    from serialdyn.notation.to_sympy import to_sympy

    for eom in (sd.derive(sd.planar(3)), sd.derive(_puma())):
        for name in entry_names(eom, "gravity") + ["I[2,2]", "h3", "tau3"][: 3 if eom.n == 3 else 2]:
            terms, chars = cu.expansion_bound(entry(eom, name))
            expanded = sympy.expand(to_sympy(entry(eom, name)))
            assert len(sympy.Add.make_args(expanded)) <= terms, name


def test_readable_entries_print_expanded_without_a_word():
    from serialdyn.notation.printing import latex

    eom = sd.derive(sd.planar(3))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for name in ("tau", "I", "C", "T", "gravity", "I[1,2]", "dVdtheta3"):
            assert eom.latex(name) == latex(eom, name), name


def test_an_entry_past_the_limit_says_so_and_prints_the_customized_form():
    from serialdyn.notation.printing import plain

    eom = sd.derive(sd.planar(3))
    form, note = cu.readable(eom, "tau", lambda name: plain(eom, name), limit=400)
    length = len(plain(eom, "tau1"))
    assert note == (f"tau1 expands to {length:,} characters, more than the 400 people read: tau in customized form "
                    "(form 'expanded' prints the expansion anyway)")
    assert form.text == cu.customized(eom, "tau").text


def test_a_large_entry_is_not_expanded_at_all():
    eom = sd.derive(_puma())
    expanded = []
    with pytest.warns(UserWarning, match=r"tau1 would expand to up to [\d,]+ terms, too many"):
        text = cu.latex(eom, "tau", "auto", expanded.append, None)
    assert expanded == [] and text.startswith("% tau1 would expand") and "\\begin{align}" in text
    assert eom.latex("tau1", form="customized") == eom.customized("tau1").latex
    with pytest.raises(sd.SerialdynError, match="form: 'short' is unknown"):
        eom.latex("tau", form="short")


def test_show_prints_a_large_term_in_customized_form_and_says_why():
    result = subprocess.run([sys.executable, "-m", "serialdyn.cli", "show", str(EXAMPLES / "puma560_standard.toml"),
                             "tau"], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    note, header, *lines = result.stdout.strip().splitlines()
    assert note.startswith("# tau1 would expand to up to") and header.startswith("# tau: ")
    assert lines[-1].startswith("tau6 = ") and max(map(len, lines)) < 200


def test_compare_checks_typed_lines_against_the_printout_s_names():
    eom = sd.derive(_puma())
    form = eom.customized("tau")
    names = {"C3": "c3", "S3": "s3", "QP3": "dtheta3", "WI12": "w2_x", "WI22": "w2_y", "WI13": "w3_x"}
    typed = {"WI13": "C3*WI12 + S3*WI22", "slipped": "C3*WI12 - S3*WI22"}
    names["slipped"] = "w3_x"
    result = cu.compare(eom, form, typed, names)
    assert result["WI13"] <= 1e-12 and result["slipped"] > 1e-3


def test_parameters_are_grouped_into_named_constants():
    lines = dict(line.split(" = ", 1) for line in sd.derive(sd.planar(3)).customized("tau").text.splitlines())
    # I3 + m3 (a3/2)^2, link 3's inertia about joint 3, once as a constant of its own
    grouped = next(name for name, text in lines.items() if text.startswith("I3 + m3 "))
    assert lines["N3_z"].startswith(f"{grouped} dw3_z")
    states = re.compile(r"\b(d*theta\d|[cs]\d|w\d_|dw\d_|dv\d_)")
    constants = [name for name, text in lines.items() if name.startswith("t") and not states.search(text)]
    assert grouped in constants and len(constants) >= 6


def test_show_latex_of_a_large_term_is_the_note_and_the_align_block():
    result = subprocess.run([sys.executable, "-m", "serialdyn.cli", "show", str(EXAMPLES / "puma560_standard.toml"),
                             "gravity", "--latex", "--form", "customized"], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("\\begin{align}\n") and r"\left(\frac{\partial V}{\partial \theta}\right)_{6}" in result.stdout
    auto = subprocess.run([sys.executable, "-m", "serialdyn.cli", "show", str(EXAMPLES / "puma560_standard.toml"),
                           "tau", "--latex"], capture_output=True, text=True)
    assert auto.returncode == 0 and auto.stdout.startswith("% tau1 would expand") and "would expand" in auto.stderr


@pytest.mark.parametrize("term", ["tau", "I", "C", "friction", "bias"])
def test_general_axes_prismatic_joints_and_friction_read_back(term):
    from random_chains import random_chain

    eom = sd.derive(random_chain(4, np.random.default_rng(4), prismatic=0.5, friction=True, armature=True))
    theta, dtheta, ddtheta, params = states(eom, seed=9)
    form = eom.customized(term)
    expected = derived(eom, term, theta, dtheta, ddtheta, params)
    got = printed(eom, form, theta, dtheta, ddtheta, params).reshape(expected.shape)
    assert np.abs(got - expected).max() <= 1e-12 * max(1.0, np.abs(expected).max())
    assert term != "friction" or "sign(dtheta1)" in form.text


def test_check_reads_a_printout_s_names_and_its_lines_exactly():
    eom = sd.derive(sd.planar(3))
    form = eom.customized("tau")
    lines = dict(line.split(" = ", 1) for line in form.text.splitlines())
    assert lines["tau3"] == "N3_z" and lines["dv3_x"] == "c3 (dv2_x - w2_z^2 a2) + s3 (dv2_y + dw2_z a2)"
    report = sd.check(eom, {
        "tau3": lines["N3_z"],                       # an entry in the printout's names: against the derivation
        "tau2": "n2_z + 1e-13 m3",                   # within any numeric screen, exactly wrong
        "dv3_x": "c3 (dv2_x - w2_z^2 a2) + s3 (dv2_y + dw2_z a2)",
        "dv3_y": "c3 (dv2_y + dw2_z a2) + s3 (dv2_x - w2_z^2 a2)",   # the sign of s3 slipped
        "w3_z": "dtheta1 + dtheta2 + dtheta3",       # an intermediate in the chain's symbols
    }, customized=form)
    assert report.ok == ["tau3", "dv3_x", "w3_z"] and report.wrong == ["tau2", "dv3_y"]
    assert report["tau2"].difference == r"1 \cdot 10^{-13} m_{3}"
    assert sd.check(eom, {"tau2": "n2_z + 1e-13 m3"}, rtol=1e-9, customized=form).ok == ["tau2"]


def test_check_reads_symoro_s_lines_through_their_names_on_the_puma_560():
    eom = sd.derive(_puma())
    form = eom.customized("tau")
    joint3 = eom.chain.joints[2]
    symoro_names = {"C3": "c3", "S3": "s3", "QP3": "dtheta3", "QDP3": "ddtheta3", "WI23": "w3_y", "WP12": "dw2_x",
                    "WP22": "dw2_y", "WP13": "dw3_x", "N33": "n3_z", "GAM3": "tau3", "FS3": 0,
                    "FV3": float(joint3.viscous), "IA3": float(joint3.armature), "slipped": "dw3_x"}
    typed = {"WP13": "C3*WP12 + QP3*WI23 + S3*WP22", "slipped": "C3*WP12 - QP3*WI23 + S3*WP22",
             "tau3": "FS3*sign(QP3) + FV3*QP3 + IA3*QDP3 + N33"}
    report = sd.check(eom, typed, customized=form, names=symoro_names)
    assert report.ok == ["WP13", "tau3"] and report.wrong == ["slipped"]
    assert report["slipped"].difference == r"-2 c_{23} \dot{\theta}_{1} \dot{\theta}_{3}"
    # the same lines, numerically: compare reads them the same way
    gaps = cu.compare(eom, form, typed, symoro_names)
    assert gaps["WP13"] <= 1e-12 and gaps["tau3"] <= 1e-9 and gaps["slipped"] > 1e-3


def test_check_names_the_field_of_an_unknown_intermediate():
    eom = sd.derive(sd.planar(3))
    form = eom.customized("tau")
    with pytest.raises(sd.SerialdynError, match=r"formulas\['tau3'\].*'w9_x' is not a name.*printout's lines"):
        sd.check(eom, {"tau3": "t2 dw3_z + w9_x"}, customized=form)
    with pytest.raises(sd.SerialdynError, match=r"formulas\['tau3'\].*'t2' is not a name"):
        sd.check(eom, {"tau3": "t2 dw3_z + w3_z"})                 # no printout: its names mean nothing
    with pytest.raises(sd.SerialdynError, match=r"formulas: key 'w9_x' is not a term or entry.*line of the printout"):
        sd.check(eom, {"w9_x": "0"}, customized=form)
    with pytest.raises(sd.SerialdynError, match=r"customized: .* is not a printout"):
        sd.check(eom, {"tau3": "0"}, customized=form.text)
    with pytest.raises(sd.SerialdynError, match=r"names: .* is not a dict"):
        sd.check(eom, {"tau3": "0"}, customized=form, names=["QP3"])
    with pytest.raises(sd.SerialdynError, match=r"names\['QP3'\]: .* is not a formula"):
        sd.check(eom, {"tau3": "0"}, names={"QP3": None})
    with pytest.raises(sd.SerialdynError, match=r"customized, line 1"):
        sd.check(eom, {"tau3": "0"}, customized=sd.derive(_puma()).customized("tau"))  # another chain's printout


@pytest.mark.parametrize("chain", ["planar3r", "puma560"])
def test_the_regressor_s_printout_reads_back_to_tau(chain):
    eom = sd.derive(CHAINS[chain]())
    reg = sd.regressor(eom, friction=True, armature=True)
    form = reg.customized()
    assert form.entries[0] == "Y[1,1]" and form.entries[-1] == f"Y[{eom.n},{reg.p}]"
    assert max(len(line) for line in form.text.splitlines()) < 200
    theta, dtheta, ddtheta, params = states(eom)
    values = cu.evaluate(eom, form.text, theta, dtheta, ddtheta, params)
    Y = np.stack([values[name] for name in form.entries], axis=-1).reshape(len(theta), eom.n, reg.p)
    values = np.array([params[k] for k in eom.param_names]) if params else None
    assert np.allclose(Y.reshape(-1, reg.p), reg.evaluate(theta, dtheta, ddtheta, values), rtol=0, atol=1e-12)
    # Y π is τ, friction and rotors included: the Euler–Lagrange τ, derived apart from the regressor
    tau = derived(eom, "tau", theta, dtheta, ddtheta, params)
    assert np.allclose(Y @ reg.parameter_values(values), tau, rtol=1e-12, atol=1e-12)


def test_the_energies_regressors_print_too_and_others_are_refused():
    eom = sd.derive(sd.planar(3))
    reg = sd.regressor(eom)
    theta, dtheta, _, params = states(eom)
    values = np.array([params[k] for k in eom.param_names])
    for name, numbers in (("y_T", reg.kinetic(theta, dtheta, values)), ("y_V", reg.potential(theta, values))):
        form = reg.customized(name)
        printed = cu.evaluate(eom, form.text, theta, dtheta, params=params)
        assert form.entries == tuple(f"{name}[{k + 1}]" for k in range(reg.p))
        assert np.allclose(np.stack([printed[k] for k in form.entries], axis=-1), numbers, rtol=0, atol=1e-12)
        assert f"{{{name}}}_{{12}} &= " in form.latex       # not the double subscript y_T_{12}
    with pytest.raises(sd.SerialdynError, match="name: 'Z' is not a regressor"):
        reg.customized("Z")
    with pytest.raises(sd.SerialdynError, match=r"value: reads \['x'\], which are not the chain's symbols"):
        cu.matrix(eom, ca.SX.sym("x"), "x")
