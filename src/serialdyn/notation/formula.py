"""Formulas as people type them from a book, read into SymPy.

    I_1 + I_2 + 1/4 m1 a1^2 + m2(a1^2 + a1 a2 c2) - m2a1a2s2 dtheta1 dtheta2

Names: the chain's parameters, theta1, dtheta1, ddtheta1 (also θ1, θ̇1, θ̈1: θ followed by
a combining dot U+0307 or diaeresis U+0308), the shorthands c2 = cos θ2, s23 = sin(θ2 + θ3),
c123..., the functions sin, cos, sqrt, sign, and pi. ``^`` (or ``**``) is a power, ( ) [ ] { }
group, and juxtaposition multiplies, with the same precedence as * and / (so 1/4 m1 is
m1/4). A run of letters and digits that is not a name is read as a product of names when it
splits into them in exactly one way (m2a1a2s2). A parameter name wins over a shorthand of
the same spelling.

Numbers are exact as typed (0.1 is 1/10) up to 15 significant digits; one of 16 or more
is a double printed in full (as ``serialdyn show`` prints a number that has no shorter
exact form) and stands for that double (to_sympy.number: 0.3333333333333333 is 1/3).
"""

import math
import re
import sys

import sympy

from ..errors import SerialdynError, describe
from .to_sympy import number, postorder, symbol

# ASCII digits: \d would read '١' (Arabic-Indic) and '１' (fullwidth) as 1
_TOKEN = re.compile(r"\s*(?:(?P<number>[0-9]+\.?[0-9]*(?:[eE][+-]?[0-9]+)?|\.[0-9]+(?:[eE][+-]?[0-9]+)?)"
                    r"|(?P<name>[A-Za-z_θϑ][A-Za-z0-9_θϑ\u0307\u0308]*)|(?P<op>\*\*|[-+*/^()\[\]{}·×]))")
# θ as people type it: θ̈1 (combining diaeresis) is ddtheta1, θ̇1 (combining dot above) dtheta1
_GREEK = (("θ\u0308", "ddtheta"), ("θ\u0307", "dtheta"), ("θ", "theta"))
_HINT = "type θ1, θ̇1, θ̈1 as theta1, dtheta1, ddtheta1 (or θ followed by U+0307, U+0308)"
_OPEN = {"(": ")", "[": "]", "{": "}"}
_FUNCTIONS = {"sin": sympy.sin, "cos": sympy.cos, "sqrt": sympy.sqrt, "sign": sympy.sign}
# theta1 as the printer writes it: no leading zero (theta01 would be a symbol of its own, not
# theta1), at most 9 digits (int() refuses more than 4300)
_JOINT = re.compile(r"(dd|d)?theta([1-9][0-9]{0,8})$")
_SHORTHAND = re.compile(r"([cs])([1-9]+)$")


class Names:
    """What the names of one chain's formulas mean."""

    def __init__(self, n, param_names):
        self.n = n
        self.params = {name: symbol(name) for name in param_names}
        # No name is longer (ddtheta12, c123456789, sqrt, the parameters): a run of letters is split
        # into pieces of at most this length, linear in the run's length rather than quadratic.
        self.longest = max([len(name) for name in self.params] + [len(f"ddtheta{n}"), 1 + min(n, 9), len("sqrt")])

    def meaning(self, name):
        """The SymPy value of a name, a function, or None when it is not a name."""
        if name in self.params:
            return self.params[name]
        if name in _FUNCTIONS:
            return _FUNCTIONS[name]
        if name == "pi":
            return sympy.pi
        joint = _JOINT.match(name)
        if joint and 1 <= int(joint[2]) <= self.n:
            return symbol(name)
        short = _SHORTHAND.match(name)
        if short and len(set(short[2])) == len(short[2]) and all(int(d) <= self.n for d in short[2]):
            angle = sum(symbol(f"theta{d}") for d in short[2])
            return sympy.cos(angle) if short[1] == "c" else sympy.sin(angle)
        return None

    def expected(self):
        params = ", ".join(self.params) or "none"
        shorthands = ", ".join(["c1", "s12", "c123"][:min(self.n, 3)])
        return (f"the chain's parameters ({params}), theta1..theta{self.n}, dtheta1.., ddtheta1.., "
                f"{shorthands} (cos, sin of sums of joint angles), sin, cos, sqrt, sign, pi")

    def split(self, word):
        """The names a run of letters and digits is made of, when it splits one way only.

        Returns (names, None) or (None, (position, reason)) for the error message.
        """
        if self.meaning(word) is not None:
            return [word], None
        indexed = _JOINT.match(word) or _SHORTHAND.match(word)
        if indexed:
            joints = ", ".join(indexed[2] if indexed.re is _SHORTHAND else [indexed[2]])
            return None, (0, f"{word!r} names joints {joints} but the chain has joints 1..{self.n}, "
                             "each used at most once")
        # count[i]: the splits of word[i:] (2: two or more, enough to see an ambiguity); ends[i]: where
        # the first name of one ends. Counts rather than the splits themselves, which copied
        # a run of k names k times.
        count, ends = {len(word): 1}, {}
        for i in range(len(word) - 1, -1, -1):
            ends[i] = [j for j in self._ends(word, i) if count[j]]
            count[i] = min(2, sum(count[j] for j in ends[i]))
        if count[0] == 1:
            return _pieces(word, ends, 0), None
        if count[0] == 2:
            # the first two splits, shortest names first: they share the names up to where the first
            # name's split alone is one of a kind, then the second takes the next name there
            i = 0
            while count[ends[i][0]] == 2:
                i = ends[i][0]
            a, b = (" ".join(_pieces(word, ends, 0, i) + [word[i:j]] + _pieces(word, ends, j)) for j in ends[i][:2])
            return None, (0, f"{word!r} is ambiguous: it reads as {a!r} or as {b!r}; separate the names")
        # the culprit starts where the longest prefix made of names ends
        prefixes = {0}
        for i in range(len(word)):
            if i in prefixes:
                prefixes.update(self._ends(word, i))
        reached = max(prefixes)
        return None, (reached, f"{word[reached:]!r} is not a name")

    def _ends(self, word, i):
        """Each j for which word[i:j] is a name."""
        return [j for j in range(i + 1, min(len(word), i + self.longest) + 1) if self.meaning(word[i:j]) is not None]


def _pieces(word, ends, start, stop=None):
    """The names of word[start:stop] along the first ends (the shortest names first)."""
    pieces, stop = [], len(word) if stop is None else stop
    while start < stop:
        pieces.append(word[start:ends[start][0]])
        start = ends[start][0]
    return pieces


def _is_function(meaning):
    return any(meaning is f for f in _FUNCTIONS.values())


# Bounds that keep an exact check finite: a formula from a book is far inside them.
MAX_LENGTH = 100_000  # characters: serialdyn show prints a 7-joint arm's I11 in 27,000
MAX_EXPONENT = 8
MAX_TERMS = 5_000
MAX_DEGREE = 64
# A number's numerator and denominator: a double has at most 1075 binary digits.
MAX_BITS = 4096
_DOUBLE_MAX = sympy.Integer(int(sys.float_info.max))
# What a formula may apply (besides + - * / ^): what sd.check's own entries are made of.
_ALLOWED = (sympy.sin, sympy.cos, sympy.tan, sympy.asin, sympy.acos, sympy.atan, sympy.atan2, sympy.sinh,
            sympy.cosh, sympy.tanh, sympy.exp, sympy.log, sympy.Abs, sympy.sign, sympy.floor, sympy.ceiling,
            sympy.Min, sympy.Max, sympy.Piecewise)
_PIECES = (sympy.Symbol, sympy.Number, sympy.NumberSymbol, sympy.Add, sympy.Mul, sympy.Pow, sympy.Tuple,
           sympy.logic.boolalg.BooleanAtom, sympy.core.relational.Relational,
           sympy.functions.elementary.piecewise.ExprCondPair)


def parse(text, names, field):
    """A formula string as a SymPy expression, or SerialdynError pointing at the culprit."""
    if isinstance(text, str) and len(text) > MAX_LENGTH:
        raise SerialdynError(f"{field}: a formula of {len(text)} characters; expected at most {MAX_LENGTH}")
    try:
        value = _Parser(text, names, field).formula()
    except RecursionError:
        raise SerialdynError(f"{field}: brackets or signs nested too deeply; expected a formula from a book") from None
    return bounded(value, field)


def bounded(value, field):
    """The formula, unless it is not a real finite expression of the allowed functions, or
    expands past MAX_TERMS monomials or MAX_DEGREE: what keeps sd.check's time bounded."""
    sizes = {}
    for node in postorder(value):
        _allowed(node, field)
        sizes[node] = _size(node, [sizes[a] for a in node.args])
        if sizes[node][0] > MAX_TERMS:
            raise SerialdynError(f"{field}: the formula expands to more than {MAX_TERMS} terms; "
                                 "expected a formula small enough to compare exactly")
        if sizes[node][1] > MAX_DEGREE:
            raise SerialdynError(f"{field}: the formula has a degree above {MAX_DEGREE} in its symbols; "
                                 "expected a formula small enough to compare exactly")
    return value


def _allowed(node, field):
    if node in (sympy.zoo, sympy.nan, sympy.oo, -sympy.oo):
        raise SerialdynError(f"{field}: the formula divides by zero; expected a finite expression")
    if node is sympy.I or (node.is_Pow and node.is_number and node.base.is_negative and not node.exp.is_Integer):
        raise SerialdynError(f"{field}: {node} is not a real number; expected a real formula")
    if node.is_Number:
        number_in_range(node, field)
    elif not isinstance(node, _PIECES + _ALLOWED):
        raise SerialdynError(f"{field}: {describe(node)} is not a function a formula may use; expected "
                             "+, -, *, /, ^, sqrt, sin, cos, sign and the functions of sd.check's entries")


def number_in_range(value, field):
    """value, unless it is beyond the doubles or has more digits than a double."""
    if not (value.is_Rational or value.is_Float):   # 0/0, 1/0
        raise SerialdynError(f"{field}: the formula divides by zero; expected a finite expression")
    if value.is_Float:
        finite = math.isfinite(float(value))
    else:
        p, q = abs(int(value.p)), int(value.q)
        finite = p.bit_length() <= MAX_BITS and q.bit_length() <= MAX_BITS and p <= _DOUBLE_MAX * q
    if not finite:
        raise SerialdynError(f"{field}: a number beyond the range of doubles (about 1.8e308) or of more than "
                             f"{MAX_BITS} bits; expected numbers that are doubles")
    return value


def _size(node, args):
    """Upper bounds (monomials, degree) of ``node`` expanded, from those of its arguments."""
    cap = MAX_TERMS + 1
    if node.is_Add:
        return min(cap, sum(a[0] for a in args)), max(a[1] for a in args)
    if node.is_Mul:
        return min(cap, math.prod(a[0] for a in args)), sum(a[1] for a in args)
    if node.is_Pow and node.exp.is_Integer:
        (terms, degree), k = args[0], abs(int(node.exp))
        return min(cap, terms ** min(k, 64)), degree * k
    if isinstance(node, (sympy.sin, sympy.cos)):
        # cos(θ1 + θ2 + θ3) expands into 4 products of c_i and s_i, cos(k θ) into a degree k
        turns = sum(abs(c) for x, c in node.args[0].as_coefficients_dict().items() if x.is_Symbol and c.is_Integer)
        return (1, 1) if not turns else (min(cap, 2 ** min(int(turns) - 1, 64)), min(int(turns), MAX_DEGREE + 1))
    if node.is_Symbol or node.is_Function:
        return 1, 1
    return (1, max(a[1] for a in args)) if args else (1, 0)


def from_sympy(expression, names, field):
    """A SymPy formula with its symbols read by name (m2, theta1, c23...)."""
    bounded(expression, field)
    expression = expression.xreplace({s: meaning(s.name, names, field) for s in expression.free_symbols})
    return bounded(expression.xreplace({f: number(float(f)) for f in expression.atoms(sympy.Float)}), field)


def meaning(name, names, field):
    """What a symbol of a SymPy or CasADi formula stands for."""
    value = names.meaning(name)
    if value is None or _is_function(value):
        raise SerialdynError(f"{field}: symbol {name!r} is not a name of this chain; expected {names.expected()}")
    return value


def _spelled(word):
    """A name with θ spelled out (θ̇1 -> dtheta1), and where each of its letters was typed."""
    word = word.replace("ϑ", "θ")
    out, origin, k = "", [], 0
    while k < len(word):
        ascii, typed = next(((a, t) for t, a in _GREEK if word.startswith(t, k)), (word[k], word[k]))
        out += ascii
        origin += [k] * len(ascii)
        k += len(typed)
    return out, origin + [len(word)]


class _Parser:
    """Recursive descent: sum := product (± product)*, product := factor ((*|/|juxtaposed) factor)*,
    factor := ± factor | atom (^ factor)?"""

    def __init__(self, text, names, field):
        if not isinstance(text, str):
            raise SerialdynError(f"{field}: {describe(text)} is not a formula; expected a string, "
                                 "a SymPy expression or a casadi.SX")
        self.text, self.names, self.field = text, names, field
        self.tokens = list(self._tokenize())
        self.k = 0

    def formula(self):
        if self.peek()[0] == "end":
            self.fail(0, "the formula is empty")
        value = self.sum()
        if self.peek()[0] != "end":
            self.unexpected(self.peek())
        return value

    def _tokenize(self):
        at, text = 0, self.text
        while text[at:].strip():
            match = _TOKEN.match(text, at)
            if not match:
                start = len(text) - len(text[at:].lstrip())
                hint = "" if text[start].isascii() else f"; {_HINT}"
                self.fail(start, f"{text[start]!r} is not part of a formula{hint}")
            start = match.start(match.lastgroup)
            if match["number"]:
                yield "number", self._number(match["number"], start), start, match["number"]
            elif match["name"]:
                yield from self._names(match["name"], start)
            else:
                yield "op", {"·": "*", "×": "*", "**": "^"}.get(match["op"], match["op"]), start, match["op"]
            at = match.end()
        yield "end", None, len(text), ""

    def _number(self, text, at):
        """A number as typed: exact up to 15 significant digits, else the double it names."""
        value = float(text)
        digits = text.lower().split("e")[0].replace(".", "").lstrip("0")
        if not math.isfinite(value) or (value == 0 and digits.strip("0")):
            self.fail(at, f"{text} is beyond the range of doubles; expected a number from about 1e-308 to 1.8e308")
        return sympy.Rational(text) if len(digits.rstrip("0")) <= 15 else number(value)

    def _names(self, word, start):
        spelled, origin = _spelled(word)
        parts, problem = self.names.split(spelled)
        if problem:
            self.fail(start + origin[problem[0]], f"{problem[1]}; expected {self.names.expected()}")
        at = 0
        for part in parts:
            meaning = self.names.meaning(part)
            yield ("function" if _is_function(meaning) else "value"), meaning, start + origin[at], part
            at += len(part)

    def peek(self):
        return self.tokens[self.k]

    def take(self):
        self.k += 1
        return self.tokens[self.k - 1]

    def is_op(self, *ops):
        kind, op = self.peek()[:2]
        return kind == "op" and op in ops

    def unexpected(self, token):
        kind, _, at, source = token
        self.fail(at, "the formula ends too early" if kind == "end" else f"unexpected {source!r}")

    def fail(self, at, problem):
        raise SerialdynError(f"{self.field}, column {at + 1}: {problem}\n    {self.text}\n    {' ' * at}^")

    def sum(self):
        # one Add of all the terms: adding them one by one is quadratic in a printed entry's length
        terms = [self.product()]
        while self.is_op("+", "-"):
            sign = self.take()[1]
            terms.append(self.product() if sign == "+" else -self.product())
        return self.in_range(sympy.Add(*terms))

    def product(self):
        value = self.factor()
        while True:
            if self.is_op("*", "/"):
                op = self.take()[1]
                value = self.in_range(value * self.factor() if op == "*" else value / self.factor())
            elif self.peek()[0] in ("number", "value", "function") or self.is_op(*_OPEN):
                value = self.in_range(value * self.factor())
            else:
                return value

    def factor(self):
        if self.is_op("+", "-"):
            op = self.take()[1]
            return self.factor() if op == "+" else -self.factor()
        base = self.atom()
        if self.is_op("^"):
            at = self.take()[2]
            exponent = self.factor()
            if not (exponent.is_Rational and abs(exponent) <= MAX_EXPONENT):
                self.fail(at + 1, f"the exponent {exponent} is not a number from -{MAX_EXPONENT} to {MAX_EXPONENT}")
            return self.in_range(base ** exponent)
        return base

    def in_range(self, value):
        """value, unless its number (or numeric factor) is past the doubles: checked as the
        formula is read, since (((2^8)^8)^8)... would not finish."""
        number_in_range(value.as_coeff_Mul()[0] if value.is_Mul else value if value.is_Number else sympy.S.One,
                        self.field)
        return value

    def atom(self):
        token = self.take()
        kind, value, at, source = token
        if kind in ("number", "value"):
            return value
        if kind == "function":
            if self.peek()[0] == "end" or (self.peek()[0] == "op" and not self.is_op(*_OPEN)):
                self.fail(self.peek()[2], f"{source} needs an argument, such as {source}(theta2)")
            return value(self.atom())
        if kind == "op" and value in _OPEN:
            inner = self.sum()
            if not self.is_op(_OPEN[value]):
                self.fail(self.peek()[2], f"expected {_OPEN[value]!r} to close the {value!r} of column {at + 1}")
            self.take()
            return inner
        self.unexpected(token)
