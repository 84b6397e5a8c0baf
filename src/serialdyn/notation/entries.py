"""Names of terms and of their entries, as people write them (1-based, like textbooks).

``tau`` is a whole term; ``tau1``, ``h2``, ``gamma3``, ``dVdtheta1`` are entries of vectors;
``I11``, ``I[1,1]``, ``Idot12``, ``Iprime23``, ``C[2,3]`` entries of matrices; ``T``, ``V``
the energies. A frame's terms name the frame: ``J(tool)[4,1]`` (the world-aligned Jacobian;
``J(tool, local)`` on the frame's axes), ``pose(tool)[1,4]``, ``Jdot(tool)[4]`` (J̇ θ̇).
"""

import re
from typing import NamedTuple

from ..errors import SerialdynError, describe
from ..mechanics.terms import MATRICES, SCALARS, TERMS as ALL_TERMS

# People's names for terms, where they differ from the attribute.
ALIASES = {"dVdtheta": "gravity", "M": "I"}
# The terms that have entries to print and check: forward dynamics, θ̈ = I⁻¹(τ - …), is a
# numeric function of τ (eom.forward_dynamics), not a formula of the book's.
TERMS = tuple(t for t in ALL_TERMS if t != "forward_dynamics")
# Indices in ASCII digits (\d would take '١' and '１' for 1), at most 9 of them: int() refuses a
# string of more than 4300 digits with a ValueError, and no term has 10^9 rows.
_INDEX = "[0-9]{1,9}"
_PATTERN = re.compile(rf"^(?P<term>[A-Za-z_]+?)(?:\[(?P<i>{_INDEX})(?:\s*,\s*(?P<j>{_INDEX}))?\]|(?P<digits>{_INDEX}))?$")
# A frame's name neither starts nor ends with a space: a lazy name before \s* had given the
# regular expression two ways to read every run of spaces (quadratic; 150 s for 100,000 of them).
_FRAME_PATTERN = re.compile(r"^(?P<term>J|pose|Jdot)\(\s*(?P<frame>[^,()\s](?:[^,()]*[^,()\s])?)\s*"
                            r"(?:,\s*(?P<reference>\w+)\s*)?\)"
                            rf"(?:\[(?P<i>{_INDEX})(?:\s*,\s*(?P<j>{_INDEX}))?\])?$")
_FRAME_KINDS = {"J": "jacobian", "pose": "pose", "Jdot": "jacobian_dot_dtheta"}


class FrameTerm(NamedTuple):
    """A frame's term as an entry name gives it: J(tool), pose(link2), Jdot(tool, local)."""

    kind: str
    frame: str
    reference: str

    def value(self, eom):
        if self.kind == "pose":
            return eom.pose(self.frame)
        return getattr(eom, self.kind)(self.frame, self.reference)

    def __str__(self):
        short = {v: k for k, v in _FRAME_KINDS.items()}[self.kind]
        return f"{short}({self.frame}{'' if self.reference == 'world' else ', ' + self.reference})"


def value(eom, term):
    """The SX of a term as ``parse`` names it."""
    return term.value(eom) if isinstance(term, FrameTerm) else eom.expression(term)


def parse(eom, name):
    """(term, row, column) of a name, indices 0-based, None where the name takes none; the
    term is a registry name or, for a frame's, a FrameTerm."""
    frame = _FRAME_PATTERN.match(name.strip()) if isinstance(name, str) else None
    if frame:
        term = FrameTerm(_FRAME_KINDS[frame["term"]], frame["frame"], frame["reference"] or "world")
        return _indexed(eom, name, term, term.kind != "jacobian_dot_dtheta", frame["i"], frame["j"])
    match = _PATTERN.match(name.strip()) if isinstance(name, str) else None
    if not match or ALIASES.get(match["term"], match["term"]) not in TERMS:
        hint = (" (forward dynamics is numeric: eom.forward_dynamics(theta, dtheta, tau))"
                if isinstance(name, str) and name.startswith("forward_dynamics") else "")
        raise SerialdynError(
            f"name: {describe(name)} is not a term or entry{hint}; expected one of {sorted(TERMS)} "
            "or an entry such as tau1, h2, I11, I[1,2], Idot12, Iprime23, dVdtheta1, J(tool)[4,1]"
        )
    term = ALIASES.get(match["term"], match["term"])
    matrix = term in MATRICES
    if match["digits"]:
        digits = match["digits"]
        if not matrix:
            index = (int(digits),)
        elif len(digits) == 2:
            index = (int(digits[0]), int(digits[1]))
        else:
            raise SerialdynError(
                f"name: {name!r} is ambiguous; expected {term}[i,j] with a comma for matrix entries"
            )
        return _indexed(eom, name, term, matrix, *(str(k) for k in index))
    return _indexed(eom, name, term, matrix, match["i"], match["j"])


def _indexed(eom, name, term, matrix, i, j=None):
    """(term, row, column) of an entry's 1-based indices i, j (strings or None), checked."""
    rows, cols = value(eom, term).shape
    if i is None:
        return term, None, None
    index = (int(i),) + ((int(j),) if j else ())
    expected = 2 if matrix else 1
    if len(index) != expected or not all(1 <= k <= size for k, size in zip(index, (rows, cols))):
        raise SerialdynError(
            f"name: {name!r} is not an entry of {term}, which is {rows}x{cols}; "
            f"expected {'one index' if expected == 1 else 'two indices'} from 1"
        )
    return term, index[0] - 1, (index[1] - 1 if expected == 2 else 0)


def entry(eom, name):
    """The SX of a term or of one of its entries."""
    term, row, col = parse(eom, name)
    whole = value(eom, term)
    return whole if row is None else whole[row, col]


def entry_names(eom, name):
    """The 1-based names of every entry of a term (the name itself for one entry)."""
    term, row, _ = parse(eom, name)
    if row is not None:
        return [name]
    rows, cols = value(eom, term).shape
    if term in SCALARS:
        return [term]
    if isinstance(term, FrameTerm) and cols == 1 or not isinstance(term, FrameTerm) and term not in MATRICES:
        return [f"{term}[{i + 1}]" if isinstance(term, FrameTerm) else f"{term}{i + 1}" for i in range(rows)]
    return [f"{term}[{i + 1},{j + 1}]" for i in range(rows) for j in range(cols)]
