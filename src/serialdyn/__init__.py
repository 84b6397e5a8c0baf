"""serialdyn: equations of motion of serial manipulators, symbolic in CasADi, exported to C.

Pipeline: description (planar, dh, from_urdf, from_mjcf, load) -> Chain -> derive -> EquationsOfMotion
-> numeric evaluation, LaTeX, checking formulas, C code.
"""

from .c.codegen import generate_c
from .descriptions.chain import Body, Chain
from .descriptions.dh import dh
from .descriptions.files import load
from .descriptions.mjcf import from_mjcf
from .descriptions.planar import planar
from .descriptions.urdf import from_urdf
from .equations import EquationsOfMotion, derive
from .errors import PhysicalConsistencyWarning, SerialdynError
from .identification.base import BaseParameters
from .identification.energy import identify_energy
from .identification.estimation import Estimate, identify
from .identification.excitation import FourierTrajectory, excitation
from .identification.model import Regressor, regressor
from .identification.physical import PhysicalParameters, physical_parameters
from .identification.symbolic import SymbolicBaseParameters

__version__ = "0.1.0"

# sd.check, sd.CheckReport and sd.as_sympy bring SymPy along (0.3 s); they are imported on first use.
_LAZY = {"check": "notation.checking", "CheckReport": "notation.checking", "as_sympy": "notation.to_sympy"}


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
    "BaseParameters", "Body", "Chain", "CheckReport", "EquationsOfMotion", "Estimate", "FourierTrajectory",
    "PhysicalConsistencyWarning", "PhysicalParameters", "Regressor", "SerialdynError", "SymbolicBaseParameters",
    "as_sympy", "check", "derive", "dh", "excitation", "from_mjcf", "from_urdf", "generate_c",
    "identify", "identify_energy", "load", "physical_parameters", "planar", "regressor",
]
