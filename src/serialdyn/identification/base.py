"""Base parameters: the combinations β = K π of the standard parameters that τ determines.

Many columns of Y are zero (a parameter that moves nothing: the mass of a body whose frame
origin stays on the first joint's axis) or linear combinations of others (the mass of body
i+1 acts on joint i as a point mass at frame i+1's origin, so it adds to body i's first
moment and inertia). With Y_B the columns of an independent set B and the others
Y_D = Y_B X,

    τ = Y_B π_B + Y_D π_D = Y_B (π_B + X π_D) = Y_B β,   β = K π,   K = [1  X] (in π's order),

and β is what any data set can identify; π_D is not.

Found numerically, after Gautier (1990): Y stacked over random states is factored W = Q R
column by column in a fixed order of preference, and column k joins B when |R_kk| is above
the rank tolerance (``RANK_TOLERANCE``, relative to the largest |R_jj|; columns scaled to
unit norm first, so the decision does not depend on the parameters' units). The order
keeps, of each body, XX, XY, XZ, YZ, ZZ, MX, MY before YY, MZ, M, and the bodies from the
base outwards, so that the parameters grouped away are the distal ones, as in Khalil's
grouping rules (ZZ1R = ZZ1 + a1² (M2 + M3) ...). X is solved by least squares on those
samples and verified at fresh states: W - W_B K to ``VERIFIED`` (1e-12) of W's largest entry.
"""

from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from ..errors import SerialdynError, describe
from ..evaluation.numeric import as_params
from .stacking import Stacked, stack_rows
from .stacking import stacked as stacked_states

# |R_kk| / max |R_jj| above this: column k is independent of those before it. Exact
# dependencies leave ~1e-15 on the test arms, the weakest independent column ~1e-4 (see
# docs/identification.md), so the decision is far from both.
RANK_TOLERANCE = 1e-8
# A column whose norm is below this times the largest column's is zero (round-off of an
# exact zero, e.g. of an angle that is not exactly pi/2).
ZERO_COLUMN = 1e-10
# Coefficients of X below this (in unit-norm columns) are round-off of an exact zero; larger
# ones are kept even when tiny: on an ill-conditioned arm (xArm7: 1.5708 for pi/2) dropping
# 1e-11 costs 4e-12 in τ.
ZERO_COEFFICIENT = 1e-13
# Fresh-state check: the largest entry of W - W_B K relative to W's largest entry. Every
# test arm is at or below 1.3e-13 (docs/identification.md); a column-by-column scale (each
# column's error relative to its own norm) cannot hold 1e-12 where a column is itself the
# round-off-sized remainder of a cancellation (so100's MX2: 2e-6 of the largest, 1e-11 of itself).
VERIFIED = 1e-12
# Order of preference within a body: the parameters Khalil's rules keep, then those they group away.
_PREFERENCE = ("XX", "XY", "XZ", "YZ", "ZZ", "MX", "MY", "YY", "MZ", "M")


@dataclass(frozen=True)
class BaseParameters:
    """β = K π and τ = Y β.

    names: b names, the standard parameter each is built on with an R (regrouped) when
    others were added to it; K: numpy b x p; Y: casadi.SX n x b (the columns of the
    regressor for B, the chain's symbols replaced by the values used); indices: B, the
    columns of π kept; beta: β as SX of the chain's symbols; combinations: each β_k
    written out, "ZZ1R = ZZ1 + 0.25 M2 + ..."; fixed: (symbols, values) of the chain that
    Y was evaluated at (base_at), or None; y_H, y_D: the energy model's base columns (1 x b
    SX each, ΔH = Δy_H β, Π^D = y_D β), energy(theta, dtheta) their values.
    """

    regressor: object
    names: tuple
    K: np.ndarray
    Y: ca.SX
    indices: tuple
    values_at: np.ndarray = None
    fixed: tuple = None

    @property
    def b(self):
        return len(self.names)

    @cached_property
    def beta(self):
        """β = K π as SX of the chain's symbols."""
        return ca.mtimes(ca.DM(self.K), self.regressor.pi)

    @property
    def values(self):
        """β as numbers, numpy (b,): K π."""
        if self.values_at is not None:
            return self.values_at
        return self.K @ self.regressor.values

    def parameter_values(self, params=None):
        """β at the chain's parameter values: K π(params)."""
        return self.K @ self.regressor.parameter_values(params)

    @cached_property
    def combinations(self):
        """Each β_k written out as its standard parameters ("ZZ1R = ZZ1 + 0.25 M2 + ...")."""
        return tuple(combination(name, row, self.regressor.names) for name, row in zip(self.names, self.K))

    def function(self, name="Y"):
        """casadi.Function "base_Y" of (theta, dtheta, ddtheta), or "base_y_H", "base_y_D" of
        (theta, dtheta) for name "y_H", "y_D"."""
        if name not in ("Y", "y_H", "y_D"):
            raise SerialdynError(f"name: {describe(name)} is not a base regressor; expected one of ['Y', 'y_H', 'y_D']")
        eom = self.regressor.eom
        inputs = ("theta", "dtheta", "ddtheta") if name == "Y" else ("theta", "dtheta")
        symbols = dict(theta=eom.theta, dtheta=eom.dtheta, ddtheta=eom.ddtheta)
        return ca.Function(f"base_{name}", [symbols[k] for k in inputs], [getattr(self, name)], list(inputs),
                           [f"base_{name}"])

    def evaluate(self, theta, dtheta, ddtheta):
        """Y_B at one state, (n, b), or N states stacked, (N·n, b)."""
        return self._stacked("Y", (theta, dtheta, ddtheta), self.regressor.n)

    @cached_property
    def y_H(self):
        """y_H,B, 1 x b: the base columns of y_T + y_V, so that H(t_b) - H(t_a) = Δy_H,B β.

        H's regressor y_H = y_T + y_V satisfies d y_H / dt = θ̇ᵀ Y_inertial (the energy
        theorem, column by column). Where Y_D = Y_B X identically, d/dt (y_H,D - y_H,B X) = 0:
        the energy model groups as the dynamic one, up to a constant per column that every
        difference cancels. The chain's symbols Y does not depend on (base_at left them
        free) enter y_H only through such constants, so they are set to 0.
        """
        return self._energy_columns(self.regressor.y_T + self.regressor.y_V)

    @cached_property
    def y_D(self):
        """y_D,B, 1 x b: the base columns of the friction's dissipated power Π^D = y_D π."""
        return self._energy_columns(self.regressor.y_D)

    def _energy_columns(self, row):
        """The base columns of an energy regressor, the geometry as in Y, free symbols 0."""
        row = fix(row, self.fixed)[:, list(self.indices)]
        eom = self.regressor.eom
        return ca.substitute(row, eom.params, ca.DM.zeros(eom.params.numel())) if eom.param_names else row

    def energy(self, theta, dtheta):
        """(y_H,B, y_D,B) at one state, (b,) each, or N states, (N, b) each."""
        return tuple(self._stacked(name, (theta, dtheta), None) for name in ("y_H", "y_D"))

    def _stacked(self, name, states, rows):
        """"Y", "y_H" or "y_D" of the base at the states (stacking.stacked)."""
        cache = self.__dict__.setdefault("_evaluators", {})
        if name not in cache:
            cache[name] = Stacked(self.function(name))
        return stacked_states(_WithoutParams(self.regressor.eom), cache[name], states, None, rows)

    def __str__(self):
        return "\n".join(self.combinations)

    def __reduce__(self):
        """Pickled as its numbers, its regressor, and the names and values of the chain's
        symbols fixed: Y, SX of the chain's symbols, is the regressor's columns again on the
        other side (the QR not rerun, so that a base of reg.base_symbolic.at comes back as
        itself)."""
        fixed = None if self.fixed is None else ([x.name() for x in ca.vertsplit(self.fixed[0])],
                                                 np.array(self.fixed[1]).ravel())
        return _unpickled, (self.regressor, self.names, self.K, self.indices, self.values_at, fixed)

    def __repr__(self):
        return f"<serialdyn.BaseParameters: {self.b} of {self.regressor.p}>"


def _unpickled(reg, names, K, indices, values_at, fixed):
    """BaseParameters.__reduce__'s other side: ``fixed`` as (names of the chain's symbols, values)."""
    if fixed is not None:
        eom = reg.eom
        fixed = (ca.vertcat(*(eom.chain.params[eom.param_names.index(name)] for name in fixed[0])),
                 ca.DM(fixed[1]))
    return BaseParameters(reg, names, K, fix(reg.Y, fixed)[:, list(indices)], indices, values_at, fixed)


class _WithoutParams:
    """An equations of motion seen as having no parameters (base.Y has none left)."""

    def __init__(self, eom):
        self.n, self.param_names = eom.n, ()


def combination(name, row, names):
    """"ZZ1R = ZZ1 + 0.25 M2 - YY2": a base parameter as its standard ones ("MY1" alone
    when it is one standard parameter)."""
    terms = []
    for coefficient, standard in zip(row, names):
        if coefficient == 0:
            continue
        sign = "-" if coefficient < 0 else "+"
        magnitude = abs(coefficient)
        factor = "" if abs(magnitude - 1) <= 1e-12 else f"{magnitude:.10g} "
        terms.append(f"{sign} {factor}{standard}")
    text = " ".join(terms)
    text = text[2:] if text.startswith("+") else text
    return name if text == name else f"{name} = {text}"


def preference(names, n):
    """Column indices of π in the order Gautier's factorization visits them."""
    order = []
    for i in range(n):
        order += [names.index(f"{key}{i + 1}") for key in _PREFERENCE]
        order += [k for k, name in enumerate(names) if name.rstrip("0123456789") in ("FV", "FC", "IA")
                  and name[2:] == str(i + 1)]
    return order


def sample_count(reg):
    """States sampled for W: enough rows (N·n) for three times the p columns, 20 at least."""
    return max(20, 3 * reg.p // reg.eom.n + 10)


def used_symbols(reg):
    """The indices in eom.chain.params of the chain's symbols that Y depends on."""
    return [k for k, symbol in enumerate(reg.eom.chain.params) if ca.depends_on(reg.Y, symbol)]


def grouping_error(W, W_B, K, of=None):
    """max |W - W_B K| relative to the largest entry of ``of`` (W by default): how far the
    grouping W_B K is from W."""
    return np.abs(W - W_B @ K).max() / max(np.abs(W if of is None else of).max(), 1e-300)


def sample_states(rng, n, count):
    """count random states: θ in (-π, π), θ̇ and θ̈ in (-3, 3)."""
    return (rng.uniform(-np.pi, np.pi, (count, n)), rng.uniform(-3, 3, (count, n)), rng.uniform(-3, 3, (count, n)))


def independent_columns(W, order):
    """Gautier's QR, column by column in ``order``: (B, |R_kk| of every column visited).

    Modified Gram–Schmidt, twice per column (which keeps Q orthonormal to round-off).
    """
    basis, kept, diagonal = [], [], {}
    for k in order:
        residual = W[:, k].copy()
        for _ in range(2):
            for q in basis:
                residual -= (q @ residual) * q
        size = np.linalg.norm(residual)
        diagonal[k] = size
        if size > RANK_TOLERANCE:
            basis.append(residual / size)
            kept.append(k)
    return kept, diagonal


def numerical_rank(W):
    """Singular values above RANK_TOLERANCE times the largest: the independent check."""
    s = np.linalg.svd(W, compute_uv=False)
    return int(np.sum(s > RANK_TOLERANCE * s[0])) if s.size and s[0] > 0 else 0


def base_parameters(reg, params=None):
    """β = K π, Y_B, their names, for the regressor ``reg`` (params: values of the chain's
    symbols that Y depends on, when it depends on any)."""
    eom = reg.eom
    fixed, values = geometry_fixed(reg, params)
    Y = fix(reg.Y, fixed)
    sample = ca.Function("W", [eom.theta, eom.dtheta, eom.ddtheta], [Y])
    rng = np.random.default_rng(0)
    count = sample_count(reg)
    W = stacked(sample, sample_states(rng, eom.n, count))
    norms = np.linalg.norm(W, axis=0)
    nonzero = norms > ZERO_COLUMN * norms.max() if norms.max() > 0 else np.zeros(reg.p, bool)
    scaled = W / np.where(nonzero, norms, 1.0)
    order = [k for k in preference(reg.names, eom.n) if nonzero[k]]
    kept, _ = independent_columns(scaled, order)
    rank = numerical_rank(scaled[:, nonzero])
    if rank != len(kept):
        raise SerialdynError(f"base parameters: the rank of the sampled regressor is {rank} by its singular values "
                             f"but {len(kept)} by Gautier's QR; expected them to agree (a chain near a "
                             "singular geometry?)")
    K = combinations_matrix(scaled, norms, kept, [k for k in order if k not in kept], reg.p)
    kept = sorted(kept)
    K = K[kept]
    verify(sample, K, kept, rng, eom.n, count)
    names = tuple(reg.names[k] + ("R" if np.count_nonzero(row) > 1 else "") for k, row in zip(kept, K))
    base_values = K @ values if values is not None else None
    return BaseParameters(reg, names, K, Y[:, kept], tuple(kept), base_values, fixed)


def combinations_matrix(scaled, norms, kept, dependent, p):
    """K, p x p with rows only for ``kept``: β_k = π_k + Σ_d X_kd π_d, X by least squares
    from W_D = W_B X on the unit-norm columns, then back in the parameters' units."""
    K = np.zeros((p, p))
    K[kept, kept] = 1.0
    if dependent:
        X = np.linalg.lstsq(scaled[:, kept], scaled[:, dependent], rcond=None)[0]
        X[np.abs(X) < ZERO_COEFFICIENT] = 0.0
        K[np.ix_(kept, dependent)] = X * norms[dependent][None, :] / norms[kept][:, None]
    return K


def stacked(function, states):
    """The function's n x p values at the states, stacked into (N·n) x p."""
    theta, dtheta, ddtheta = states
    value = np.array(function.map(theta.shape[0])(theta.T, dtheta.T, ddtheta.T))
    return stack_rows(value, theta.shape[1], theta.shape[0])


def verify(sample, K, kept, rng, n, count):
    """W = W_B K at fresh states, to VERIFIED relative to W's largest entry."""
    W = stacked(sample, sample_states(rng, n, count))
    error = grouping_error(W, W[:, kept], K)
    if not error <= VERIFIED:
        raise SerialdynError(f"base parameters: W - W_B K is {error:.1e} of W at fresh states; expected at "
                             f"most {VERIFIED:.0e} (a chain near a singular geometry?)")


def fix(expression, fixed):
    """The expression with the symbols of ``fixed`` (symbols, values), or as it is (None)."""
    return expression if fixed is None else ca.substitute(expression, *fixed)


def geometry_fixed(reg, params):
    """((the chain's symbols to fix, their values) as SX and DM, or None; π's values or None)."""
    eom = reg.eom
    if not eom.param_names:
        return None, reg.values
    used = [eom.param_names[k] for k in used_symbols(reg)]
    if params is None:
        if used:
            raise SerialdynError(f"params: missing; the regressor depends on the chain's symbols {used}, "
                                 "expected their values: reg.base_at({name: value})")
        return None, None
    if isinstance(params, dict) and set(params) != set(eom.param_names):
        unknown = sorted(set(params) - set(eom.param_names))
        missing = [k for k in used if k not in params]
        if unknown or missing:
            raise SerialdynError(f"params: unknown names {unknown}, missing {missing}; expected values for {used}")
        symbols = [eom.chain.params[eom.param_names.index(k)] for k in params]
        return (ca.vertcat(*symbols), ca.DM(as_params(params, tuple(params)))), None
    values = as_params(params, eom.param_names)
    return (eom.params, ca.DM(values)), reg.parameter_values(values)
