"""CasADi SX expression graphs, converted exactly into SymPy.

The graph is walked through the instructions of a casadi.Function (one work-vector slot
per instruction, so shared subexpressions stay shared). Symbols become SymPy symbols of
the same name; numbers become exact rationals where the double is one a person would
type (0.5, 0.25, 9.81: the shortest fraction that rounds to the same double) and
sympy.Float otherwise, marking the few constants that are truly floating point.
"""

from fractions import Fraction
import math
import operator

import casadi as ca
import sympy
from sympy.polys.domains import QQ
from sympy.polys.orderings import lex
from sympy.polys.rings import PolyRing

from ..errors import SerialdynError

_UNARY = {
    ca.OP_NEG: lambda x: -x,
    ca.OP_SQ: lambda x: x**2,
    ca.OP_TWICE: lambda x: 2 * x,
    ca.OP_INV: lambda x: 1 / x,
    ca.OP_SQRT: sympy.sqrt,
    ca.OP_EXP: sympy.exp,
    ca.OP_LOG: sympy.log,
    ca.OP_SIN: sympy.sin,
    ca.OP_COS: sympy.cos,
    ca.OP_TAN: sympy.tan,
    ca.OP_ASIN: sympy.asin,
    ca.OP_ACOS: sympy.acos,
    ca.OP_ATAN: sympy.atan,
    ca.OP_SINH: sympy.sinh,
    ca.OP_COSH: sympy.cosh,
    ca.OP_TANH: sympy.tanh,
    ca.OP_FABS: sympy.Abs,
    ca.OP_SIGN: sympy.sign,
    ca.OP_FLOOR: sympy.floor,
    ca.OP_CEIL: sympy.ceiling,
    ca.OP_ASSIGN: lambda x: x,
}
_BINARY = {
    ca.OP_ADD: operator.add,
    ca.OP_SUB: operator.sub,
    ca.OP_MUL: operator.mul,
    ca.OP_DIV: operator.truediv,
    ca.OP_POW: operator.pow,
    ca.OP_CONSTPOW: operator.pow,
    ca.OP_ATAN2: sympy.atan2,
    ca.OP_FMIN: sympy.Min,
    ca.OP_FMAX: sympy.Max,
    ca.OP_HYPOT: lambda x, y: sympy.sqrt(x**2 + y**2),
}


def number(value):
    """A double as SymPy: the simplest fraction that is the same double, else a Float."""
    if not math.isfinite(value):
        raise SerialdynError(f"expression: the constant {value!r} is not finite; expected finite numbers")
    simple = Fraction(value).limit_denominator(10**6)
    if float(simple) == value:
        return sympy.Rational(simple.numerator, simple.denominator)
    return sympy.Float(value, 17)


def fraction(q):
    """A coefficient of a normal form (SymPy's QQ) as a Fraction."""
    return Fraction(int(q.numerator), int(q.denominator))


def symbol(name):
    """The SymPy symbol for a CasADi symbol, a parameter or a joint variable."""
    return sympy.Symbol(name, real=True)


def to_sympy(expression, meaning=symbol):
    """An SX (scalar or matrix) as a SymPy expression or Matrix, exactly; each CasADi
    symbol becomes meaning(its name) (by default the SymPy symbol of that name)."""
    expression = ca.SX(expression)
    variables = ca.symvar(expression)
    f = ca.Function("to_sympy", [ca.vertcat(*variables)] if variables else [], [expression])
    inputs = [meaning(v.name()) for v in variables]
    work = [None] * f.sz_w()
    out = [sympy.Integer(0)] * expression.nnz()
    for k in range(f.n_instructions()):
        op, args, res = f.instruction_id(k), f.instruction_input(k), f.instruction_output(k)
        if op == ca.OP_OUTPUT:
            out[res[1]] = work[args[0]]
        elif op == ca.OP_INPUT:
            work[res[0]] = inputs[args[1]]
        elif op == ca.OP_CONST:
            work[res[0]] = number(f.instruction_constant(k))
        elif op in _UNARY:
            work[res[0]] = _UNARY[op](work[args[0]])
        elif op in _BINARY:
            work[res[0]] = _BINARY[op](work[args[0]], work[args[1]])
        elif op == ca.OP_IF_ELSE_ZERO:
            work[res[0]] = sympy.Piecewise((work[args[1]], sympy.Ne(work[args[0]], 0)), (0, True))
        else:
            raise SerialdynError(
                f"expression: CasADi operation {_op_name(op)} has no SymPy counterpart here; "
                "expected arithmetic, powers, sqrt, exp, log, trigonometric functions, fabs, sign"
            )
    rows, cols = expression.sparsity().get_triplet()
    matrix = sympy.zeros(*expression.shape)
    for value, r, c in zip(out, rows, cols):
        matrix[r, c] = value
    return matrix[0, 0] if expression.shape == (1, 1) else matrix


def as_sympy(eom, name):
    """A term or entry ("I[1,1]", "h2", "tau", "T") or any casadi.SX of the chain's symbols,
    as SymPy, exactly (a Matrix for a term): symbols named as in sd.check's formulas
    (theta1, dtheta1, ddtheta1, the parameters), real; numbers exact where the double is
    a simple fraction."""
    from . import entries

    value = name if isinstance(name, (ca.SX, ca.DM)) else entries.entry(eom, name)
    return to_sympy(value)


def _op_name(op):
    return next((name for name in dir(ca) if name.startswith("OP_") and getattr(ca, name) == op), str(op))


class TrigPolynomials:
    """Expressions as polynomials in c_x = cos x, s_x = sin x and the remaining symbols,
    reduced modulo s_x² + c_x² - 1 (every s_x² becomes 1 - c_x²).

    Where every sine and cosine takes an integer combination of symbols, this is a normal
    form: its numerator is the zero polynomial if and only if the expression is identically
    zero, since the monomials c_x^k and s_x c_x^k are linearly independent functions. Any
    other function (sign, |x|, sqrt of a symbol) becomes an opaque generator of its own.
    One instance shares its generators among all the expressions it was built for.
    """

    def __init__(self, expressions):
        self.angles, self.symbols, self.atoms = set(), set(), []
        for expression in expressions:
            _walk(expression, self._collect)
        self.angles = sorted(self.angles, key=str)
        self.symbols = sorted(self.symbols, key=str)
        self.kinds = ([("cos", x) for x in self.angles] + [("sin", x) for x in self.angles]
                      + [("symbol", x) for x in self.symbols] + [("atom", a) for a in self.atoms])
        self.ring = PolyRing([sympy.Dummy(f"g{k}") for k in range(len(self.kinds))], QQ, lex)
        gens = self.ring.gens
        count = len(self.angles)
        self._cos = dict(zip(self.angles, gens[:count]))
        self._sin = dict(zip(self.angles, gens[count:2 * count]))
        self._symbol = dict(zip(self.symbols, gens[2 * count:2 * count + len(self.symbols)]))
        self._atom = dict(zip(self.atoms, gens[2 * count + len(self.symbols):]))
        self._sines = list(range(count, 2 * count))
        self._one_minus_c2 = [1 - c**2 for c in gens[:count]]
        self.inexact = False

    def __call__(self, expression):
        """The normal form (numerator, denominator) of one of the expressions."""
        return _walk(expression, self._value)

    def reduce(self, p):
        """p with every s_x² replaced by 1 - c_x²."""
        if all(m[k] < 2 for m in p for k in self._sines):
            return p
        out = self.ring.zero
        for monom, coeff in p.items():
            kept, factor = list(monom), self.ring.one
            for j, k in enumerate(self._sines):
                if monom[k] >= 2:
                    kept[k] = monom[k] % 2
                    factor *= self._one_minus_c2[j] ** (monom[k] // 2)
            out += self.ring({tuple(kept): coeff}) * factor
        return out

    # The two passes over an expression's distinct nodes
    def _collect(self, node, _):
        if node.is_Symbol:
            self.symbols.add(node)
        elif _is_trig(node) and _linear(node.args[0]) is not None:
            self.angles.update(x for x, _ in _linear(node.args[0])[0])
        elif _is_opaque(node) and node not in self.atoms:
            self.atoms.append(node)

    def _value(self, node, args):
        if node.is_Symbol:
            return self._symbol[node], self.ring.one
        if node.is_Add:
            return self._sum(args)
        if node.is_Mul:
            return self._product(args)
        if _is_power(node):
            (num, den), k = args[0], int(node.exp)
            power = (self.reduce(num**abs(k)), self.reduce(den**abs(k)))
            return power if k >= 0 else power[::-1]
        if _is_trig(node) and _linear(node.args[0]) is not None:
            cos, sin = self._cos_sin(*_linear(node.args[0]))
            return (cos if isinstance(node, sympy.cos) else sin), self.ring.one
        if node in self._atom:
            return self._atom[node], self.ring.one
        return self._constant(node), self.ring.one

    def _constant(self, node):
        if node.is_Rational:
            return self.ring.ground_new(QQ(int(node.p), int(node.q)))
        self.inexact = True
        return self.ring.ground_new(QQ(*Fraction(float(node.evalf(17))).as_integer_ratio()))

    def _sum(self, args):
        num, den = args[0]
        for n, d in args[1:]:
            num, den = (num + n, den) if d == den else (num * d + n * den, den * d)
        return self.reduce(num), self.reduce(den)

    def _product(self, args):
        num, den = args[0]
        for n, d in args[1:]:
            num, den = self.reduce(num * n), self.reduce(den * d)
        return num, den

    def _cos_sin(self, terms, constant):
        """(cos, sin) of Σ k_x x + constant by the angle-addition formulas."""
        cos, sin = self._constant(sympy.cos(constant)), self._constant(sympy.sin(constant))
        for x, k in terms:
            ck, sk = self.ring.one, self.ring.zero
            for _ in range(abs(k)):
                ck, sk = ck * self._cos[x] - sk * self._sin[x], sk * self._cos[x] + ck * self._sin[x]
            sk = sk if k > 0 else -sk
            cos, sin = self.reduce(cos * ck - sin * sk), self.reduce(sin * ck + cos * sk)
        return cos, sin


def _is_trig(node):
    return isinstance(node, (sympy.sin, sympy.cos))


def _linear(argument):
    """([(x, k), ...], constant) when argument = Σ k_x x + constant with integers k_x."""
    terms, constant = [], sympy.Integer(0)
    for term, coeff in sympy.expand(argument).as_coefficients_dict().items():
        if term == 1:
            constant += coeff
        elif term.is_Symbol and coeff.is_Integer:
            terms.append((term, int(coeff)))
        else:
            return None
    return terms, constant


def _is_power(node):
    return node.is_Pow and node.exp.is_Integer


def _is_opaque(node):
    """A node with symbols that the polynomial arithmetic cannot see into (sign(θ̇1), √a1).

    Only leaves of the walk are asked, whose arguments are small."""
    if node.is_Symbol or node.is_Add or node.is_Mul or _is_power(node):
        return False
    return bool(node.free_symbols)


def _children(node):
    """The nodes the arithmetic combines: free_symbols is never asked of a whole tree,
    which SymPy would walk without sharing."""
    return node.args if node.is_Add or node.is_Mul or _is_power(node) else ()


def _walk(root, visit):
    """visit(node, values of its children) for each distinct node, children first."""
    done, stack = {}, [(root, False)]
    while stack:
        node, ready = stack.pop()
        if node in done:
            continue
        children = _children(node)
        if ready or not children:
            done[node] = visit(node, [done[c] for c in children])
        else:
            stack.append((node, True))
            stack.extend((c, False) for c in children if c not in done)
    return done[root]


def postorder(root):
    """The distinct nodes of an expression, each after its arguments."""
    done, order, stack = set(), [], [(root, False)]
    while stack:
        node, ready = stack.pop()
        if node in done:
            continue
        if ready:
            done.add(node)
            order.append(node)
        else:
            stack.append((node, True))
            stack.extend((a, False) for a in node.args if a not in done)
    return order


def bound(expression):
    """The size of an expression as computed: the sum of the magnitudes of everything it is
    made of, with each c_i, s_i, rate and parameter taken as 1 (the scale of its round-off)."""
    sizes = {}
    for node in postorder(expression):
        args = [sizes[a] for a in node.args]
        if node.is_Number:
            sizes[node] = _overflowing(lambda: abs(float(node)))
        elif node.is_Add:
            sizes[node] = sum(args)
        elif node.is_Mul:
            sizes[node] = math.prod(args)
        elif node.is_Pow and node.exp.is_Integer and node.exp > 0:
            sizes[node] = _overflowing(lambda: args[0] ** int(node.exp))
        else:
            sizes[node] = 1.0
    return sizes[expression]


def _overflowing(value):
    """value(), or inf where that overflows (a formula's (1e300 + a1)^8)."""
    try:
        return value()
    except OverflowError:
        return math.inf
