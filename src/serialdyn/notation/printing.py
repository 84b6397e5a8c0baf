"""LaTeX in textbook notation.

An expression is converted exactly into SymPy, brought to its trigonometric normal form
(a polynomial in c_i = cos θ_i, s_i = sin θ_i reduced modulo s_i² + c_i² - 1) and then
written the way books write it:

- sines and cosines recombined into those of sums of joint angles, c_{23} = cos(θ2 + θ3),
  s_{123}, whenever that takes fewer terms than products of c_i and s_i;
- terms grouped by products of joint rates and accelerations, (…) θ̇1 θ̇2, then by the
  link masses, m_2 (…), with common factors and signs taken out of each group;
- m1, a1, I1 as m_{1}, a_{1}, I_{1}, multi-letter names as lc2 -> l_{c2}, a parameter that
  would read as a shorthand (c2) upright, \\mathrm{c2};
- numbers in one style for a whole chain: exact fractions (\\frac{1}{4}) where every number
  of the chain is an integer or a book's fraction, else decimals, each the shortest that
  reads back as the same double (0.4318, 5.846e-5 as 5.846 \\cdot 10^{-5}); a fraction
  of a denominator above 1000, which only a formula brings in, as a decimal too;
- no terms of round-off size: where a chain's constants are floating point, a term whose
  coefficient is at most ROUND_OFF times the entry's size (bound()) is the round-off of
  terms that cancelled, and is left out.
"""

from dataclasses import dataclass
import decimal
from fractions import Fraction
import re

import casadi as ca
import sympy

from . import entries
from .to_sympy import TrigPolynomials, bound, fraction, number, symbol, to_sympy

# Order of factors in a printed term: m g a … θ c s … θ̈ θ̇ (sign, |x|, …)
_MASS, _GRAVITY, _PARAM, _JOINT, _TRIG, _ATOM, _RATE = range(7)
_RATE_NAME = re.compile(r"(dd|d)?theta(\d+)$")
_ANGLE_NAME = re.compile(r"theta(\d+)(?::(\d+))?$")
# Above this many CasADi operations in τ, a notebook shows only the structure of the equations.
_DISPLAY_LIMIT = 600
# Terms below this fraction of an entry's size (bound()) are round-off: below what changes the
# entry's value in doubles (2.2e-16 of its size per operation). On the PUMA 560 and the Panda
# such terms are below 1e-17 of the size, the dynamics' own terms above 1e-8.
ROUND_OFF = 1e-15
_BOOK_DENOMINATOR = 48
# In a chain of fractions, a number of a larger denominator (a difference of 1e-13 m3) is a decimal.
_FRACTION_DENOMINATOR = 1000
_NAME = re.compile(r"([A-Za-z])([A-Za-z]*\d*)$")
_GREEK = {"alpha", "beta", "gamma", "delta", "epsilon", "zeta", "eta", "iota", "kappa", "lambda", "mu", "nu",
          "xi", "rho", "sigma", "tau", "upsilon", "phi", "chi", "psi", "omega"}


@dataclass(frozen=True)
class Factor:
    """One factor of a printed term: its place in the order, and its LaTeX."""

    key: tuple
    tex: str

    @property
    def kind(self):
        return self.key[0]


@dataclass(frozen=True)
class Term:
    """coeff · Π factor^power."""

    coeff: Fraction
    factors: tuple  # ((Factor, power), ...) sorted by factor

    @staticmethod
    def of(coeff, powers):
        return Term(Fraction(coeff), tuple(sorted(((f, k) for f, k in powers.items() if k), key=lambda fk: fk[0].key)))

    def powers(self):
        return dict(self.factors)

    def key(self):
        trig = [(f.key, -k) for f, k in self.factors if f.kind == _TRIG]
        return (len(trig), trig, [(f.key, -k) for f, k in self.factors if f.kind != _TRIG])


class Notation:
    """What each symbol of a chain looks like in print."""

    def __init__(self, eom):
        bodies_masses = [b.mass for b in eom.chain.bodies]
        self.masses = {m.name() for m in bodies_masses if m.is_symbolic()}
        self.gravity = {s.name() for s in ca.symvar(eom.chain.gravity)}
        self.order = {name: k for k, name in enumerate(eom.param_names)}
        self.decimal = not all(_is_book_number(c) for c in _constants(eom.function("tau")))

    def number(self, q, tolerance=0):
        """A coefficient in this chain's number style (see the module's docstring), as a
        decimal the shortest within ``tolerance`` of q (0: that reads back as q's double)."""
        if q.denominator == 1:
            return str(q.numerator)
        if not self.decimal and q.denominator <= _FRACTION_DENOMINATOR:
            return rf"\frac{{{q.numerator}}}{{{q.denominator}}}"
        text = _shortest(q, tolerance)
        if "e" in text:
            mantissa, exponent = text.split("e")
            return rf"{mantissa} \cdot 10^{{{int(exponent)}}}"
        return text

    def symbol(self, x):
        name = x.name
        rate = _RATE_NAME.match(name)
        if rate:
            index = int(rate[2])
            tex = {None: r"\theta", "d": r"\dot{\theta}", "dd": r"\ddot{\theta}"}[rate[1]]
            kind = _JOINT if rate[1] is None else _RATE
            return Factor((kind, 0 if rate[1] == "dd" else 1, index), f"{tex}_{{{index}}}")
        kind = _MASS if name in self.masses else _GRAVITY if name in self.gravity else _PARAM
        return Factor((kind, self.order.get(name, len(self.order)), name), parameter_tex(name))

    def trig(self, kind, frequency, angles):
        """c_{23}-style factor for cos/sin of Σ k_x x (frequency: the k_x over angles)."""
        used = [(x, k) for x, k in zip(angles, frequency) if k]
        joints = [_joints(x) for x, _ in used]
        indices = sorted(i for j in joints if j for i in j)
        if all(k == 1 for _, k in used) and all(joints) and len(set(indices)) == len(indices):
            sep = "," if max(indices) > 9 else ""
            tex = f"{'c' if kind == 'cos' else 's'}_{{{sep.join(map(str, indices))}}}"
            return Factor((_TRIG, tuple(indices), kind), tex)
        return Factor((_TRIG, (99,) + tuple(frequency), kind), rf"\{kind}\left({self._angle(used)}\right)")

    def _angle(self, used):
        """Σ k_x x in LaTeX, 2 \\theta_{2} - \\theta_{3} (written directly: a chain prints thousands)."""
        out = ""
        for x, k in used:
            sign = "-" if k < 0 else "+" if out else ""
            size = "" if abs(k) == 1 else f"{abs(k)} "
            out += f"{' ' if out else ''}{sign}{' ' if out else ''}{size}{self.symbol(x).tex}"
        return out

    def atom(self, expression):
        names = self.names(expression.free_symbols)
        return Factor((_ATOM, str(expression)), sympy.latex(expression, symbol_names=names))

    def names(self, symbols):
        return {x: self.symbol(x).tex for x in symbols}


def parameter_tex(name):
    """A parameter as books print it: m1 -> m_{1}, lc2 -> l_{c2}, alpha1 -> \\alpha_{1}; never
    like the shorthands c_{2}, s_{23}: a parameter c2 is upright, \\mathrm{c2}."""
    match = _NAME.match(name)
    letters = re.match(r"[A-Za-z]*", name)[0]
    if match and letters not in _GREEK and match[2]:
        tex = f"{match[1]}_{{{match[2]}}}"
    else:
        tex = sympy.latex(sympy.Symbol(name))
    if re.match(r"[cs]_\{", tex):
        return r"\mathrm{" + name.replace("_", r"\_") + "}"
    return tex


def _constants(function):
    """The numbers of a casadi.Function's instructions."""
    return {function.instruction_constant(k) for k in range(function.n_instructions())
            if function.instruction_id(k) == ca.OP_CONST}


def _is_book_number(value):
    q = number(value)
    return q.is_Rational and _BOOK_DENOMINATOR % q.q == 0


def _shortest(q, tolerance=0):
    """The shortest decimal within ``tolerance`` of q, or else that reads back as the same
    double as q (Python's repr), in the exponent style of formulas (5.846e-5); q past the
    doubles in 17 digits."""
    try:
        text = repr(float(q))
        text = next((t for t in (f"{float(q):.{k}e}" for k in range(16)) if abs(Fraction(t) - q) <= tolerance),
                    text)
        if "e" in text and -5 < int(text.split("e")[1]) < 16:
            text = repr(float(text))
    except OverflowError:
        with decimal.localcontext() as context:
            context.prec = 17
            text = f"{decimal.Decimal(q.numerator) / decimal.Decimal(q.denominator):e}"
    if "e" in text:
        mantissa, exponent = text.split("e")
        return f"{mantissa.removesuffix('.0')}e{int(exponent)}"
    return text.removesuffix(".0")


def _joints(angle):
    """The joints whose angles add up to a symbol: theta2 -> (2,), theta2:4 -> (2, 3, 4)."""
    match = _ANGLE_NAME.match(angle.name)
    if not match:
        return None
    first = int(match[1])
    return tuple(range(first, int(match[2] or first) + 1))


def parallel_runs(chain):
    """Substitutions (by name) θ_k = θ_{i:k} - θ_{i:k-1} for each run i..k of parallel revolute joints,
    whose angles add up in every expression (θ_{i:k} = θ_i + … + θ_k, θ_{i:i} = θ_i)."""
    runs, first = {}, 0
    for k in range(1, chain.n):
        if not _parallel(chain.joints[k - 1], chain.joints[k]):
            first = k
        elif first != k:
            runs[f"theta{k + 1}"] = _theta(k, first) - _theta(k - 1, first)
    return runs


def _theta(k, first=None):
    """θ_{first+1:k+1} (0-based arguments), θ_{k+1} when first is k or None."""
    name = f"theta{k + 1}" if first in (None, k) else f"theta{first + 1}:{k + 1}"
    return sympy.Symbol(name, real=True)


def _parallel(previous, joint):
    """Both revolute, joint's axis (in the previous joint's frame) along the previous axis."""
    if previous.kind != "revolute" or joint.kind != "revolute" or not joint.rotation.is_constant():
        return False
    along = ca.DM(joint.rotation) @ ca.DM(joint.axis)
    return previous.axis.is_constant() and float(ca.dot(ca.DM(previous.axis), along)) > 1 - 1e-12


# From a normal form to printed terms
def terms(forms, form, notation, size=None):
    """The normal form num/den as printed Terms (recombined into c_{ij} where shorter),
    without the round-off of floating-point constants: terms at most ROUND_OFF times
    ``size`` (bound() of the expression), or of the largest term when no size is given."""
    num, den = form
    if not den.is_ground:
        raise _Fraction(num, den)
    scale = Fraction(1) / fraction(den.LC)
    products = _product_terms(forms, num, notation, scale)
    sums = _sum_terms(forms, num, notation, scale)
    # Sums of joint angles are the book's notation where they are all there is (planar
    # chains); products c_2 s_3 read better than cos(2θ2 - θ3)
    plain = all(f.key[1][0] != 99 for t in sums for f, _ in t.factors if f.kind == _TRIG)
    chosen = sums if plain and len(sums) <= len(products) else products
    if forms.inexact and chosen:
        # round-off in a numeric chain's constants, not part of the dynamics
        scale = Fraction(size) if size is not None else max(abs(t.coeff) for t in chosen)
        chosen = [t for t in chosen if abs(t.coeff) > Fraction(ROUND_OFF) * scale]
    return chosen


class _Fraction(Exception):
    def __init__(self, num, den):
        self.num, self.den = num, den


def _split(forms, monom, notation):
    """Exponents of c_x, s_x per angle, and the other factors' powers."""
    count = len(forms.angles)
    trig = tuple(zip(monom[:count], monom[count:2 * count]))
    powers = {}
    for (kind, x), k in zip(forms.kinds[2 * count:], monom[2 * count:]):
        if k:
            powers[notation.symbol(x) if kind == "symbol" else notation.atom(x)] = k
    return trig, powers


def _product_terms(forms, num, notation, scale):
    out = []
    for monom, coeff in num.items():
        trig, powers = _split(forms, monom, notation)
        for x, (c, s) in zip(forms.angles, trig):
            for kind, k in (("cos", c), ("sin", s)):
                if k:
                    unit = notation.trig(kind, [int(y == x) for y in forms.angles], forms.angles)
                    powers[unit] = k
        out.append(Term.of(fraction(coeff) * scale, powers))
    return out


def _sum_terms(forms, num, notation, scale):
    """Products of c_x, s_x rewritten as sums of cos/sin of sums of angles."""
    collected = {}
    for monom, coeff in num.items():
        trig, powers = _split(forms, monom, notation)
        for (kind, frequency), r in _linearized(trig).items():
            full = dict(powers)
            if any(frequency):
                full[notation.trig(kind, frequency, forms.angles)] = 1
            term = Term.of(1, full)
            collected[term.factors] = collected.get(term.factors, 0) + r * fraction(coeff) * scale
    return [Term(c, f) for f, c in collected.items() if c]


def _linearized(trig):
    """Π c_x^a s_x^b as {(cos|sin, frequency): coefficient}, by the product-to-sum rules."""
    n = len(trig)
    series = {("cos", (0,) * n): Fraction(1)}
    for j, (a, b) in enumerate(trig):
        unit = tuple(int(i == j) for i in range(n))
        for kind in ["cos"] * a + ["sin"] * b:
            series = _times(series, kind, unit)
    return series


def _times(series, kind, unit):
    """series · cos(u) or series · sin(u), with
    cos A cos B = ½[cos(A-B) + cos(A+B)], sin A sin B = ½[cos(A-B) - cos(A+B)],
    sin A cos B = ½[sin(A+B) + sin(A-B)], cos A sin B = ½[sin(A+B) - sin(A-B)]."""
    out = {}
    for (k, freq), r in series.items():
        plus = tuple(f + u for f, u in zip(freq, unit))
        minus = tuple(f - u for f, u in zip(freq, unit))
        half = r / 2
        if k == "cos" and kind == "cos":
            parts = (("cos", minus, half), ("cos", plus, half))
        elif k == "sin" and kind == "sin":
            parts = (("cos", minus, half), ("cos", plus, -half))
        elif k == "sin":
            parts = (("sin", plus, half), ("sin", minus, half))
        else:
            parts = (("sin", plus, half), ("sin", minus, -half))
        for kk, freq_, rr in parts:
            kk, freq_, rr = _canonical(kk, freq_, rr)
            if rr:
                out[(kk, freq_)] = out.get((kk, freq_), 0) + rr
    return {key: r for key, r in out.items() if r}


def _canonical(kind, freq, r):
    """cos(-A) = cos A, sin(-A) = -sin A, sin 0 = 0: the first nonzero frequency positive."""
    first = next((f for f in freq if f), 0)
    if first < 0:
        return kind, tuple(-f for f in freq), (r if kind == "cos" else -r)
    if first == 0 and kind == "sin":
        return kind, freq, 0
    return kind, freq, r


# From printed terms to LaTeX
def _factors_tex(factors):
    return " ".join(f.tex if k == 1 else (f"{{{f.tex}}}^{{{k}}}" if f.kind == _TRIG and "left" in f.tex
                                          else f"{f.tex}^{{{k}}}") for f, k in factors)


def _body(coeff, factors, number):
    """|coeff| Π factors, the sign left to the caller; number(q) prints the coefficient."""
    size, rest = abs(coeff), _factors_tex(factors)
    if not rest:
        return number(size)
    return rest if size == 1 else f"{number(size)} {rest}"


def _join(items):
    """(negative, body) pairs as one sum."""
    if not items:
        return "0"
    out = ("-" if items[0][0] else "") + items[0][1]
    for negative, body in items[1:]:
        out += (" - " if negative else " + ") + body
    return out


def _divide(term, powers, coeff):
    mine = term.powers()
    return Term.of(term.coeff / coeff, {f: mine.get(f, 0) - powers.get(f, 0) for f in mine})


def _common(terms):
    """The factor common to all terms, as books take it out: the masses and g present in
    each, the sign when all are negative, the size of the coefficients when all the same."""
    first = [f for f in terms[0].powers() if f.kind in (_MASS, _GRAVITY)]
    powers = {f: min(t.powers().get(f, 0) for t in terms) for f in first}
    sizes = {abs(t.coeff) for t in terms}
    coeff = sizes.pop() if len(sizes) == 1 else Fraction(1)
    return (-coeff if all(t.coeff < 0 for t in terms) else coeff), {f: k for f, k in powers.items() if k}


def _grouped(outside, inner, number, after=False, masses=True):
    """outside · (Σ inner) as one (negative, body) item, common factors taken out; the
    outside factors go behind the parentheses when ``after`` (rates), else in front."""
    coeff, common = _common(inner)
    inner = [_divide(t, common, coeff) for t in inner]
    if len(inner) == 1:
        merged = Term.of(coeff * inner[0].coeff, _merge(inner[0].powers(), common, outside))
        return merged.coeff < 0, _body(merged.coeff, merged.factors, number)
    front = Term.of(1, _merge(common, {} if after else outside)).factors
    behind = Term.of(1, outside if after else {}).factors
    parts = [_body(coeff, front, number) if front or abs(coeff) != 1 else "",
             rf"\left({_join(_items(inner, number, masses))}\right)", _factors_tex(behind)]
    return coeff < 0, " ".join(part for part in parts if part)


def _merge(*powers):
    out = {}
    for p in powers:
        for f, k in p.items():
            out[f] = out.get(f, 0) + k
    return out


def _items(terms, number, masses=True):
    """A sum's (negative, body) items: terms without a mass first, then m_i (…) per mass."""
    loose, groups = [], {}
    for t in terms:
        mass = [f for f, k in t.factors if f.kind == _MASS]
        if masses and len(mass) == 1 and t.powers()[mass[0]] == 1:
            groups.setdefault(mass[0], []).append(_divide(t, {mass[0]: 1}, Fraction(1)))
        else:
            loose.append(t)
    items = [(t.coeff < 0, _body(t.coeff, t.factors, number)) for t in sorted(loose, key=Term.key)]
    for mass in sorted(groups, key=lambda f: f.key):
        items.append(_grouped({mass: 1}, sorted(groups[mass], key=Term.key), number, masses=False))
    return items


def _rates_key(rates):
    """θ̈ terms first, then θ̇1² θ̇1θ̇2 … by degree, the rate-free part last."""
    powers = {f.key: k for f, k in rates.items()}
    accelerations = [k for k in powers if k[1] == 0]
    degree = sum(powers.values())
    return (0 if accelerations else 1 if degree else 2, -degree,
            sorted(((key[1], key[2], -k) for key, k in powers.items())))


def sum_tex(terms, number):
    """Σ terms grouped by products of joint rates, then by mass; number(q) prints a coefficient."""
    by_rates = {}
    for t in terms:
        rates = {f: k for f, k in t.factors if f.kind == _RATE}
        key = Term.of(1, rates).factors
        by_rates.setdefault(key, []).append(_divide(t, rates, Fraction(1)))
    items = []
    for key in sorted(by_rates, key=lambda r: _rates_key(dict(r))):
        inner = by_rates[key]
        items += _items(inner, number) if not key else [_grouped(dict(key), inner, number, after=True)]
    return _join(items)


def form_tex(forms, form, notation, size=None):
    """LaTeX of one normal form (of an expression of ``size``, see terms())."""
    return _printed(forms, form, notation, size)[1]


def _printed(forms, form, notation, size=None):
    """(number of terms, LaTeX) of one normal form."""
    try:
        chosen = terms(forms, form, notation, size)
        # digits of round-off size go as the terms do
        tolerance = Fraction(ROUND_OFF) * Fraction(size) if forms.inexact and size is not None else 0
        return len(chosen), sum_tex(chosen, lambda q: notation.number(q, tolerance))
    except _Fraction as split:
        one = forms.ring.one
        num, den = (form_tex(forms, (p, one), notation, size) for p in (split.num, split.den))
        return float("inf"), rf"\frac{{{num}}}{{{den}}}"


def texts(eom, value):
    """LaTeX of each entry of an SX: in the joint angles, or in sums of the angles of
    parallel joints (θ_2 + θ_3 of an elbow, as c_{23}), whichever takes fewer terms."""
    notation, runs = Notation(eom), parallel_runs(eom.chain)
    meanings = [symbol] + ([lambda name: runs.get(name, symbol(name))] if runs else [])
    candidates = []
    for meaning in meanings:
        converted = to_sympy(value, meaning)
        flat = list(converted) if isinstance(converted, sympy.MatrixBase) else [converted]
        forms = TrigPolynomials(flat)
        candidates.append([_printed(forms, forms(e), notation, bound(e)) for e in flat])
    return [min(options, key=lambda o: o[0])[1] for options in zip(*candidates)]


def matrix_tex(rows):
    """A bmatrix of LaTeX entries, rows of columns."""
    return r"\begin{bmatrix} " + r" \\ ".join(" & ".join(row) for row in rows) + r" \end{bmatrix}"


def latex(eom, name):
    """LaTeX of a term or entry ("tau", "I[1,1]", "h2"), or of any casadi.SX of the chain's
    symbols (a twist, a momentum, T - V), in textbook notation."""
    return expression_latex(eom, name if isinstance(name, (ca.SX, ca.DM)) else entries.entry(eom, name))


def expression_latex(eom, value):
    """LaTeX of any SX in the chain's symbols (a twist, a momentum, T - V…), as latex() does."""
    value = ca.SX(value)
    rows, cols = value.shape
    flat = iter(texts(eom, value))
    # SymPy matrices flatten row by row
    table = [[next(flat) for _ in range(cols)] for _ in range(rows)]
    return table[0][0] if (rows, cols) == (1, 1) else matrix_tex(table)


def repr_latex(eom):
    """The equations of motion, τ_i = …, for Jupyter (their structure only for large chains)."""
    structure = (r"\mathbf{I}(\boldsymbol{\theta})\ddot{\boldsymbol{\theta}} + \mathbf{h} - \frac{1}{2}\boldsymbol{\gamma}"
                 r" + \frac{\partial V}{\partial \boldsymbol{\theta}}"
                 + (r" + \frac{\partial D}{\partial \dot{\boldsymbol{\theta}}}" if eom.chain.has_friction else "") + r" = \boldsymbol{\tau}")
    size = eom.function("tau").n_instructions()
    if size > _DISPLAY_LIMIT:
        return f"$${structure}$$"
    lines = [rf"\tau_{{{i + 1}}} &= {tex}" for i, tex in enumerate(texts(eom, eom.tau))]
    return r"$$\begin{aligned} " + r" \\ ".join(lines) + r" \end{aligned}$$"


def repr_html(eom):
    """A heading naming the chain, then the equations (MathJax typesets the $$…$$)."""
    chain = eom.chain
    params = ", ".join(chain.param_names) or "none"
    heading = (f"<p><b>Equations of motion</b> of <code>{_html(chain.name)}</code>: {chain.n} joints, "
               f"parameters {_html(params)}</p>")
    return heading + f"<div>{_html(repr_latex(eom))}</div>"


def _html(text):
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


# LaTeX of the printer -> the plain text sd.check reads back (c23, dtheta1, a1^2, 1/4 m1).
_PLAIN = [
    (re.compile(r"(\d) \\cdot 10\^\{(-?\d+)\}"), r"\1e\2"),
    (re.compile(r"\\(dd|d)ot\{\\theta\}_\{(\d+)\}"), lambda m: f"{m[1]}theta{m[2]}"),
    (re.compile(r"\\theta_\{(\d+)\}"), r"theta\1"),
    (re.compile(r"\\frac\{([^{}]*)\}\{([^{}]*)\}"), r"(\1)/(\2)"),
    (re.compile(r"\\left\(|\\left\||\\right\)|\\right\|"), lambda m: m[0][-1]),
    (re.compile(r"\\operatorname\{(\w+)\}\{\(([^()]*)\s*\)\}"), r"\1(\2)"),
    (re.compile(r"\\(sin|cos)\b"), r"\1"),
    (re.compile(r"([A-Za-z]+)_\{(\w+)\}"), r"\1\2"),
    (re.compile(r"\{([^{}]*)\}\^\{(-?\d+)\}"), r"(\1)^\2"),
    (re.compile(r"\^\{(-?\d+)\}"), r"^\1"),
    (re.compile(r"\((\d+)\)/\((\d+)\)"), r"\1/\2"),
]


_SHORTHAND = re.compile(r"(?<![A-Za-z\\])([cs])_\{([0-9,]+)\}")


def _plain_shorthand(kind, joints, params):
    """c_{23} as c23, unless a parameter is called that or a joint has two digits: cos(theta2 + theta3)."""
    name = kind + "".join(joints)
    if name not in params and all(len(j) == 1 for j in joints):
        return name
    return f"{'cos' if kind == 'c' else 'sin'}({' + '.join(f'theta{j}' for j in joints)})"


def plain(eom, name):
    """One entry in plain text, in the notation of ``latex`` and of ``sd.check``'s formulas."""
    text = latex(eom, name)
    # parameters by their names first: l_{c2} is lc2, \mathrm{c2} the parameter c2
    printed = {parameter_tex(p): p for p in eom.param_names}
    for tex in sorted((t for t, p in printed.items() if t != p), key=len, reverse=True):
        text = text.replace(tex, printed[tex])
    text = _SHORTHAND.sub(lambda m: _plain_shorthand(m[1], m[2].split(",") if "," in m[2] else list(m[2]),
                                                                 eom.param_names), text)
    for pattern, replacement in _PLAIN:
        text = pattern.sub(replacement, text)
    return " ".join(text.split())
