"""Parameters: numbers, names or CasADi symbols, all turned into CasADi SX.

A chain's parameters are whatever a user did not give a number for. A name
(``"m1"``) becomes a symbol, the same name always the same symbol; a string
may also be a small arithmetic expression (``"-pi/2"``, ``"a2 + 0.1"``).

Every number of a description lies within ±MAGNITUDE. The equations of motion are at most
cubic in a description's numbers (mass × length², mass × g × length, inertia, armature) and
quadratic in the joint rates, so with |x| <= 1e50 a term stays below 1e150 per body: 150
orders of magnitude short of the largest double (1.8e308), room for sums over any number of
links, for the algorithms' intermediate products and for any sensible state. Squares of
numbers beyond 1.3e154 overflow outright; no robot is described by numbers near either.
"""

import ast
import math
import re
import warnings

import casadi as ca
import numpy as np

from ..errors import SerialdynError, describe

MAGNITUDE = 1e50
# A name or expression is one parameter, not a program; the bound also bounds its nesting.
MAX_EXPRESSION = 200

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
# Names that read as numbers: "nan" in a file means NaN, not a parameter called nan.
_NOT_FINITE = {"nan", "inf", "infinity"}
_RESERVED = {"pi", "sin", "cos", "sqrt", "theta", "dtheta", "ddtheta", "tau", "params"}


class Symbols:
    """The registry of a chain's parameter symbols, in order of first use."""

    def __init__(self, names=(), symbols=()):
        self._by_name = dict(zip(names, symbols))

    @property
    def names(self):
        return tuple(self._by_name)

    @property
    def symbols(self):
        return tuple(self._by_name.values())

    def symbol(self, name, field):
        if name.lower() in _NOT_FINITE:
            raise SerialdynError(f"{field}: {name!r} is not finite; expected a finite number")
        if not _NAME.fullmatch(name) or name in _RESERVED or _is_joint_variable(name):
            raise SerialdynError(
                f"{field}: {name!r} is not usable as a parameter name; expected an "
                "identifier other than pi, sin, cos, sqrt and theta1/dtheta1/ddtheta1..."
            )
        if name not in self._by_name:
            self._by_name[name] = ca.SX.sym(name)
        return self._by_name[name]

    def scalar(self, value, field):
        """One parameter as a 1x1 SX: a finite number, a name, an expression or an SX."""
        if isinstance(value, (ca.SX, ca.MX, ca.DM)):
            return self._casadi(value, field)
        if isinstance(value, str):
            return self._string(value, field)
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.number)):
            raise SerialdynError(
                f"{field}: {describe(value)} is not a parameter; expected a number, a name or a casadi.SX"
            )
        return ca.SX(number(value, field))

    def vector(self, values, length, field):
        """A length-``length`` column of parameters."""
        items = _as_list(values, field)
        if len(items) != length:
            raise SerialdynError(
                f"{field}: {describe(values)} has {len(items)} entries; expected {length}"
            )
        return ca.vertcat(*(self.scalar(v, f"{field}[{k}]") for k, v in enumerate(items)))

    def matrix(self, values, field):
        """A 3x3 matrix, given as 3 rows of 3 or as the six [xx, yy, zz, xy, xz, yz]."""
        if isinstance(values, (ca.SX, ca.DM)) and values.shape == (3, 3):
            return ca.vertcat(*(ca.horzcat(*(self.scalar(values[r, c], f"{field}[{r}][{c}]")
                                             for c in range(3))) for r in range(3)))
        rows = _as_list(values, field)
        if len(rows) == 6 and all(not isinstance(r, (list, tuple, np.ndarray)) for r in rows):
            xx, yy, zz, xy, xz, yz = (self.scalar(v, f"{field}[{k}]") for k, v in enumerate(rows))
            return ca.vertcat(ca.horzcat(xx, xy, xz), ca.horzcat(xy, yy, yz), ca.horzcat(xz, yz, zz))
        if len(rows) != 3:
            raise SerialdynError(
                f"{field}: {describe(values)} is not a 3x3 matrix; expected 3 rows of 3 "
                "or the six entries [xx, yy, zz, xy, xz, yz]"
            )
        return ca.vertcat(*(self.vector(row, 3, f"{field}[{r}]").T for r, row in enumerate(rows)))

    def _casadi(self, value, field):
        if isinstance(value, ca.MX):
            raise SerialdynError(f"{field}: {describe(value)} is a casadi.MX; expected a casadi.SX")
        value = ca.SX(value)
        if value.shape != (1, 1):
            raise SerialdynError(f"{field}: {describe(value)} has shape {value.shape}; expected a scalar")
        for s in ca.symvar(value):
            known = self._by_name.setdefault(s.name(), s)
            if not ca.is_equal(known, s):
                raise SerialdynError(
                    f"{field}: two different symbols are both named {s.name()!r}; expected one symbol per name"
                )
            self.symbol(s.name(), field)
        if value.is_constant():
            number(float(value), field)
        return value

    def _string(self, text, field):
        text = text.strip()
        _plain(text, field)
        if _NAME.fullmatch(text) and text != "pi":
            return self.symbol(text, field)
        try:
            with warnings.catch_warnings():  # "1e5a" warns before it fails; the error says it all
                warnings.simplefilter("ignore", SyntaxWarning)
                tree = ast.parse(text, mode="eval")
        except (SyntaxError, ValueError):
            raise SerialdynError(
                f"{field}: {text!r} is not a number, a name or an arithmetic expression"
            ) from None
        value = self._eval(tree.body, text, field)
        if value.is_constant():
            number(float(value), field, text)
        return value

    def _eval(self, node, text, field):
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) \
                and not isinstance(node.value, bool):
            return ca.SX(number(node.value, field, text))
        if isinstance(node, ast.Name):
            return ca.SX(math.pi) if node.id == "pi" else self.symbol(node.id, field)
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            inner = self._eval(node.operand, text, field)
            return -inner if isinstance(node.op, ast.USub) else inner
        if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
            return _BINARY[type(node.op)](self._eval(node.left, text, field),
                                          self._eval(node.right, text, field))
        raise SerialdynError(
            f"{field}: {text!r} uses {ast.unparse(node)!r}; expected numbers, names, pi and + - * / **"
        )


_BINARY = {
    ast.Add: lambda a, b: a + b,
    ast.Sub: lambda a, b: a - b,
    ast.Mult: lambda a, b: a * b,
    ast.Div: lambda a, b: a / b,
    ast.Pow: lambda a, b: a**b,
}


def number(value, field, text=None):
    """A finite float within ±MAGNITUDE, or a SerialdynError naming ``field``; ``text`` is
    what the user wrote, when it was an expression."""
    shown = repr(text) if text is not None else _describe_number(value)
    beyond = SerialdynError(
        f"{field}: {shown} is beyond ±{MAGNITUDE:g}; expected a finite number of magnitude "
        f"at most {MAGNITUDE:g} (larger ones overflow the equations of motion)"
    )
    if isinstance(value, int) and abs(value) > MAGNITUDE:
        raise beyond
    value = float(value)
    if not math.isfinite(value):
        raise SerialdynError(f"{field}: {shown} is not finite; expected a finite number")
    if abs(value) > MAGNITUDE:
        raise beyond
    return value


def _describe_number(value):
    """describe(), but "an integer of 401 digits" for one too large to read as a number."""
    if isinstance(value, int) and abs(value) > MAGNITUDE:
        try:
            return f"an integer of {len(str(abs(value)))} digits"
        except ValueError:  # beyond Python's limit for converting integers to text
            return "an integer of thousands of digits"
    return describe(value)


def _plain(text, field):
    """A name or expression is short and ASCII: Python would read 'ᵃ' as the name a (NFKC)."""
    if len(text) > MAX_EXPRESSION:
        raise SerialdynError(
            f"{field}: {describe(text)} has {len(text)} characters; expected a name or an "
            f"expression of at most {MAX_EXPRESSION}"
        )
    odd = next((ch for ch in text if not ch.isascii()), None)
    if odd is not None:
        raise SerialdynError(
            f"{field}: {describe(text)} contains {odd!r} (U+{ord(odd):04X}); expected ASCII "
            "names and numbers (Python would read some such letters as others, 'ᵃ' as 'a')"
        )


def _is_joint_variable(name):
    return re.fullmatch(r"(d|dd)?theta\d+", name) is not None


def _as_list(values, field):
    if isinstance(values, (ca.SX, ca.DM)):
        return [values[k] for k in range(values.numel())]
    if isinstance(values, np.ndarray):
        return list(values.tolist()) if values.ndim else [values.item()]
    if isinstance(values, (list, tuple)):
        return list(values)
    raise SerialdynError(f"{field}: {describe(values)} is not a list; expected a list of numbers or names")


def numeric(value):
    """The float value of a constant SX, or None when it holds symbols."""
    return float(value) if value.is_constant() else None
