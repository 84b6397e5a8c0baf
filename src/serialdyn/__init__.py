"""serialdyn: equations of motion of serial manipulators, symbolic in CasADi, exported to C.

Pipeline: description (planar, dh, load) -> Chain -> derive -> EquationsOfMotion.
"""

from .chain import Body, Chain
from .dh import dh
from .errors import SerialdynError
from .files import load
from .lagrange import EquationsOfMotion, derive
from .planar import planar

__version__ = "0.1.0"

__all__ = ["Body", "Chain", "EquationsOfMotion", "SerialdynError", "derive", "dh", "load", "planar"]
