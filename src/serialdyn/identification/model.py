"""sd.regressor and sd.Regressor: the regressor of one equations of motion, its numbers and
its base parameters."""

from functools import cached_property

import casadi as ca
import numpy as np

from ..errors import SerialdynError, checked_flag, describe
from ..evaluation.numeric import as_params
from ..mechanics import regressor as linear
from .base import base_parameters
from .stacking import Stacked, stacked
from .symbolic import symbolic_base


def regressor(eom, friction=False, armature=False):
    """The regressor of ``eom``: τ = Y π with π the standard parameters (sd.Regressor).

    friction: add each joint's viscous and Coulomb columns (θ̇_j, sign θ̇_j); armature: add
    each joint's rotor column (θ̈_j). Without them, Y π is τ less the chain's friction and
    armature torques.
    """
    friction, armature = checked_flag(friction, "friction"), checked_flag(armature, "armature")
    if not hasattr(eom, "chain") or not hasattr(eom, "ddtheta"):
        raise SerialdynError(f"eom: {describe(eom)} is not an sd.EquationsOfMotion; expected sd.derive(chain)")
    return Regressor(eom, friction, armature)


class Regressor:
    """τ = Y π, T = y_T π, V = y_V π for one chain, and the base parameters β = K π.

    Y: casadi.SX n x p in θ, θ̇, θ̈ (and the chain's symbols); names: π's p names, per body
    M, MX, MY, MZ, XX, XY, YY, XZ, YZ, ZZ (m, m c, the inertia about the origin of body
    frame i), then per joint FV, FC (friction) and IA (armature) where asked; pi: π as SX
    of the chain's symbols; values: π as numbers (numeric chains); base: sd.BaseParameters.
    """

    def __init__(self, eom, friction=False, armature=False):
        self.eom, self.n = eom, eom.n
        self.friction, self.armature = friction, armature
        chain = eom.chain
        self.names = linear.parameter_names(eom.n, friction, armature)
        self.p = len(self.names)
        self.Y = linear.regressor_matrix(chain, eom.theta, eom.dtheta, eom.ddtheta, friction, armature)
        self.pi = linear.standard_parameters(chain, friction, armature)

    @cached_property
    def y_T(self):
        """y_T, 1 x p: T = y_T π."""
        return linear.kinetic_regressor(self.eom.chain, self.eom.links, self.eom.dtheta, self.friction, self.armature)

    @cached_property
    def y_V(self):
        """y_V, 1 x p: V = y_V π (V up to the constant the chain's V has)."""
        return linear.potential_regressor(self.eom.chain, self.eom.links, self.friction, self.armature)

    @cached_property
    def y_D(self):
        """y_D, 1 x p: the power friction dissipates, Π^D = y_D π (zero without friction columns)."""
        return linear.dissipation_regressor(self.eom.chain, self.eom.dtheta, self.friction, self.armature)

    @property
    def values(self):
        """π as numbers, numpy (p,); a chain with symbols needs ``parameter_values(params)``."""
        return self.parameter_values()

    def parameter_values(self, params=None):
        """π at the chain's parameter values (params: as for eom.inverse_dynamics)."""
        eom = self.eom
        if not eom.param_names:
            return np.array(ca.DM(self.pi)).reshape(-1)
        if params is None:
            raise SerialdynError(f"params: missing; π depends on the chain's symbols {list(eom.param_names)}, "
                                 "expected their values: reg.parameter_values(params)")
        f = ca.Function("pi", [eom.params], [self.pi])
        return np.array(f(as_params(params, eom.param_names))).reshape(-1)

    def function(self, name="Y"):
        """casadi.Function of "Y", "y_T" or "y_V"; inputs as eom.function's (theta, dtheta,
        ddtheta, params: those it depends on)."""
        return _function(self.eom, name, *self._expression(name))

    def customized(self, name="Y"):
        """"Y", "y_T" or "y_V" in customized form: short assignments, the entries Y[i,j] last,
        that serialdyn's formula reader reads back (docs/customized.md)."""
        from ..notation import customized     # SymPy, imported on first use (import serialdyn stays fast)

        return customized.matrix(self.eom, self._expression(name)[0], name)

    def _expression(self, name):
        """(SX, the inputs it reads) of "Y", "y_T" or "y_V"."""
        if name == "Y":
            return self.Y, ("theta", "dtheta", "ddtheta")
        if name == "y_T":
            return self.y_T, ("theta", "dtheta")
        if name == "y_V":
            return self.y_V, ("theta",)
        raise SerialdynError(f"name: {describe(name)} is not a regressor; expected one of ['Y', 'y_T', 'y_V']")

    def evaluate(self, theta, dtheta, ddtheta, params=None):
        """Y at one state, (n, p), or at N states stacked, (N·n, p): rows n k .. n k + n - 1
        are state k's, the matrix that least squares over a trajectory needs."""
        return stacked(self.eom, self._evaluator("Y"), (theta, dtheta, ddtheta), params, self.n)

    def kinetic(self, theta, dtheta, params=None):
        """y_T at one state, (p,), or N states, (N, p)."""
        return stacked(self.eom, self._evaluator("y_T"), (theta, dtheta), params, None)

    def potential(self, theta, params=None):
        """y_V at one state, (p,), or N states, (N, p)."""
        return stacked(self.eom, self._evaluator("y_V"), (theta,), params, None)

    def _evaluator(self, name):
        cache = self.__dict__.setdefault("_evaluators", {})
        if name not in cache:
            cache[name] = Stacked(self.function(name))
        return cache[name]

    @cached_property
    def base(self):
        """The base parameters (sd.BaseParameters); the chain's geometry must be numeric,
        else ``base_at(params)``."""
        return base_parameters(self)

    @cached_property
    def base_symbolic(self):
        """The base parameters with K exact in the chain's symbols that Y depends on
        (sd.SymbolicBaseParameters; lengths and g, see identification.symbolic)."""
        return symbolic_base(self)

    def base_at(self, params):
        """The base parameters at given values of the chain's symbols."""
        return base_parameters(self, params)

    def __repr__(self):
        return f"<serialdyn.Regressor of {self.eom.chain!r}: {self.n} x {self.p}>"

    def __reduce__(self):
        """Pickled as its equations of motion and flags (Y, SX of their symbols, is built again)."""
        return Regressor, (self.eom, self.friction, self.armature)


def _function(eom, name, expression, inputs):
    names = inputs + (("params",) if eom.param_names else ())
    symbols = {"theta": eom.theta, "dtheta": eom.dtheta, "ddtheta": eom.ddtheta, "params": eom.params}
    return ca.Function(name, [symbols[k] for k in names], [expression], list(names), [name])
