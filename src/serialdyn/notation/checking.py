"""Checking people's formulas against the derivation: ``sd.check(eom, formulas)``.

A formula matches its entry when formula - derived is identically zero as a function of
θ, θ̇, θ̈ and the parameters. Evaluation at random points is the first screen, and finds
a point where a wrong formula differs; the verdict itself is exact: both sides are
converted into SymPy and brought to the normal form modulo s_i² + c_i² - 1
(to_sympy.TrigPolynomials), where the difference is zero if and only if it vanishes
everywhere. A chain whose constants are floating point (not simple fractions) is judged
up to their round-off, relative 1e-9.
"""

from collections.abc import Mapping
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from fractions import Fraction
import html
import math

import casadi as ca
import numpy as np
import sympy

from ..errors import SerialdynError, describe
from ..mechanics.lagrange import EulerLagrange
from . import entries
from .customized import Typed
from .formula import bounded, from_sympy, meaning
from .printing import Notation, form_tex
from .to_sympy import TrigPolynomials, bound, fraction, number, symbol, to_sympy

_POINTS = 4
_ROUND_OFF = 1e-9


@dataclass(frozen=True)
class EntryCheck:
    """The verdict on one formula.

    formula: the formula as read (SymPy); derived: the library's entry (SymPy);
    difference: LaTeX of formula - derived in textbook notation ("0" when ok);
    point: values of θ, θ̇, θ̈ and the parameters where the two differ (None when ok),
    with the two values there in formula_value and derived_value; variables: the names
    either side depends on (the values a reader needs from point).
    """

    name: str
    ok: bool
    formula: sympy.Expr
    derived: sympy.Expr
    printed: Callable = field(repr=False, compare=False)
    difference: str
    point: dict = None
    formula_value: float = None
    derived_value: float = None
    variables: tuple = ()

    @cached_property
    def formula_tex(self):
        """The formula in textbook LaTeX (printed on demand: a long entry takes seconds)."""
        return self.printed()

    def where(self):
        """Where formula and derivation differ, in words ("" when they match)."""
        if self.ok:
            return ""
        values = ", ".join(f"{k} = {v:g}" for k, v in self.point.items() if k in self.variables)
        return (f"at {values or 'any point'}: the formula gives {self.formula_value:.6g}, "
                f"the derivation {self.derived_value:.6g}")


class CheckReport:
    """Verdicts of sd.check, in the order the formulas were given."""

    def __init__(self, results):
        self.results = tuple(results)

    @property
    def ok(self):
        """Names of the formulas that match."""
        return [r.name for r in self.results if r.ok]

    @property
    def wrong(self):
        """Names of the formulas that do not match."""
        return [r.name for r in self.results if not r.ok]

    def __getitem__(self, name):
        for r in self.results:
            if r.name == name:
                return r
        raise KeyError(name)

    def __iter__(self):
        return iter(self.results)

    def __len__(self):
        return len(self.results)

    def __repr__(self):
        lines = [f"<serialdyn.CheckReport: {self._summary()}>"]
        for r in self.results:
            lines.append(f"  {r.name}: ok" if r.ok else
                         f"  {r.name}: WRONG, formula - derived = {r.difference}; {r.where()}")
        return "\n".join(lines)

    def _summary(self):
        return f"{len(self.ok)} ok, {len(self.wrong)} wrong"

    def _repr_html_(self):
        rows = "".join(
            f"<tr><td>{html.escape(r.name)}</td><td>{'ok' if r.ok else '<b>wrong</b>'}</td>"
            f"<td>{'' if r.ok else '$' + html.escape(r.difference) + '$'}</td><td>{html.escape(r.where())}</td></tr>"
            for r in self.results)
        head = "<tr><th>entry</th><th>verdict</th><th>formula − derived</th><th>where they differ</th></tr>"
        return f"<p>{self._summary()}</p><table>{head}{rows}</table>"

    def _repr_markdown_(self):
        rows = [f"{self._summary()}", "", "| entry | verdict | formula − derived | where they differ |",
                "| --- | --- | --- | --- |"]
        rows += [f"| {r.name} | {'ok' if r.ok else '**wrong**'} | {'' if r.ok else '$' + r.difference + '$'} "
                 f"| {r.where()} |" for r in self.results]
        return "\n".join(rows)


def check(eom, formulas, rtol=None, customized=None, names=None):
    """Compare formulas that people write with the derivation, entry by entry.

    eom: sd.EquationsOfMotion (from sd.derive).
    formulas: a dict from an entry's name to a formula. Names: ``I11`` or ``I[1,1]``,
    ``Idot12``, ``Iprime23``, ``C[1,2]`` (entries of I, İ, I' = ∂(I θ̇)/∂θ and the Christoffel
    matrix), ``h2``, ``gamma3``, ``dVdtheta1`` (or ``gravity1``), ``friction1``, ``tau1`` (the
    left-hand side of equation 1), ``T``, ``V``. A formula is a string as typed from a book
    (``"I3 + 1/4 m3 a3^2"``, ``"m2 a1 a2 s2 dtheta1"``, θ̇1 for dtheta1; see
    docs/notation.md), a SymPy expression whose symbols are named like the strings' names
    (m2, theta1, c23), or a casadi.SX in the chain's symbols.
    rtol: None (the default) for exact verdicts: formula - derived must be identically zero
    (up to round-off, relative 1e-9, where the chain's constants or the formula's 16-digit
    numbers are floating point). A number such as 1e-3 accepts typed textbook numbers:
    every coefficient of formula - derived, in the normal form modulo s_i² + c_i² - 1, at
    most rtol times the largest coefficient of either side (so terms smaller than that may
    be missing too).
    customized: a printout, eom.customized(term), whose line names (w3_x, dw3_x, t12, tau3) the
    formulas may read: each is replaced by its line, down to the chain's symbols, before the
    verdict; a key may also be one of its lines (an intermediate: the typed formula is checked
    against the printout's line). Entries are checked against the derivation, never the printout.
    names: another program's names in the formulas (SYMORO's {"QP3": "dtheta3", "WP13": "dw3_x"}),
    each a formula in the chain's and the printout's names, replaced in the formulas' text; a
    key may be one of them (checked against its formula), as in customized.compare.

    Returns a CheckReport: ``report.ok`` and ``report.wrong`` (names in the order given),
    ``report[name]`` an EntryCheck (ok, formula and derived as SymPy, formula_tex,
    difference: formula - derived in textbook LaTeX, point, formula_value, derived_value
    where the two differ, where()). Every formula gets a verdict or a SerialdynError, in a
    time that the formula's bounds keep finite (docs/checking.md).
    """
    if not isinstance(eom, EulerLagrange):
        raise SerialdynError(f"eom: {describe(eom)} is not equations of motion; expected sd.derive(chain)")
    if not isinstance(formulas, Mapping):
        raise SerialdynError(f"formulas: {describe(formulas)} is not a dict; expected a dict from an "
                             "entry's name (I11, h2, tau1, T...) to a formula")
    tolerance = _tolerance(rtol)
    reader = Typed(eom, customized, names)
    notation = Notation(eom)
    points = _points(eom)
    return CheckReport(_verdict(eom, name, _read(formula, reader, f"formulas[{name!r}]"), target, notation, points,
                                tolerance)
                       for name, formula, target in ((n, f, _target(eom, reader, n)) for n, f in formulas.items()))


def _tolerance(rtol):
    if rtol is None:
        return None
    if isinstance(rtol, bool) or not isinstance(rtol, (int, float)) or not 0 <= rtol < 1:
        raise SerialdynError(f"rtol: {describe(rtol)} is not a tolerance; expected None or a number in [0, 1)")
    return float(rtol)


def _target(eom, reader, name):
    """What a key's formula is checked against: its entry of the derivation (SX), else the
    printout's line or the alias it names, in the chain's symbols (SymPy)."""
    if isinstance(name, str) and name in reader.aliases:
        return reader.expand(reader.read(name, f"names[{name!r}]"), f"names[{name!r}]")
    try:
        entries.parse(eom, name)
    except SerialdynError as error:
        if isinstance(name, str) and reader.defines(name):
            return reader.expand(reader.read(name, f"customized: line {name}"), f"customized: line {name}")
        lines = " or a line of the printout (customized=)" if reader.lines else ""
        raise SerialdynError(f"formulas: key {str(error).removeprefix('name: ')}{lines}") from None
    value = entries.entry(eom, name)
    if value.shape != (1, 1):
        raise SerialdynError(f"formulas: key {name!r} names the whole {value.shape[0]}x{value.shape[1]} "
                             f"term; expected one of its entries, such as {name}1 or {name}[1,1]")
    return value


def _read(formula, reader, field):
    """A formula as SymPy in the chain's symbols (a printout's names replaced by their lines)."""
    return reader.expand(_typed(formula, reader, field), field)


def _typed(formula, reader, field):
    """A formula as SymPy in the chain's and the printout's names."""
    names = reader.names
    if isinstance(formula, str):
        return reader.read(formula, field)
    if isinstance(formula, (ca.SX, ca.DM)):
        if formula.shape != (1, 1):
            raise SerialdynError(f"{field}: a casadi.SX of shape {formula.shape}; expected a scalar")
        return to_sympy(ca.SX(formula), lambda name: meaning(name, names, field))
    if isinstance(formula, sympy.Basic):
        if not isinstance(formula, sympy.Expr):
            raise SerialdynError(f"{field}: {describe(formula)} is not a SymPy expression; expected a scalar")
        return from_sympy(formula, names, field)
    if isinstance(formula, int) and not isinstance(formula, bool):
        return bounded(sympy.Integer(formula), field)          # 10**400 is past the doubles
    if isinstance(formula, float) and math.isfinite(formula):
        return number(formula)
    raise SerialdynError(f"{field}: {describe(formula)} is not a formula; expected a string, "
                         "a SymPy expression or a casadi.SX")


def _variables(eom):
    """(CasADi inputs, the matching SymPy symbols, their names) of every variable."""
    groups = [eom.theta, eom.dtheta, eom.ddtheta, eom.params]
    flat = [g[k] for g in groups for k in range(g.numel())]
    names = [v.name() for v in flat]
    return groups, [symbol(n) for n in names], names


def _points(eom):
    """Random points, rounded to two decimals so a person can retype them: angles in
    (-π, π), rates and accelerations in (-2, 2), parameters in (0.5, 2)."""
    rng = np.random.default_rng(20240601)
    n, p = eom.n, eom.params.numel()
    values = np.hstack([rng.uniform(-np.pi, np.pi, (_POINTS, n)), rng.uniform(-2, 2, (_POINTS, 2 * n)),
                        rng.uniform(0.5, 2, (_POINTS, p))])
    return np.round(values, 2)


def _derived(eom, target, points):
    """(SymPy, values at the points) of what a formula is checked against: an entry's SX, or
    the SymPy value of a printout's line."""
    groups, symbols, _ = _variables(eom)
    if isinstance(target, sympy.Expr):
        return target, _evaluate(target, symbols, points)
    f = ca.Function("derived", groups, [target])
    return to_sympy(target), np.array([float(f(*_split(row, eom))) for row in points])


def _verdict(eom, name, formula, target, notation, points, tolerance):
    _, symbols, labels = _variables(eom)
    derived, derived_values = _derived(eom, target, points)
    forms = TrigPolynomials([formula, derived])
    (fn, fd), (dn, dd) = forms(formula), forms(derived)
    if not fd:
        raise SerialdynError(f"formulas[{name!r}]: the formula divides by zero (its denominator is 0 since "
                             "s_i^2 + c_i^2 = 1); expected a finite expression")
    num, den = forms.reduce(fn * dd - dn * fd), forms.reduce(fd * dd)
    ok = _is_zero(num, forms, [fn * dd, dn * fd], tolerance, max(bound(formula), bound(derived)))

    formula_values = _evaluate(formula, symbols, points)
    with np.errstate(all="ignore"):
        gaps = np.abs(formula_values - derived_values) / (1 + np.abs(formula_values) + np.abs(derived_values))
    finite = np.isfinite(gaps)
    if ok and tolerance is None and not np.all(gaps[finite] < 1e-8):
        raise RuntimeError(f"serialdyn internal error: {name} is exactly equal but differs numerically "
                           f"by {gaps[finite].max():.3g}; please report it")
    def tex():
        return form_tex(forms, (fn, fd), notation)

    if ok:
        return EntryCheck(name, True, formula, derived, tex, "0")
    # the point where they differ most (where a value is not finite, if any: sqrt of a negative)
    worst = int(np.argmax(np.where(finite, gaps, np.inf)))
    point = dict(zip(labels, (float(v) for v in points[worst])))
    used = {str(x) for x in (*forms.symbols, *forms.angles)} | {str(x) for a in forms.atoms for x in a.free_symbols}
    return EntryCheck(name, False, formula, derived, tex, form_tex(forms, (num, den), notation), point,
                      float(formula_values[worst]), float(derived_values[worst]),
                      tuple(k for k in labels if k in used))


def _is_zero(num, forms, parts, tolerance=None, size=0.0):
    """num == 0, up to ``tolerance`` (relative to the largest coefficient of either side),
    by default up to round-off where the constants are floating point (relative to the
    largest coefficient or to the size of either side, to_sympy.bound: an entry that is
    round-off alone, the γ6 of a PUMA 560, is 0)."""
    if num == 0:
        return True
    if tolerance is None and not forms.inexact:
        return False
    # exact rationals: coefficients may be past the doubles ((1e300 + a1)^8)
    scale = max((abs(fraction(c)) for p in parts for c in p.coeffs()), default=0)
    if tolerance is None and math.isfinite(size):
        scale = max(scale, Fraction(size))
    limit = Fraction(_ROUND_OFF if tolerance is None else tolerance)
    return all(abs(fraction(c)) <= limit * scale for c in num.coeffs())


def _split(row, eom):
    n = eom.n
    return row[:n], row[n:2 * n], row[2 * n:3 * n], row[3 * n:]


def _evaluate(formula, symbols, points):
    # integers past int64 (1e300 typed) would make numpy's arrays of objects
    large = {k: sympy.Float(k, 17) for k in formula.atoms(sympy.Integer) if abs(k) > 2**53}
    f = sympy.lambdify(symbols, formula.xreplace(large), modules="numpy")
    with np.errstate(all="ignore"):
        values = np.broadcast_to(np.asarray(f(*points.T), dtype=float), (len(points),))
    return np.array(values)
