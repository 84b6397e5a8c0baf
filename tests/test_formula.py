"""Formulas as typed from a book: shorthands, implicit products, and errors that point."""

import time

import casadi as ca
import pytest
import sympy

import serialdyn as sd
from serialdyn.notation.formula import Names, from_sympy, parse

t1, t2, t3, d1, d2, dd3, a1, a2, a3, m1, m2, m3, I1, I2, g = sympy.symbols(
    "theta1 theta2 theta3 dtheta1 dtheta2 ddtheta3 a1 a2 a3 m1 m2 m3 I1 I2 g", real=True)


@pytest.fixture(scope="module")
def names():
    return Names(3, sd.planar(3).param_names)


def read(text, names):
    return parse(text, names, "formulas['x']")


@pytest.mark.parametrize("text, expected", [
    ("c2", sympy.cos(t2)),
    ("s23", sympy.sin(t2 + t3)),
    ("c123", sympy.cos(t1 + t2 + t3)),
    ("s21", sympy.sin(t1 + t2)),
    ("sin(theta1 + theta2) cos theta3", sympy.sin(t1 + t2) * sympy.cos(t3)),
    ("dtheta1 dtheta2 + ddtheta3", d1 * d2 + dd3),
    ("1/4 m1 a1^2", m1 * a1**2 / 4),
    ("0.25 m1 a1**2", m1 * a1**2 / 4),
    ("2a1a2c2", 2 * a1 * a2 * sympy.cos(t2)),
    ("m2a1a2s2", m2 * a1 * a2 * sympy.sin(t2)),
    ("m2(a1^2 + a1 a2 c2)", m2 * (a1**2 + a1 * a2 * sympy.cos(t2))),
    ("1/2 [m2 (a2^2)] + {m3}", m2 * a2**2 / 2 + m3),
    ("-a1^2", -(a1**2)),
    ("a1^-2", a1**-2),
    ("a1^2^3", a1**8),
    ("m1 · g × a1", m1 * g * a1),
    ("a1 - -a2", a1 + a2),
    ("9.81 m1", sympy.Rational(981, 100) * m1),
    ("1e-3 I1", I1 / 1000),
    ("sqrt(a1^2)", sympy.sqrt(a1**2)),
    ("pi/2", sympy.pi / 2),
])
def test_reads_book_notation(names, text, expected):
    assert sympy.simplify(read(text, names) - expected) == 0


def test_numbers_are_exact(names):
    assert read("0.1 + 0.2", names) == sympy.Rational(3, 10)


@pytest.mark.parametrize("text, culprit, column", [
    ("m1 + x1", "'x1' is not a name", 6),
    ("m2a1b2", "'b2' is not a name", 5),
    ("c14", "'c14' names joints 1, 4", 1),
    ("c22", "'c22' names joints 2, 2", 1),
    ("dtheta4", "'dtheta4' names joints 4", 1),
    ("(a1 + a2", "expected ')' to close the '(' of column 1", 9),
    ("[a1 + a2)", "expected ']'", 9),
    ("a1 +", "the formula ends too early", 5),
    ("a1 a2)", "unexpected ')'", 6),
    ("a1 $ a2", "'$' is not part of a formula", 4),
    ("cos + 1", "cos needs an argument", 5),
    ("   ", "the formula is empty", 1),
    ("a1 theta01", "'theta01' is not a name", 4),      # had become a symbol other than theta1
    ("a1 theta" + "1" * 5000, "'" + "1" * 4999 + "' is not a name", 10),   # theta1, then past int()'s 4300 digits
    ("2 \u0661", "'\u0661' is not part of a formula", 3),        # Arabic-Indic 1, which \\d took for 1
    ("\uff11 a1", "'\uff11' is not part of a formula", 1),       # fullwidth 1
])
def test_errors_point_at_the_culprit(names, text, culprit, column):
    with pytest.raises(sd.SerialdynError) as error:
        read(text, names)
    message = str(error.value)
    assert message.startswith(f"formulas['x'], column {column}: {culprit}")
    caret = message.splitlines()[-1]
    assert caret.index("^") - 4 == column - 1


def test_unknown_name_lists_what_is_expected(names):
    with pytest.raises(sd.SerialdynError, match=r"expected the chain's parameters \(a1, a2, a3, m1"):
        read("m1 q", names)


def test_ambiguous_runs_are_refused():
    names = Names(2, ("a", "ab", "bc", "c"))
    with pytest.raises(sd.SerialdynError, match=r"'abc' is ambiguous: it reads as 'a bc' or as 'ab c'"):
        parse("abc + 1", names, "f")
    a, bc = sympy.symbols("a bc", real=True)
    assert parse("a bc", names, "f") == a * bc


def test_long_runs_of_letters_are_split_in_linear_time():
    """A run as long as a formula may be: split into the names a person sees in it, or refused
    at the first letter that starts no name, in well under a second a run (it was quadratic:
    8 s for 4,000 letters, hours for 100,000)."""
    names = Names(3, sd.planar(3).param_names)
    start = time.perf_counter()
    assert names.split("m1" * 50_000) == (["m1"] * 50_000, None)
    assert names.split("a1c23" * 20_000) == (["a1", "c23"] * 20_000, None)
    assert names.split("m1" * 49_999 + "x") == (None, (99_998, "'x' is not a name"))
    assert names.split("x" * 100_000)[1][0] == 0
    assert time.perf_counter() - start < 10


def test_ambiguities_are_found_past_a_long_unique_prefix():
    names = Names(2, ("a", "ab", "bc", "c"))
    assert names.split("a" * 1000 + "abc")[1][1].endswith("is ambiguous: it reads as "
                                                         f"'{'a ' * 1000}a bc' or as '{'a ' * 1000}ab c'; separate the names")


def test_a_parameter_name_wins_over_a_shorthand():
    names = Names(2, ("c1", "m1"))
    assert parse("c1 m1", names, "f") == sympy.Symbol("c1", real=True) * sympy.Symbol("m1", real=True)
    assert parse("s1", names, "f") == sympy.sin(t1)


def test_sympy_formulas_are_read_by_name(names):
    x = sympy.Symbol("c23") * sympy.Symbol("m2") + 0.5 * sympy.Symbol("theta1")
    assert from_sympy(x, names, "f") == sympy.cos(t2 + t3) * m2 + t1 / 2
    with pytest.raises(sd.SerialdynError, match=r"f: symbol 'q' is not a name of this chain"):
        from_sympy(sympy.Symbol("q") + 1, names, "f")


def test_formula_must_be_text(names):
    with pytest.raises(sd.SerialdynError, match="is not a formula"):
        parse(ca.SX.sym("x"), names, "f")


@pytest.mark.parametrize("text, message", [
    ("9^9^9^9", r"column 7: the exponent 9 is not a number from -8 to 8"),
    ("c2^theta1", r"column 4: the exponent theta1 is not a number from -8 to 8"),
    ("a1/(a2 - a2)", r"the formula divides by zero; expected a finite expression"),
    ("(a1 + a2 + a3 + m1 + m2 + m3 + g)^8 (a1 + a2 + a3 + m1 + m2 + m3 + g)^8",
     r"the formula expands to more than 5000 terms"),
    ("(" * 2000 + "a1" + ")" * 2000, r"nested too deeply"),
    ("a1+" * 40000 + "a1", r"a formula of 120002 characters; expected at most 100000"),
], ids=["tower", "symbolic exponent", "zero", "expansion", "nesting", "length"])
def test_formulas_that_would_not_finish_are_refused(names, text, message):
    with pytest.raises(sd.SerialdynError, match=message):
        read(text, names)


def test_sympy_formulas_are_bounded_too(names):
    with pytest.raises(sd.SerialdynError, match=r"divides by zero"):
        from_sympy(a1 / sympy.Integer(0), names, "formulas['x']")


def test_sign_reads_as_in_printed_friction(names):
    assert read("m1 sign(dtheta1)", names) == m1 * sympy.sign(d1)


def test_theta_as_people_type_it(names):
    assert read("θ1 + θ\u03071 θ\u03082 + ϑ3", names) == t1 + d1 * sympy.Symbol("ddtheta2", real=True) + t3
    assert read("m1θ\u03071", names) == m1 * d1
    with pytest.raises(sd.SerialdynError, match=r"column 4: 'theta4' names joints 4"):
        read("a1 θ4", names)
    with pytest.raises(sd.SerialdynError, match=r"'ω' is not part of a formula; type θ1, θ̇1, θ̈1 as theta1"):
        read("ω1", names)


def test_numbers_of_16_digits_are_doubles(names):
    assert read("0.3333333333333333 m1", names) == m1 / 3
    assert read("0.1 m1", names) == m1 / 10
    assert read("0.12345678901234567 m1", names).is_Mul  # a Float, the double itself


@pytest.mark.parametrize("text, message", [
    ("1e999999999", r"column 1: 1e999999999 is beyond the range of doubles"),
    ("1e5000 a1", r"column 1: 1e5000 is beyond the range of doubles"),
    ("1e-400", r"beyond the range of doubles"),
    ("1" + "0" * 400, r"beyond the range of doubles"),
    ("(" * 9 + "2" + ")^8" * 9, r"a number beyond the range of doubles"),
    ("(" * 9 + "a1 + 1" + ")^8" * 9, r"expands to more than 5000 terms"),
    ("(((s1^8)^8)^8)", r"degree above 64"),
    ("c123^8 s123^8", r"expands to more than 5000 terms"),
    ("sin(1000 theta1)", r"expands to more than 5000 terms"),
    ("sqrt(-1)", r"I is not a real number"),
    ("(-8)^(1/3)", r"is not a real number"),
    ("1e300 1e300 a1", r"a number beyond the range of doubles"),
    ("0/0 + a1", r"divides by zero"),
], ids=["1e999999999", "1e5000", "underflow", "401 digits", "number tower", "symbol tower", "degree",
        "trig expansion", "multiple angle", "sqrt(-1)", "cube root", "product", "0/0"])
def test_formulas_that_would_not_finish_or_are_not_real_are_refused(names, text, message):
    with pytest.raises(sd.SerialdynError, match=message):
        read(text, names)


def test_sympy_functions_are_from_a_list(names):
    with pytest.raises(sd.SerialdynError, match=r"f\(a1\) is not a function a formula may use"):
        from_sympy(sympy.Function("f")(a1), names, "f")
    with pytest.raises(sd.SerialdynError, match=r"is not a function a formula may use"):
        from_sympy(sympy.Integral(a1, a1), names, "f")
    with pytest.raises(sd.SerialdynError, match=r"beyond the range of doubles"):
        from_sympy(sympy.Float("1e400") * a1, names, "f")
