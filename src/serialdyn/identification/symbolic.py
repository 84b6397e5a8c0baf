"""Exact base parameters when the geometry is symbolic: K as expressions of the chain's
symbols that Y depends on (lengths, offsets, g, angles).

The grouping's structure, which columns B are kept and which depend on them, is Gautier's
QR (base.base_parameters) at one random numeric geometry: the generic structure, which holds
wherever the geometry is not special (a length exactly 0, or axes made parallel by it). Each
coefficient of Y_D = Y_B X is then a function of the geometry. When the symbols are lengths
it is a polynomial: Khalil's grouping moves a body's parameters through the translation to
the previous frame (parallel-axis terms, quadratic in it) and sums along the chain, as in the
planar 3R's ZZ1R = ZZ1 + a1² (M2 + M3); a symbolic angle (a DH twist α, a fixed rotation)
enters through the rotations, so polynomially through its cosine and sine (SYMORO's C α, S α).
Which symbols are angles is decided first: along a line through a random geometry in each
symbol, X is a polynomial of degree ≤ 4 in a length and not in an angle. Then X is fitted at
random geometries by polynomials of total degree ≤ 2, 3, 4 in the lengths (the first that
fits to 1e-9) and of degree ≤ 2 in sin α, cos α of each angle (cos α to the power 0 or 1, as
cos² α = 1 - sin² α would make the basis degenerate; terms below 1e-8 refitted away), its
coefficients snapped to round
fractions (denominators up to 1000, within 1e-11) or zero, and the result verified:
Y_B K = Y at fresh random states and fresh random geometry to ``VERIFIED`` of Y's largest
entry. What fits no such polynomial is refused.
"""

import itertools
from dataclasses import dataclass
from fractions import Fraction
from functools import cached_property

import casadi as ca
import numpy as np

from ..errors import SerialdynError
from .base import (VERIFIED, BaseParameters, base_parameters, fix, geometry_fixed, grouping_error, sample_count,
                   sample_states, used_symbols)
from .stacking import stack_rows

# The total degrees in the lengths tried, in turn.
DEGREES = (2, 3, 4)
# The degree in the cosine and sine of each angle (a rotation's entries are of degree 1, and a
# body grouped through it takes them twice).
ANGLE_DEGREE = 2
# More monomials than this: not tried (the fit samples twice as many geometries).
MONOMIALS = 2000
# A fit whose residual is below this (relative to X's largest entry) is exact.
FITTED = 1e-9
# A fitted coefficient this close (relative) to a round fraction is that fraction; one this
# small (relative to X's largest entry) is 0. The fit's own error is ~1e-13.
SNAPPED = 1e-11
# Terms of a fit below this (relative to X's largest entry) are refitted away (``pruned``).
PRUNED = 1e-8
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
    used = used_symbols(reg)
    names = tuple(eom.param_names[k] for k in used)
    symbols = ca.vertcat(*(eom.chain.params[k] for k in used)) if used else ca.SX(0, 1)
    rng = np.random.default_rng(seed)
    structure = base_parameters(reg, dict(zip(names, rng.uniform(*RANGE, len(names)))))
    kept = list(structure.indices)
    dependent = [k for k in range(reg.p) if k not in kept and np.any(structure.K[:, k])]
    sample = ca.Function("W", [eom.theta, eom.dtheta, eom.ddtheta, symbols], [reg.Y])
    count = sample_count(reg)
    states = sample_states(rng, eom.n, count)
    angle = angles(sample, states, rng, kept, dependent, len(used))
    fitted = next((f for f in (polynomial_fit(sample, states, rng, kept, dependent, angle, degree)
                                for degree in DEGREES) if f is not None), None)
    K = kernel(fitted[1], kept, dependent, reg.p, symbols, angle) if fitted else None
    if K is None or not verified(sample, K, kept, rng, eom.n, count, len(used)):
        raise SerialdynError(f"base parameters: the coefficients of the grouping are not polynomials of degree at most "
                             f"{DEGREES[-1]} in the chain's symbols {list(names)} (of degree {ANGLE_DEGREE} in the "
                             f"cosine and sine of {[x for x, a in zip(names, angle) if a]}) with at most {MONOMIALS} "
                             "terms; expected lengths and angles (else give numbers with reg.base_at)")
    degree, polynomials = fitted
    combinations = tuple(written(name, k, polynomials, kept, dependent, reg.names, names, angle)
                         for k, name in enumerate(structure.names))
    return SymbolicBaseParameters(reg, structure.names, K, reg.Y[:, kept], tuple(kept), names, combinations, degree)


def angles(sample, states, rng, kept, dependent, symbols):
    """Per symbol, whether it is an angle: X along a line in it, through a random geometry,
    fits no polynomial of degree ≤ DEGREES[-1] (cos and sin are far from any on the line's
    length 1)."""
    out = []
    line = np.linspace(*RANGE, 2 * DEGREES[-1] + 3)
    for k in range(symbols):
        geometry = np.tile(rng.uniform(*RANGE, symbols), (len(line), 1))
        geometry[:, k] = line
        X = np.array([coefficients(W, g, kept, dependent) for W, g in zip(regressors_at(sample, states, geometry),
                                                                          geometry)]).reshape(len(line), -1)
        design = np.vander(line, DEGREES[-1] + 1)
        residual = design @ np.linalg.lstsq(design, X, rcond=None)[0] - X
        out.append(bool(np.abs(residual).max() > FITTED * max(np.abs(X).max(), 1.0)))
    return tuple(out)


def polynomial_fit(sample, states, rng, kept, dependent, angle, degree):
    """(degree, X as polynomials: per kept k, per dependent d, [(coefficient, exponents)]) fitted
    exactly at random geometries, or None (no exact fit, or too many monomials to try)."""
    monomials = exponents(angle, degree)
    if len(monomials) > MONOMIALS:
        return None
    geometry = fitting_geometry(rng, 2 * len(monomials) + 5 if angle else 1, angle)
    X = np.array([coefficients(W, g, kept, dependent) for W, g in zip(regressors_at(sample, states, geometry), geometry)])
    X = X.reshape(len(geometry), -1)
    design = np.array([[monomial(g, e, angle, np) for e in monomials] for g in geometry])
    fit = np.linalg.lstsq(design, X, rcond=None)[0]
    scale = max(np.abs(X).max(), 1.0)
    if not np.abs(design @ fit - X).max() <= FITTED * scale:
        return None
    for k in range(X.shape[1]):
        fit[:, k] = pruned(design, X[:, k], fit[:, k], scale)
    columns = lambda k, d: fit[:, k * len(dependent) + d]
    return degree, [[[(snap(c, scale), e) for c, e in zip(columns(k, d), monomials)] for d in range(len(dependent))]
                    for k in range(len(kept))]


def pruned(design, x, c, scale):
    """The fit c of x refitted on its terms above PRUNED (a large basis leaves ~1e-10 of
    round-off on the others), when that still fits; else c."""
    support = np.abs(c) > PRUNED * scale
    refit = np.zeros_like(c)
    if support.any():
        refit[support] = np.linalg.lstsq(design[:, support], x, rcond=None)[0]
    return refit if np.abs(design @ refit - x).max() <= FITTED * scale else c


def fitting_geometry(rng, count, angle):
    """``count`` random geometries: lengths in RANGE, angles around the whole circle (on a
    short arc sin^a cos^b are nearly dependent)."""
    lengths = rng.uniform(*RANGE, (count, len(angle)))
    return np.where(np.array(angle, bool), rng.uniform(-np.pi, np.pi, (count, len(angle))), lengths)


def exponents(angle, degree):
    """The monomials, each a tuple of (a, b) per symbol: x^a for a length x (b = 0), of total
    degree ≤ ``degree`` in the lengths; sin^a α cos^b α for an angle α, a + b ≤ ANGLE_DEGREE
    and b ≤ 1, for each angle."""
    options = [[(a, b) for a in range(ANGLE_DEGREE + 1) for b in (0, 1) if a + b <= ANGLE_DEGREE] if is_angle
               else [(a, 0) for a in range(degree + 1)] for is_angle in angle]
    return [e for e in itertools.product(*options)
            if sum(a for (a, _), is_angle in zip(e, angle) if not is_angle) <= degree]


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
    if not grouping_error(W_D, W_B, X, of=W) <= VERIFIED:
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


def kernel(polynomials, kept, dependent, p, symbols, angle):
    """K as SX: 1 at (k, B_k), the polynomial X_kd at (k, d)."""
    K = ca.SX(len(kept), p)
    for k, column in enumerate(kept):
        K[k, column] = 1
        for d, polynomial in zip(dependent, polynomials[k]):
            K[k, d] = sum((float(c) * monomial(symbols, e, angle, ca) for c, e in polynomial if c != 0), ca.SX(0))
    return ca.sparsify(ca.simplify(K))


def monomial(values, powers, angle, lib):
    """Π x^a over the lengths x, sin^a α cos^b α over the angles α, of the symbols' ``values``
    (numpy, or SX with ``lib`` ca)."""
    out = 1
    for k, ((a, b), is_angle) in enumerate(zip(powers, angle)):
        x = values[k]
        if is_angle:
            out = out * (lib.sin(x) ** a if a else 1) * (lib.cos(x) if b else 1)
        elif a:
            out = out * x ** a
    return out


def verified(sample, K, kept, rng, n, count, symbols):
    """Y_B K = Y at fresh states and fresh geometry (three draws in (-2, 2)), to VERIFIED of Y's largest entry."""
    geometry = rng.uniform(-2.0, 2.0, (3, symbols))
    K_of = ca.Function("K", [sample.sx_in(3)], [K])
    for g, W in zip(geometry, regressors_at(sample, sample_states(rng, n, count), geometry)):
        K_at = K_of(g).full()
        if not grouping_error(W, W[:, kept], K_at) <= VERIFIED:
            return False
    return True


def written(name, k, polynomials, kept, dependent, standard, symbols, angle):
    """"ZZ1R = ZZ1 + a1² M2 + a1² M3": β_k as its standard parameters, coefficients exact."""
    terms = [f"+ {standard[kept[k]]}"]
    for d, polynomial in zip(dependent, polynomials[k]):
        nonzero = [(c, e) for c, e in polynomial if c != 0]
        if nonzero:
            sign, factor = coefficient_text(nonzero, symbols, angle)
            terms.append(f"{sign} {factor + ' ' if factor else ''}{standard[d]}")
    text = " ".join(terms)[2:]
    return name if text == name else f"{name} = {text}"


def coefficient_text(terms, symbols, angle):
    """(sign, text) of a polynomial's nonzero terms: ("+", "a1²"), ("-", "0.316 a2"),
    ("+", "") for 1, ("+", "(a1² + 2 a1 a2)") for several; angles as "sin² alpha2 cos alpha2"."""
    parts = []
    for c, e in terms:
        factors = " ".join(factor_text(name, a, b, is_angle) for name, (a, b), is_angle in zip(symbols, e, angle)
                           if a or b)
        magnitude = abs(c)
        number = "" if magnitude == 1 else number_text(magnitude)
        parts.append(("-" if c < 0 else "+", " ".join(x for x in (number, factors) if x) or "1"))
    if len(parts) == 1:
        sign, text = parts[0]
        return sign, "" if text == "1" else text
    body = " ".join(f"{sign} {text}" for sign, text in parts)
    return "+", "(" + (body[2:] if body.startswith("+") else "-" + body[2:]) + ")"


def factor_text(name, a, b, is_angle):
    """"a1²", or for an angle "sin² alpha2", "cos alpha2", "sin alpha2 cos alpha2"."""
    power = lambda text, p: text + (str(p).translate(_SUPERSCRIPTS) if p > 1 else "")
    if not is_angle:
        return power(name, a)
    return " ".join(x for x in ((power("sin", a) + f" {name}") if a else "", f"cos {name}" if b else "") if x)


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
