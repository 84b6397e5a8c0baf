"""serialdyn: equations of motion of serial manipulators, symbolic in CasADi, exported to C.

Pipeline: description (planar, dh, from_urdf, load) -> Chain -> derive -> EquationsOfMotion
-> numeric evaluation, LaTeX, checking formulas, C code.
"""

from .chain import Body, Chain
from .check import CheckReport, check
from .codegen import generate_c
from .dh import dh
from .errors import SerialdynError
from .files import load
from .lagrange import EquationsOfMotion, derive
from .planar import planar
from .urdf import from_urdf

__version__ = "0.1.0"

__all__ = [
    "Body", "Chain", "CheckReport", "EquationsOfMotion", "SerialdynError",
    "check", "derive", "dh", "from_urdf", "generate_c", "load", "planar",
]
