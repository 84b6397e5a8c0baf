"""serialdyn: equations of motion of serial manipulators, symbolic in CasADi, exported to C.

Pipeline: description (planar, dh, from_urdf, load) -> Chain -> derive -> EquationsOfMotion
-> numeric evaluation, LaTeX, checking formulas, C code.
"""

from .chain import Body, Chain
from .codegen import generate_c
from .dh import dh
from .errors import PhysicalConsistencyWarning, SerialdynError
from .files import load
from .lagrange import EquationsOfMotion, derive
from .planar import planar
from .urdf import from_urdf

__version__ = "0.1.0"

# sd.check, sd.CheckReport and sd.as_sympy bring SymPy along (0.3 s); they are imported on first use.
_LAZY = {"check": "checking", "CheckReport": "checking", "as_sympy": "to_sympy"}


def __getattr__(name):
    if name not in _LAZY:
        raise AttributeError(f"module 'serialdyn' has no attribute {name!r}")
    from importlib import import_module

    value = getattr(import_module(f".{_LAZY[name]}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_LAZY))

__all__ = [
    "Body", "Chain", "CheckReport", "EquationsOfMotion", "PhysicalConsistencyWarning", "SerialdynError",
    "as_sympy", "check", "derive", "dh", "from_urdf", "generate_c", "load", "planar",
]
