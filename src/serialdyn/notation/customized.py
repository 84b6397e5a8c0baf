"""The customized form: a term as a sequence of short assignments, the way SYMORO prints a
robot's model and people check it by hand.

    w2_x = s2 dtheta1
    dv2_x = c2 dv1_x + s2 dv1_y
    ...
    tau1 = n1_z + 2.3 ddtheta1

Where the recursion gives a quantity a physical name, the assignment carries it: τ, C θ̇
and the bias come from the Newton–Euler recursion (mechanics/newton_euler.py), whose
per-link vectors, all in frame i, are printed as

    w{i}_x   ω_i           dw{i}_x  ω̇_i          dv{i}_x  v̇_i (the origin's, -g included)
    N{i}_x   n_i^body      F{i}_x   f_i^body     n{i}_x, f{i}_x   the joint's moment and force

(x, y, z their components; a component that is 0 or a single symbol is used in place).
I and ∂V/∂θ come from composite bodies (mechanics/crba.py), C from whichever of its two
recursions is shorter, the rest from their derivation. Every other term, and whatever is
shared or long inside an assignment, gets a temporary
t{k}: CasADi's expression graph already shares common subexpressions, so a node read more
than once, or longer than ``LINE`` characters inline, is one assignment. The last lines
are the entries. c2, s2 are cos θ2, sin θ2; numbers are the shortest decimal that reads
back to the same double.

The text reads back with serialdyn's formula reader (``read``, ``evaluate``); ``latex`` is
an ``align`` block of the same lines.
"""

from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
import math
import re
import warnings

import casadi as ca
import numpy as np
import sympy

from ..errors import SerialdynError, describe
from ..progress import steps
from ..mechanics import christoffel, crba, newton_euler
from ..mechanics.terms import MATRICES, smallest
from . import entries
from .formula import Names, bounded, parse
from .to_sympy import symbol

# Inline text longer than this becomes a temporary of its own, so lines stay readable.
LINE = 64
# Beyond this many characters a fully expanded entry is not read by people (see ``guard``).
READABLE = 2000
# kind of the recursion's vector -> (text prefix, LaTeX symbol)
_VECTORS = {
    "omega": ("w", r"\omega"),
    "domega": ("dw", r"\dot{\omega}"),
    "accel": ("dv", r"\dot{v}"),
    "body_moment": ("N", "N"),
    "body_force": ("F", "F"),
    "moment": ("n", "n"),
    "force": ("f", "f"),
}
# term -> its symbol in LaTeX, where it is not the term's name
_TERM_TEX = {"tau": r"\tau", "gamma": r"\gamma", "gravity": r"\frac{\partial V}{\partial \theta}",
             "Idot": r"\dot{I}", "Iprime": r"I'", "coriolis": r"(C \dot{\theta})", "bias": "b",
             "friction": r"\tau^{f}"}
# a frame's terms (entries.FrameTerm.kind) -> their symbol; the frame is named by the form's summary
_FRAME_TEX = {"pose": "T", "jacobian": "J", "jacobian_dot_dtheta": r"(\dot{J} \dot{\theta})"}
_JOINT_SYMBOL = re.compile(r"(dd|d)?theta(\d+)$")
_SUM, _PRODUCT, _POWER, _ATOM = range(4)


@dataclass(frozen=True)
class Line:
    """name = value, in plain text and in LaTeX."""

    name: str
    text: str
    tex_name: str
    tex: str


@dataclass(frozen=True)
class Customized:
    """A term in customized form: ``lines`` (intermediates, then the entries), ``operations``
    of the printed form and, when known, ``c_operations`` of the generated C function."""

    term: str
    lines: tuple
    entries: tuple
    operations: int
    c_operations: object = None

    @property
    def text(self):
        """One assignment a line, in the plain text serialdyn's formula reader reads back."""
        return "\n".join(f"{line.name} = {line.text}" for line in self.lines)

    @property
    def latex(self):
        """The same assignments as a LaTeX align block."""
        return "\\begin{align}\n" + self._rows() + "\n\\end{align}"

    def _rows(self):
        return " \\\\\n".join(f"{line.tex_name} &= {line.tex}" for line in self.lines)

    @property
    def summary(self):
        """'# 41 lines, 123 operations (generated C: 140)': the size of the form."""
        c = "" if self.c_operations is None else f" (generated C: {self.c_operations})"
        return f"# {self.term}: {len(self.lines)} lines, {self.operations} operations{c}"

    def _repr_latex_(self):
        """The lines as display math (aligned, which MathJax takes inside $$ in Jupyter and the docs)."""
        return "$$\\begin{aligned}\n" + self._rows() + "\n\\end{aligned}$$"

    def __str__(self):
        return self.summary + "\n" + self.text


def customized(eom, name="tau", c_operations=None):
    """A term or entry ("tau", "I", "I[1,2]", "h2") of ``eom`` in customized form."""
    term, row, col = entries.parse(eom, name)
    recorder = _Recorder(_Reserved(eom))
    value = ca.densify(ca.SX(_derived(eom, term, recorder)))
    labels = entries.entry_names(eom, name)
    chosen = [value[row, col]] if row is not None else [value[i, j] for i in range(value.shape[0])
                                                       for j in range(value.shape[1])]
    texs = [_entry_tex(eom, term, label) for label in labels]
    return _form(eom, term, recorder, chosen, labels, texs, c_operations)


def matrix(eom, value, name):
    """Any SX of ``eom``'s symbols (the regressor Y) in customized form: its entries
    name[i,j] (name[k] of a row or a column, name of a scalar; name_{ij} in LaTeX), every
    shared or long part a temporary (no recursion names it)."""
    if not isinstance(name, str) or not name.isidentifier():
        raise SerialdynError(f"name: {describe(name)} is not a name; expected letters, digits and _")
    value = ca.densify(ca.SX(value))
    known = {v.name() for v in ca.symvar(ca.vertcat(eom.theta, eom.dtheta, eom.ddtheta, eom.params))}
    foreign = sorted(v.name() for v in ca.symvar(value) if v.name() not in known)
    if foreign:
        raise SerialdynError(f"value: reads {foreign}, which are not the chain's symbols; expected an SX in "
                             "theta, dtheta, ddtheta and the chain's parameters")
    rows, cols = value.shape
    cells = [(i, j) for i in range(rows) for j in range(cols)]
    indices = [() if (rows, cols) == (1, 1) else (i + 1,) if cols == 1 else (j + 1,) if rows == 1 else (i + 1, j + 1)
               for i, j in cells]
    sep = "," if max(rows, cols) > 9 else ""
    labels = [name + (f"[{','.join(map(str, k))}]" if k else "") for k in indices]
    # y_T_{1} is a double subscript to LaTeX; {y_T}_{1} is not
    tex = f"{{{name}}}" if "_" in name else name
    texs = [tex + (f"_{{{sep.join(map(str, k))}}}" if k else "") for k in indices]
    return _form(eom, name, _Recorder(_Reserved(eom)), [value[i, j] for i, j in cells], labels, texs)


def _form(eom, term, recorder, values, labels, texs, c_operations=None):
    """The printout of ``values``: the recursion's definitions they read, then one line each."""
    printer = _Printer(eom, recorder.reserved)
    for definition in recorder.needed(values):
        printer.define(definition)
    printer.finish(list(zip(labels, texs)), values)
    return Customized(term, tuple(printer.lines), tuple(labels), printer.operations, c_operations)


def _derived(eom, term, recorder):
    """The term's SX, through the recursion that names its intermediates where there is one."""
    chain, zeros = eom.chain, ca.SX.zeros(eom.n)
    if term == "tau":
        return newton_euler.tau(chain, eom.theta, eom.dtheta, eom.ddtheta, recorder)
    if term == "gravity":
        # composite bodies' weights: a third of the operations of the recursion at rest
        return crba.gravity(chain, eom.theta)
    if term == "coriolis":
        return newton_euler.coriolis(chain, eom.theta, eom.dtheta, recorder)
    if term == "bias":
        return newton_euler.tau(chain, eom.theta, eom.dtheta, zeros, recorder)
    if term == "I":
        # composite bodies: fewer operations than ∂²T/∂θ̇², the same matrix
        return crba.mass_matrix(chain, eom.theta)
    if term == "C":
        return smallest(eom, christoffel.coriolis_matrix(chain, eom.theta, eom.dtheta),
                       newton_euler.coriolis_matrix(chain, eom.theta, eom.dtheta))
    return entries.value(eom, term)


def _entry_tex(eom, term, label):
    """tau2 -> \\tau_{2}, I[1,2] -> I_{12} (I_{1,2} past nine joints), J(tool)[4,1] -> J_{41}."""
    frame = isinstance(term, entries.FrameTerm)
    symbol_tex = _FRAME_TEX[term.kind] if frame else _TERM_TEX.get(term, term)
    _, row, col = entries.parse(eom, label)
    if row is None:
        return symbol_tex
    matrix = term.kind != "jacobian_dot_dtheta" if frame else term in MATRICES
    indices = [row + 1] + ([col + 1] if matrix else [])
    sep = "," if eom.n > 9 else ""
    wrapped = rf"\left({symbol_tex}\right)" if symbol_tex.startswith(r"\frac") else symbol_tex
    return f"{wrapped}_{{{sep.join(map(str, indices))}}}"


class _Reserved:
    """Names the printout may not take: the chain's own (parameters, θ, c23...)."""

    def __init__(self, eom):
        self.names = Names(eom.n, eom.param_names)
        self.taken = set()

    def fresh(self, name):
        """``name``, or it with underscores appended until it means nothing else."""
        while self.names.meaning(name) is not None or name in self.taken:
            name += "_"
        self.taken.add(name)
        return name


@dataclass(frozen=True)
class _Definition:
    symbol: ca.SX
    name: str
    tex: str
    value: ca.SX


class _Recorder:
    """The recursions' ``named`` hook: each component of a link's vector that is more than a
    number or a symbol becomes a symbol of its own, its definition recorded in order."""

    def __init__(self, reserved):
        self.reserved = reserved
        self.definitions = []

    def __call__(self, kind, i, vector):
        prefix, tex = _VECTORS[kind]
        out = []
        for axis, component in zip("xyz", ca.vertsplit(vector)):
            if component.is_leaf():
                out.append(component)
                continue
            name = self.reserved.fresh(f"{prefix}{i + 1}_{axis}")
            sep = "," if i + 1 > 9 else ""
            named = ca.SX.sym(name)
            self.definitions.append(_Definition(named, name, f"{tex}_{{{i + 1}{sep}{axis}}}", component))
            out.append(named)
        return ca.vertcat(*out)

    def needed(self, values):
        """The definitions the values read, directly or through other definitions, in order."""
        wanted = {s.name() for v in values for s in ca.symvar(v)}
        kept = []
        for definition in reversed(self.definitions):
            if definition.name in wanted:
                kept.append(definition)
                wanted.update(s.name() for s in ca.symvar(definition.value))
        return kept[::-1]


@dataclass(frozen=True)
class _Piece:
    """A value printed as (-)body: its sign apart, so that names and products carry none."""

    negative: bool
    text: str
    tex: str
    level: int
    operations: int = 0     # in the body, named values counting none
    factors: tuple = ()     # a product's factors, to order and to gather into powers

    def signed(self):
        body = _wrapped(self, _PRODUCT)
        return _Piece(False, "-" + body.text, "-" + body.tex, _SUM, self.operations + 1) if self.negative else self

    def flipped(self):
        return _Piece(not self.negative, self.text, self.tex, self.level, self.operations)


def _wrapped(piece, level):
    """The body in parentheses when it binds looser than ``level``."""
    if piece.level >= level:
        return piece
    return _Piece(piece.negative, f"({piece.text})", rf"\left({piece.tex}\right)", _ATOM, piece.operations)


def _atom(text, tex, negative=False):
    return _Piece(negative, text, tex, _ATOM)


def number(value):
    """A double as the shortest decimal that reads back to it (repr), integers without a point."""
    if not math.isfinite(value):
        raise SerialdynError(f"expression: the constant {value!r} is not finite; expected finite numbers")
    return str(int(value)) if value == int(value) and abs(value) < 1e15 else repr(float(value))


def _number_tex(text):
    if "e" not in text:
        return text
    mantissa, exponent = text.split("e")
    return rf"{mantissa} \cdot 10^{{{int(exponent)}}}"


def _sum(a, b):
    """a + b with the signs taken out: -A + -B = -(A + B), A + -B = A - B."""
    operations = a.operations + b.operations + 1
    if a.negative == b.negative:
        return _Piece(a.negative, f"{a.text} + {b.text}", f"{a.tex} + {b.tex}", _SUM, operations)
    positive, negative = (a, b) if b.negative else (b, a)
    right = _wrapped(negative, _PRODUCT)
    return _Piece(False, f"{positive.text} - {right.text}", f"{positive.tex} - {right.tex}", _SUM, operations)


def _product(a, b):
    """a b as juxtaposed factors (the reader multiplies them), numbers first, a repeated
    factor as a power: dtheta1 a1 dtheta1 -> a1 dtheta1^2."""
    factors = _factors(a) + _factors(b)
    gathered = {}
    for factor in factors:
        gathered.setdefault(factor.text, [factor, 0])[1] += 1
    ordered = sorted(gathered.values(), key=lambda fk: not fk[0].text[0].isdigit())
    parts = [factor if k == 1 else _power(factor, k) for factor, k in ordered]
    tex = parts[0].tex + "".join((r" \cdot " if p.tex[0].isdigit() else " ") + p.tex for p in parts[1:])
    return _Piece(a.negative != b.negative, " ".join(p.text for p in parts), tex, _PRODUCT,
                  a.operations + b.operations + 1, factors)


def _factors(piece):
    """The factors of a product's body, or the body as one factor."""
    if piece.factors:
        return piece.factors
    return (_wrapped(_Piece(False, piece.text, piece.tex, piece.level, piece.operations), _PRODUCT),)


def _power(base, k):
    base = _wrapped(base, _ATOM)
    return _Piece(False, f"{base.text}^{k}", f"{{{base.tex}}}^{{{k}}}", _POWER, base.operations + k - 1)


def _quotient(a, b):
    left, right = _wrapped(a, _PRODUCT), _wrapped(b, _POWER)
    return _Piece(a.negative != b.negative, f"{left.text}/{right.text}", rf"\frac{{{a.tex}}}{{{b.tex}}}", _PRODUCT,
                  a.operations + b.operations + 1)


def _square(a):
    return _power(_Piece(False, a.text, a.tex, a.level, a.operations), 2)


def _function(name, tex, a):
    inner = a.signed()
    return _Piece(False, f"{name}({inner.text})", rf"{tex}\left({inner.tex}\right)", _ATOM, inner.operations + 1)


def _constant(value):
    text = number(abs(value))
    return _atom(text, _number_tex(text), value < 0)


_TWO = _atom("2", "2")
_ONE = _atom("1", "1")
_BINARY = {ca.OP_ADD: _sum, ca.OP_SUB: lambda a, b: _sum(a, b.flipped()), ca.OP_MUL: _product,
           ca.OP_DIV: _quotient}
_UNARY = {ca.OP_NEG: lambda a: a.flipped(), ca.OP_SQ: _square, ca.OP_TWICE: lambda a: _product(_TWO, a),
          ca.OP_INV: lambda a: _quotient(_ONE, a), ca.OP_SIGN: lambda a: _function("sign", r"\operatorname{sign}", a),
          ca.OP_SQRT: lambda a: _function("sqrt", r"\sqrt", a),
          ca.OP_SIN: lambda a: _function("sin", r"\sin", a), ca.OP_COS: lambda a: _function("cos", r"\cos", a)}


class _Printer:
    """Assignments for a sequence of SX values, in the order they are given."""

    def __init__(self, eom, reserved):
        self.reserved = reserved
        self.params = {name: sympy.latex(symbol(name)) for name in eom.param_names}
        self.symbols = {}       # CasADi symbol name -> its piece (definitions add theirs)
        self.lines = []
        self.operations = 0
        self.trig = set()       # the joints' sines and cosines, each counted once
        self.temporaries = 0
        self.shared = {}        # body text -> its temporary, across the values of all lines

    def define(self, definition):
        piece = self._pieces([definition.value])[0]
        self._line(definition.name, definition.tex, piece)
        self.symbols[definition.name] = _atom(definition.name, definition.tex)

    def finish(self, labels, values):
        for (name, tex), piece in zip(labels, self._pieces(values)):
            self._line(name, tex, piece)

    def _line(self, name, tex, piece):
        """name = piece, the sign kept in the line."""
        signed = piece.signed()
        self.operations += signed.operations
        self.lines.append(Line(name, signed.text, tex, signed.tex))

    def _temporary(self, piece):
        """A line t{k} = body (one per body: the recursion's steps are printed apart, so the
        same product may come up in two of them); the sign stays with the reader."""
        if piece.text not in self.shared:
            self.temporaries += 1
            name = self.reserved.fresh(f"t{self.temporaries}")
            tex = f"t_{{{self.temporaries}}}"
            self.lines.append(Line(name, piece.text, tex, piece.tex))
            self.operations += piece.operations
            self.shared[piece.text] = _atom(name, tex)
        return _atom(self.shared[piece.text].text, self.shared[piece.text].tex, piece.negative)

    def _pieces(self, values):
        """Walk the values' instructions: a node read twice, or long and read inside another
        value, becomes a temporary (so that no line holds more than about 2 ``LINE``); so does
        a product or sum of parameters alone that a state-dependent node reads (the parameters
        grouped into a constant, as m3 a2). CasADi has already done the arithmetic on numbers."""
        variables = ca.symvar(ca.vertcat(*values))
        f = ca.Function("customized", [ca.vertcat(*variables)], [ca.vertcat(*values)])
        reads, outputs, slot, source = {}, {}, {}, []
        fixed, grouped = set(), set()   # nodes of parameters alone; those of them a state-dependent node reads
        for k in range(f.n_instructions()):
            op, args = f.instruction_id(k), f.instruction_input(k)
            source.append([slot[a] for a in args] if op not in (ca.OP_INPUT, ca.OP_CONST) else [])
            for origin in source[-1]:
                reads[origin] = reads.get(origin, 0) + 1
                outputs[origin] = outputs.get(origin, 0) + (op == ca.OP_OUTPUT)
            if op == ca.OP_OUTPUT:
                continue
            slot[f.instruction_output(k)[0]] = k
            if (op == ca.OP_INPUT and variables[args[1]].name() in self.params) or op == ca.OP_CONST or (
                    source[-1] and all(s in fixed for s in source[-1])):
                fixed.add(k)
            else:
                grouped.update(s for s in source[-1] if s in fixed)
        pieces, out = {}, [None] * len(values)
        for k in range(f.n_instructions()):
            op = f.instruction_id(k)
            if op == ca.OP_OUTPUT:
                out[f.instruction_output(k)[1]] = pieces[source[k][0]]
                continue
            piece = self._piece(f, k, op, [pieces[s] for s in source[k]], variables)
            computed = op not in (ca.OP_INPUT, ca.OP_CONST, ca.OP_NEG) and piece.level != _ATOM
            # an entry read only as such stays whole: its line is its own
            read, inside = reads.get(k, 0), reads.get(k, 0) - outputs.get(k, 0)
            if computed and (read > 1 or k in grouped or (inside and len(piece.text) > LINE)):
                piece = self._temporary(piece)
            pieces[k] = piece
        return [p if p is not None else _atom("0", "0") for p in out]

    def _piece(self, f, k, op, operands, variables):
        if op == ca.OP_INPUT:
            return self._symbol(variables[f.instruction_input(k)[1]].name())
        if op == ca.OP_CONST:
            return _constant(f.instruction_constant(k))
        if op in (ca.OP_SIN, ca.OP_COS) and not operands[0].negative and _JOINT_SYMBOL.fullmatch(operands[0].text):
            joint = _JOINT_SYMBOL.fullmatch(operands[0].text)
            if joint[1] is None:
                letter = "c" if op == ca.OP_COS else "s"
                if (letter, joint[2]) not in self.trig:
                    self.trig.add((letter, joint[2]))
                    self.operations += 1
                return _atom(f"{letter}{joint[2]}", f"{letter}_{{{joint[2]}}}")
        if op in _BINARY:
            return _BINARY[op](*operands)
        if op in _UNARY:
            return _UNARY[op](*operands)
        raise SerialdynError(f"expression: CasADi operation {op} has no customized form; expected arithmetic, "
                             "squares, sqrt, sign, sin and cos")

    def _symbol(self, name):
        if name in self.symbols:
            return self.symbols[name]
        joint = _JOINT_SYMBOL.fullmatch(name)
        if joint:
            accent = {None: r"\theta", "d": r"\dot{\theta}", "dd": r"\ddot{\theta}"}[joint[1]]
            return _atom(name, f"{accent}_{{{joint[2]}}}")
        return _atom(name, self.params.get(name, name))


# Reading a printout back
def read(eom, text, field="customized"):
    """The assignments of a printout, [(name, SymPy value)], each read by serialdyn's formula
    reader with the names of the printout's own lines added to the chain's."""
    if not isinstance(text, str):
        raise SerialdynError(f"{field}: {describe(text)} is not a printout; expected a str of lines name = formula")
    pairs = []
    for k, line in enumerate(text.splitlines()):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        name, equals, formula = line.partition("=")
        if not equals or not name.strip():
            raise SerialdynError(f"{field}, line {k + 1}: {line!r} is not an assignment; expected name = formula")
        # the name blanked out, so that an error's column is the line's
        pairs.append((k, name.strip(), " " * (len(name) + 1) + formula))
    defined = [name for _, name, _ in pairs if name.isidentifier()]
    names = Names(eom.n, list(eom.param_names) + defined)
    return [(name, parse(formula, names, f"{field}, line {k + 1}")) for k, name, formula in pairs]


def evaluate(eom, text, theta, dtheta=None, ddtheta=None, params=None):
    """{name: value} of every line of a printout at N states (arrays (N, n)), in order, each line
    reading the values of those above it: the printout as a program, run by NumPy."""
    return _run(eom, text, theta, dtheta, ddtheta, params)[0]


def compare(eom, form, typed, names, count=8, seed=0):
    """How lines typed from a book or a program's output ({name: formula}) agree with a
    printout: each of their names is given in ``names`` as a formula in the printout's names
    (or a number), each typed line evaluated at ``count`` random states beside the printout's
    value of its left side. Returns {name: largest |typed - printout|}. (sd.check's
    ``customized=`` and ``names=`` give the exact verdict on the same lines.)"""
    reader = Typed(eom, form, names)
    rng = np.random.default_rng(seed)
    theta, dtheta, ddtheta = (rng.uniform(-np.pi, np.pi, (count, eom.n)) for _ in range(3))
    params = {name: rng.uniform(0.5, 2.0) for name in eom.param_names}
    _, values = _run(eom, form.text, theta, dtheta, ddtheta, params)

    def value(formula, field):
        return np.broadcast_to(_numeric(reader.read(formula, field), values), (count,))

    return {name: float(np.max(np.abs(value(formula, name) - value(name, name)))) for name, formula in typed.items()}


class Typed:
    """How lines typed beside a printout are read: the chain's names, the printout's line
    names (w3_x, t12, tau3) and ``aliases``, another program's names ({"WP13": "dw3_x",
    "QP3": "dtheta3"}), each a formula in those; ``expand`` replaces the printout's names by
    their lines, down to the chain's symbols. ``form`` may be None (aliases alone)."""

    def __init__(self, eom, form=None, aliases=None):
        if form is not None and not isinstance(form, Customized):
            raise SerialdynError(f"customized: {describe(form)} is not a printout; expected eom.customized(term)")
        self.lines = [] if form is None else read(eom, form.text, "customized")
        self.names = _LineNames(eom, [name for name, _ in self.lines if name.isidentifier()])
        self.aliases = _aliases(aliases)

    def read(self, formula, field):
        """A typed formula (a string, its aliases replaced by their formulas) in the printout's names."""
        if self.aliases and isinstance(formula, str):
            formula = _ALIAS.sub(lambda word: f"({self.aliases[word[0]]})" if word[0] in self.aliases else word[0],
                                 formula)
        return parse(formula, self.names, field)

    def defines(self, name):
        """Whether ``name`` is the left side of one of the printout's lines."""
        return symbol(name) in self.definitions

    @cached_property
    def definitions(self):
        """{the symbol of each line: its value in the chain's symbols}, line by line."""
        values = {}
        for name, expression in self.lines:
            values[symbol(name)] = expression.xreplace(values)
        return values

    def expand(self, expression, field):
        """An expression in the printout's names in the chain's symbols, within the bounds of an exact check."""
        if not self.lines:
            return expression
        return bounded(expression.xreplace(self.definitions), field)


_ALIAS = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def _aliases(aliases, field="names"):
    """{name: formula text} of another program's names, checked."""
    if aliases is None:
        return {}
    if not isinstance(aliases, Mapping):
        raise SerialdynError(f"{field}: {describe(aliases)} is not a dict; expected a dict from a name "
                             "to a formula in the printout's names, such as {'QP3': 'dtheta3'}")
    out = {}
    for name, formula in aliases.items():
        if not isinstance(name, str) or not _ALIAS.fullmatch(name):
            raise SerialdynError(f"{field}: key {describe(name)} is not a name; expected letters, digits and _")
        if isinstance(formula, (int, float)) and not isinstance(formula, bool):
            formula = number(float(formula))
        if not isinstance(formula, str):
            raise SerialdynError(f"{field}[{name!r}]: {describe(formula)} is not a formula; "
                                 "expected a string (or a number)")
        out[name] = formula
    return out


class _LineNames(Names):
    """The chain's names and a printout's line names."""

    def __init__(self, eom, lines):
        super().__init__(eom.n, eom.param_names)
        self.lines = {name: symbol(name) for name in lines}

    def meaning(self, name):
        if name in self.lines:
            return self.lines[name]
        return super().meaning(name)

    def expected(self):
        if not self.lines:
            return super().expected()
        lines = list(self.lines)
        return f"{super().expected()}, or a name of the printout's lines ({lines[0]} .. {lines[-1]})"


def _run(eom, text, theta, dtheta, ddtheta, params):
    """(the lines' values by name, every value by SymPy symbol) of a printout run at N states."""
    values, count = {}, 1
    for prefix, states in (("theta", theta), ("dtheta", dtheta), ("ddtheta", ddtheta)):
        if states is not None:
            states = np.atleast_2d(np.asarray(states, dtype=float))
            values.update({symbol(f"{prefix}{i + 1}"): states[:, i] for i in range(eom.n)})
            count = len(states)
    for name, value in (params or {}).items():
        values[symbol(name)] = np.asarray(value, dtype=float)
    out = {}
    for name, expression in read(eom, text):
        values[symbol(name)] = _numeric(expression, values)
        out[name] = np.broadcast_to(values[symbol(name)], (count,))
    return out, values


_FUNCTIONS = {sympy.sin: np.sin, sympy.cos: np.cos, sympy.sign: np.sign}


def _numeric(expression, values):
    """A SymPy expression's value from NumPy arrays of its symbols' values."""
    if expression.is_Symbol:
        if expression not in values:
            raise SerialdynError(f"customized: {expression} is read before it is given a value; "
                                 "expected every name defined on an earlier line")
        return values[expression]
    if expression.is_Number:
        return float(expression)
    if expression is sympy.pi:
        return math.pi
    args = [_numeric(a, values) for a in expression.args]
    if expression.is_Add:
        return sum(args)
    if expression.is_Mul:
        return math.prod(args) if all(np.ndim(a) == 0 for a in args) else np.prod(np.broadcast_arrays(*args), axis=0)
    if expression.is_Pow:
        return np.power(*args)
    if expression.func in _FUNCTIONS:
        return _FUNCTIONS[expression.func](*args)
    raise SerialdynError(f"customized: {expression.func.__name__} is not evaluated here; expected arithmetic, "
                         "powers, sin, cos, sign")


# The scale guard: the expanded form where people can read it, else the customized form
# Past this many terms (an upper bound) expanding alone takes seconds: it is not tried.
EXPAND_TERMS = 1000
_CAP = 10**15


def expansion_bound(value):
    """(terms, characters): upper bounds of the fully expanded form of an SX, from its graph
    (each sum adds its operands' terms, each product multiplies them; cancellations, which
    only shorten the expansion, are not foreseen)."""
    value = ca.densify(ca.SX(value))
    variables = ca.symvar(value)
    names = [v.name() for v in variables]
    f = ca.Function("bound", [ca.vertcat(*variables)], [ca.vec(value)])
    size, total = {}, (0, 0)
    for k in range(f.n_instructions()):
        op, args, out = f.instruction_id(k), f.instruction_input(k), f.instruction_output(k)
        if op == ca.OP_OUTPUT:
            terms, chars = size[args[0]]
            total = (min(_CAP, total[0] + terms), min(_CAP, total[1] + chars + 3 * terms))
            continue
        if op == ca.OP_INPUT:
            size[out[0]] = (1, len(names[f.instruction_input(k)[1]]) + 1)
        elif op == ca.OP_CONST:
            size[out[0]] = (1, len(number(abs(f.instruction_constant(k)))))
        else:
            size[out[0]] = _bound(op, [size[a] for a in args])
    return total


def _bound(op, operands):
    if op in (ca.OP_ADD, ca.OP_SUB):
        (n1, c1), (n2, c2) = operands
        return min(_CAP, n1 + n2), min(_CAP, c1 + c2)
    if op in (ca.OP_MUL, ca.OP_DIV):
        (n1, c1), (n2, c2) = operands
        return min(_CAP, n1 * n2), min(_CAP, c1 * n2 + c2 * n1 + n1 * n2)
    if op == ca.OP_SQ:
        return _bound(ca.OP_MUL, operands * 2)
    if op in (ca.OP_SIN, ca.OP_COS):
        return 1, 3
    return operands[0]


def readable(eom, name, expand, limit=READABLE):
    """([expand(entry) for each entry of name], None) where every entry's expanded form is at
    most ``limit`` characters, else (the customized form of ``name``, a note saying so with
    the size of the expansion).

    The printers' hook: ``expand`` is theirs (LaTeX or plain text of one entry); it runs only
    on entries small enough to expand fast (``EXPAND_TERMS``) or surely readable.
    """
    names = entries.entry_names(eom, name)
    bounds = {entry: expansion_bound(entries.entry(eom, entry)) for entry in names}
    texts, size = [], None
    for entry in steps(names, f"expanding {name}"):
        terms, chars = bounds[entry]
        if chars > limit and terms > EXPAND_TERMS:
            size = f"{entry} would expand to up to {terms:,} terms, too many to expand fast or to read"
            break
        texts.append(expand(entry))
        if len(texts[-1]) > limit:
            size = f"{entry} expands to {len(texts[-1]):,} characters, more than the {limit:,} people read"
            break
    if size is None:
        return texts, None
    note = f"{size}: {name} in customized form (form 'expanded' prints the expansion anyway)"
    return customized(eom, name), note


FORMS = ("auto", "expanded", "customized")


def latex(eom, name, form, expand, assemble):
    """LaTeX of a term or entry in ``form``: "expanded" (``expand``, the printer's, of a term or
    entry), "customized", or "auto": expanded where every entry is readable (``assemble``
    makes the matrix of a term's rows of entries), else customized with a warning saying so."""
    if form not in FORMS:
        raise SerialdynError(f"form: {describe(form)} is unknown; expected one of {FORMS}")
    if form == "customized":
        return customized(eom, name).latex
    if form == "expanded":
        return expand(name)
    texts, note = readable(eom, name, expand)
    if note is not None:
        warnings.warn(note, stacklevel=3)
        return f"% {note}\n{texts.latex}"
    term, row, _ = entries.parse(eom, name)
    rows, cols = entries.value(eom, term).shape
    if row is not None or (rows, cols) == (1, 1):
        return texts[0]
    return assemble([texts[i * cols:(i + 1) * cols] for i in range(rows)])
