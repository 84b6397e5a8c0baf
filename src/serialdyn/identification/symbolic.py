"""Exact base parameters when the geometry is symbolic: K as expressions of the chain's
symbols that Y depends on (lengths, offsets, g).

The grouping's structure, which columns B are kept and which depend on them, is Gautier's
QR (base.base_parameters) at one random numeric geometry: the generic structure, which holds
wherever the geometry is not special (a length exactly 0, or axes made parallel by it). Each
coefficient of Y_D = Y_B X is then a function of the geometry. When the symbols are lengths
it is a polynomial: Khalil's grouping moves a body's parameters through the translation to
the previous frame (parallel-axis terms, quadratic in it) and sums along the chain, as in the
planar 3R's ZZ1R = ZZ1 + a1² (M2 + M3). So X is fitted by a polynomial of total degree
≤ 2, 3, 4 in the symbols (the first that fits to 1e-9) at random geometries, its coefficients
snapped to round fractions (denominators up to 1000, within 1e-11) or zero, and the result
verified: Y_B K = Y at fresh random states and fresh random geometry to ``VERIFIED`` of Y's
largest entry. Symbols inside a sine or cosine (a symbolic twist or joint offset) make
coefficients that are not polynomials in the symbols: refused by that check.
"""

import itertools
from dataclasses import dataclass
from fractions import Fraction
from functools import cached_property

import casadi as ca
import numpy as np

from ..errors import SerialdynError
from .base import VERIFIED, BaseParameters, base_parameters, fix, geometry_fixed, sample_states
from .stacking import stack_rows

DEGREES = (2, 3, 4)
# More monomials than this at a degree: that degree is not tried (the fit would need as many
# base parameter computations' worth of samples).
MONOMIALS = 400
# A fit whose residual is below this (relative to X's largest entry) is exact.
FITTED = 1e-9
# A fitted coefficient this close (relative) to a round fraction is that fraction; one this
# small (relative to X's largest entry) is 0. The fit's own error is ~1e-13.
SNAPPED = 1e-11
# Geometric symbols are sampled in this range: away from 0, where lengths make special geometry.
RANGE = (0.5, 1.5)
_SUPERSCRIPTS = str.maketrans("0123456789", "⁰¹²³⁴⁵⁶⁷⁸⁹")


@dataclass(frozen=True)
class SymbolicBaseParameters:
    """β = K π with K exact in the geometric symbols.

    names: the b names (as BaseParameters'); K: casadi.SX b x p of ``symbols``; Y: casadi.SX
    n x b, the columns B of Y (symbolic); indices: B; symbols: the names of the chain's
    symbols K may depend on (those Y depends on); combinations: each β_k written out,
    "ZZ1R = ZZ1 + a1² M2 + a1² M3"; degree: the polynomials' total degree used. As
    generate_c's base=, NAME_base_regressor takes the geometry from params.
    """

    regressor: object
    names: tuple
    K: ca.SX
    Y: ca.SX
    indices: tuple
    symbols: tuple
    combinations: tuple
    degree: int
    fixed = None      # as BaseParameters': no symbol fixed (generate_c's base= reads it)

    @property
    def b(self):
        return len(self.names)

    @cached_property
    def beta(self):
        """β = K π as SX of the chain's symbols."""
        return ca.mtimes(self.K, self.regressor.pi)

    def at(self, params):
        """sd.BaseParameters at values of the chain's symbols (as reg.base_at takes them): K
        evaluated, Y's symbols fixed; valid at any geometry, minimal where it is not special."""
        reg = self.regressor
        fixed, values = geometry_fixed(reg, params)
        K = ca.evalf(fix(self.K, fixed)).full()
        base_values = K @ values if values is not None else None
        return BaseParameters(reg, self.names, K, fix(self.Y, fixed), self.indices, base_values, fixed)

    def __str__(self):
        return "\n".join(self.combinations)

    def __repr__(self):
        return f"<serialdyn.SymbolicBaseParameters: {self.b} of {self.regressor.p}, in {list(self.symbols)}>"


def symbolic_base(reg, seed=0):
    """The base parameters of ``reg`` with K exact in the symbols Y depends on."""
    eom = reg.eom
    used = [k for k, symbol in enumerate(eom.chain.params) if ca.depends_on(reg.Y, symbol)]
    names = tuple(eom.param_names[k] for k in used)
    symbols = ca.vertcat(*(eom.chain.params[k] for k in used)) if used else ca.SX(0, 1)
    rng = np.random.default_rng(seed)
    structure = base_parameters(reg, dict(zip(names, rng.uniform(*RANGE, len(names)))))
    kept = list(structure.indices)
    dependent = [k for k in range(reg.p) if k not in kept and np.any(structure.K[:, k])]
    sample = ca.Function("W", [eom.theta, eom.dtheta, eom.ddtheta, symbols], [reg.Y])
    count = max(20, 3 * reg.p // eom.n + 10)
    states = sample_states(rng, eom.n, count)
    fitted = next((f for f in (polynomial_fit(sample, states, rng, kept, dependent, len(used), degree)
                                for degree in DEGREES) if f is not None), None)
    K = kernel(fitted[1], kept, dependent, reg.p, symbols) if fitted else None
    if K is None or not verified(sample, K, kept, rng, eom.n, count, len(used)):
        raise SerialdynError(f"base parameters: the coefficients of the grouping are not polynomials of degree at most "
                             f"{DEGREES[-1]} in the chain's symbols {list(names)}; expected lengths (symbolic angles "
                             "are not supported: give them numbers with reg.base_at)")
    degree, polynomials = fitted
    combinations = tuple(written(name, k, polynomials, kept, dependent, reg.names, names)
                         for k, name in enumerate(structure.names))
    return SymbolicBaseParameters(reg, structure.names, K, reg.Y[:, kept], tuple(kept), names, combinations, degree)


def polynomial_fit(sample, states, rng, kept, dependent, symbols, degree):
    """(degree, X as polynomials: per kept k, per dependent d, [(coefficient, exponents)]) fitted
    exactly at random geometries, or None (no exact fit, or too many monomials to try)."""
    monomials = exponents(symbols, degree)
    if len(monomials) > MONOMIALS:
        return None
    geometry = rng.uniform(*RANGE, (2 * len(monomials) + 5 if symbols else 1, symbols))
    X = np.array([coefficients(W, g, kept, dependent) for W, g in zip(regressors_at(sample, states, geometry), geometry)])
    X = X.reshape(len(geometry), -1)
    design = np.array([[np.prod(g ** np.array(e)) for e in monomials] for g in geometry])
    fit = np.linalg.lstsq(design, X, rcond=None)[0]
    scale = max(np.abs(X).max(), 1.0)
    if not np.abs(design @ fit - X).max() <= FITTED * scale:
        return None
    columns = lambda k, d: fit[:, k * len(dependent) + d]
    return degree, [[[(snap(c, scale), e) for c, e in zip(columns(k, d), monomials)] for d in range(len(dependent))]
                    for k in range(len(kept))]


def exponents(count, degree):
    """The exponent tuples of the monomials in ``count`` variables of total degree ≤ degree."""
    out = []
    for total in range(degree + 1):
        for factors in itertools.combinations_with_replacement(range(count), total):
            out.append(tuple(factors.count(k) for k in range(count)))
    return out


def regressors_at(sample, states, geometry):
    """W at the states for each row of ``geometry``: (M, N·n, p), in one mapped call."""
    theta, dtheta, ddtheta = states
    count, M = theta.shape[0], len(geometry)
    tiled = [np.tile(x, (M, 1)).T for x in (theta, dtheta, ddtheta)]
    value = np.array(sample.map(M * count)(*tiled, np.repeat(geometry, count, axis=0).T))
    return stack_rows(value, theta.shape[1], M * count).reshape(M, count * theta.shape[1], -1)


def coefficients(W, geometry, kept, dependent):
    """X with W_D = W_B X at one numeric geometry (b x d)."""
    W_B, W_D = W[:, kept], W[:, dependent]
    X = np.linalg.lstsq(W_B, W_D, rcond=None)[0]
    if np.abs(W_B @ X - W_D).max() > VERIFIED * max(np.abs(W).max(), 1e-300):
        raise SerialdynError(f"base parameters: at the geometry {geometry.tolist()} the grouping found at another "
                             "one does not hold; expected a generic structure (a chain near a singular geometry?)")
    return X


def snap(c, scale):
    """c as a round fraction (denominator ≤ 1000) when within ``SNAPPED`` of one, 0 when
    below ``SNAPPED`` of ``scale``; else as it is (a number of the chain's own geometry)."""
    if abs(c) < SNAPPED * scale:
        return Fraction(0)
    fraction = Fraction(c).limit_denominator(1000)
    return fraction if abs(float(fraction) - c) <= SNAPPED * abs(c) else c


def kernel(polynomials, kept, dependent, p, symbols):
    """K as SX: 1 at (k, B_k), the polynomial X_kd at (k, d)."""
    K = ca.SX(len(kept), p)
    for k, column in enumerate(kept):
        K[k, column] = 1
        for d, polynomial in zip(dependent, polynomials[k]):
            K[k, d] = sum((float(c) * monomial(symbols, e) for c, e in polynomial if c != 0), ca.SX(0))
    return ca.sparsify(ca.simplify(K))


def monomial(symbols, powers):
    """Π symbols_k ** powers_k as SX."""
    out = ca.SX(1)
    for k, power in enumerate(powers):
        out = out * symbols[k] ** power if power else out
    return out


def verified(sample, K, kept, rng, n, count, symbols):
    """Y_B K = Y at fresh states and fresh geometry (three draws in (-2, 2)), to VERIFIED of Y's largest entry."""
    geometry = rng.uniform(-2.0, 2.0, (3, symbols))
    K_of = ca.Function("K", [sample.sx_in(3)], [K])
    for g, W in zip(geometry, regressors_at(sample, sample_states(rng, n, count), geometry)):
        K_at = K_of(g).full()
        if not np.abs(W - W[:, kept] @ K_at).max() <= VERIFIED * max(np.abs(W).max(), 1e-300):
            return False
    return True


def written(name, k, polynomials, kept, dependent, standard, symbols):
    """"ZZ1R = ZZ1 + a1² M2 + a1² M3": β_k as its standard parameters, coefficients exact."""
    terms = [f"+ {standard[kept[k]]}"]
    for d, polynomial in zip(dependent, polynomials[k]):
        nonzero = [(c, e) for c, e in polynomial if c != 0]
        if nonzero:
            sign, factor = coefficient_text(nonzero, symbols)
            terms.append(f"{sign} {factor + ' ' if factor else ''}{standard[d]}")
    text = " ".join(terms)[2:]
    return name if text == name else f"{name} = {text}"


def coefficient_text(terms, symbols):
    """(sign, text) of a polynomial's nonzero terms: ("+", "a1²"), ("-", "0.316 a2"),
    ("+", "") for 1, ("+", "(a1² + 2 a1 a2)") for several."""
    parts = []
    for c, e in terms:
        factors = " ".join(s + (str(p).translate(_SUPERSCRIPTS) if p > 1 else "") for s, p in zip(symbols, e) if p)
        magnitude = abs(c)
        number = "" if magnitude == 1 else number_text(magnitude)
        parts.append(("-" if c < 0 else "+", " ".join(x for x in (number, factors) if x) or "1"))
    if len(parts) == 1:
        sign, text = parts[0]
        return sign, "" if text == "1" else text
    body = " ".join(f"{sign} {text}" for sign, text in parts)
    return "+", "(" + (body[2:] if body.startswith("+") else "-" + body[2:]) + ")"


def number_text(x):
    """A fraction as "1/3", one with a finite decimal expansion (1/4, 2/5) and any float as
    the decimal, to 10 digits."""
    if isinstance(x, Fraction) and not decimal(x.denominator):
        return str(x)
    return f"{float(x):.10g}"


def decimal(denominator):
    """Whether 1/denominator has a finite decimal expansion (no prime factors but 2 and 5)."""
    for prime in (2, 5):
        while denominator % prime == 0:
            denominator //= prime
    return denominator == 1
