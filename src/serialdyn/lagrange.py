"""Euler–Lagrange equations by automatic differentiation of T and V (the seed's way).

    d/dt(∂L/∂θ̇) - ∂L/∂θ = φ_n,   L = T - V
    I(θ) θ̈ + h - ½ γ + ∂V/∂θ + ∂D/∂θ̇ = τ,
    I = ∂²T/∂θ̇²,  h = İ θ̇,  γ = [∂(I θ̇)/∂θ]ᵀ θ̇ = 2 ∂T/∂θ

with D the Rayleigh dissipation function of the joints' friction.
"""

from functools import cached_property

import casadi as ca
import numpy as np

from . import energy
from .cache import DEFAULT_FLAGS
from .chain import Chain
from .errors import SerialdynError, describe
from .kinematics import links
from .linalg import cholesky_solve
from .numeric import Evaluator


class EquationsOfMotion(Evaluator):
    """Everything derived from one Chain; terms are built on first access and kept."""

    def __init__(self, chain):
        self.chain = chain
        self.n = chain.n
        self.theta = _symbols("theta", self.n)
        self.dtheta = _symbols("dtheta", self.n)
        self.ddtheta = _symbols("ddtheta", self.n)
        self.tau_in = _symbols("tau", self.n)
        self.params = ca.vertcat(*chain.params) if chain.params else ca.SX(0, 1)
        self.param_names = chain.param_names
        self.links = links(chain, self.theta, self.dtheta)

    # The seed's per-body objects
    @cached_property
    def twists(self):
        """t_i = [ω_i; ċ_i], in frame i."""
        return tuple(link.twist for link in self.links)

    @cached_property
    def inertia_dyads(self):
        """M_i = diag(I_i, m_i 1)."""
        return tuple(energy.inertia_dyad(b) for b in self.chain.bodies)

    @cached_property
    def angular_velocity_dyads(self):
        """W_i = diag(Ω_i, 0)."""
        return tuple(energy.angular_velocity_dyad(link) for link in self.links)

    @cached_property
    def momenta(self):
        """μ_i = M_i t_i."""
        return tuple(energy.momentum(b, link) for b, link in zip(self.chain.bodies, self.links))

    # Energies
    @cached_property
    def T(self):
        """T = ½ Σ t_iᵀ M_i t_i."""
        return energy.kinetic_energy(self.chain, self.links, self.dtheta)

    @cached_property
    def V(self):
        """V = -Σ m_i gᵀ c_i."""
        return energy.potential_energy(self.chain, self.links)

    @cached_property
    def L(self):
        """L = T - V."""
        return self.T - self.V

    @cached_property
    def D(self):
        """Rayleigh dissipation D, with friction = ∂D/∂θ̇."""
        return energy.rayleigh_dissipation(self.chain, self.dtheta)

    # Derivatives of T
    @cached_property
    def p(self):
        """Generalized momentum p = ∂T/∂θ̇ = I θ̇ (reverse mode: O(n))."""
        return ca.gradient(self.T, self.dtheta)

    @cached_property
    def I(self):
        """I(θ) = ∂²T/∂θ̇² = ∂p/∂θ̇."""
        return ca.jacobian(self.p, self.dtheta)

    @cached_property
    def Idot(self):
        """İ = Σ_k ∂I/∂θ_k θ̇_k."""
        return ca.reshape(ca.jtimes(ca.vec(self.I), self.theta, self.dtheta), self.n, self.n)

    @cached_property
    def Iprime(self):
        """I' = ∂(I θ̇)/∂θ."""
        return ca.jacobian(self.p, self.theta)

    @cached_property
    def h(self):
        """h = İ θ̇ = (∂p/∂θ) θ̇ (forward mode)."""
        return ca.jtimes(self.p, self.theta, self.dtheta)

    @cached_property
    def dTdtheta(self):
        """∂T/∂θ = ½ γ."""
        return ca.gradient(self.T, self.theta)

    @cached_property
    def gamma(self):
        """γ = [∂(I θ̇)/∂θ]ᵀ θ̇ = 2 ∂T/∂θ."""
        return 2 * self.dTdtheta

    @cached_property
    def coriolis(self):
        """C θ̇ = h - ½ γ, formed as h - ∂T/∂θ (fewer operations)."""
        return self.h - self.dTdtheta

    @cached_property
    def C(self):
        """Coriolis matrix of Christoffel symbols, C = ½ (İ + I' - I'ᵀ).

        C_kj = Σ_i ½ (∂I_kj/∂θ_i + ∂I_ki/∂θ_j - ∂I_ij/∂θ_k) θ̇_i, so C θ̇ = h - ½ γ and
        İ - 2C = I'ᵀ - I' is skew-symmetric.
        """
        return 0.5 * (self.Idot + self.Iprime - self.Iprime.T)

    @cached_property
    def gravity(self):
        """∂V/∂θ."""
        return ca.gradient(self.V, self.theta)

    @cached_property
    def friction(self):
        """∂D/∂θ̇ = b θ̇ + f sign(θ̇)."""
        return energy.friction_torque(self.chain, self.dtheta)

    @cached_property
    def tau(self):
        """τ = d/dt(∂T/∂θ̇) - ∂T/∂θ + ∂V/∂θ + ∂D/∂θ̇, never forming I.

        d/dt p is one forward directional derivative of p along (θ̇, θ̈): O(n) in all.
        """
        q = ca.vertcat(self.theta, self.dtheta)
        dpdt = ca.jtimes(self.p, q, ca.vertcat(self.dtheta, self.ddtheta))
        return dpdt - self.dTdtheta + self.gravity + self.friction

    @cached_property
    def bias(self):
        """τ at θ̈ = 0: h - ½ γ + ∂V/∂θ + friction."""
        return self.coriolis + self.gravity + self.friction

    @cached_property
    def forward_dynamics_expr(self):
        """θ̈ = I⁻¹ (τ - h + ½ γ - ∂V/∂θ - friction), by a Cholesky solve; NaN where I is
        not positive definite, which ``evaluate`` turns into a SerialdynError."""
        return cholesky_solve(self.I, self.tau_in - self.bias)

    def evaluate(self, name, theta=None, dtheta=None, ddtheta=None, tau=None, params=None):
        """A term's value at one state (1-D arrays) or N states (arrays of shape (N, n));
        the forward dynamics raises SerialdynError where I(θ) is not positive definite."""
        value = super().evaluate(name, theta=theta, dtheta=dtheta, ddtheta=ddtheta, tau=tau, params=params)
        if name == "forward_dynamics" and not np.all(np.isfinite(value)):
            raise not_positive_definite(theta, len(value) if np.ndim(value) == 2 else 0)
        return value

    # People and controllers
    def latex(self, name):
        """LaTeX of a term or entry ("tau", "I[1,1]", "h2") in textbook notation."""
        from .printing import latex

        return latex(self, name)

    def compile(self, cache=None, native=False, flags=DEFAULT_FLAGS, compiler=None, formulation="recursive"):
        """The numeric methods (a ``serialdyn.Compiled``), backed by generated C compiled once
        and cached; see docs/compiled.md.

        cache: the cache directory (default $SERIALDYN_CACHE, else $XDG_CACHE_HOME/serialdyn
        or ~/.cache/serialdyn); a read-only one serves the libraries it holds.
        native: add -march=native (the host's CPU becomes part of the cache key).
        flags: the compiler's flags as a list of strings (-fPIC -shared are always added);
        under -ffast-math, -Ofast and the like the results stay within 1e-12 (docs/c-code.md).
        compiler: the C compiler as a command (default $CC, else cc, gcc or clang on PATH);
        without one, CasADi evaluates instead, with a warning.
        formulation: "recursive" (default) or "lagrange", as for sd.generate_c.
        """
        from .compiled import compile_eom

        return compile_eom(self, cache=cache, native=native, flags=flags, compiler=compiler,
                           formulation=formulation)

    def _repr_latex_(self):
        from .printing import repr_latex

        return repr_latex(self)

    def _repr_html_(self):
        from .printing import repr_html

        return repr_html(self)

    def __repr__(self):
        return f"<serialdyn.EquationsOfMotion of {self.chain!r}>"


def not_positive_definite(theta, count):
    """The error of a forward dynamics at ``theta`` (or one of ``count`` states) where the
    Cholesky factorization of I meets a pivot <= 0."""
    at = f"one of the {count} states" if count else f"theta={describe(np.asarray(theta).tolist())}"
    return SerialdynError(f"forward_dynamics: I(theta) is not positive definite at {at}; expected a chain "
                          "(and params) in which every joint moves some mass or rotational inertia "
                          "(a massless tip body moves none)")


def _symbols(name, n):
    """theta1..thetan: 1-based names, as people read them."""
    return ca.vertcat(*(ca.SX.sym(f"{name}{i + 1}") for i in range(n)))


def derive(chain):
    """The equations of motion of a Chain (terms are built lazily, on first use)."""
    if not isinstance(chain, Chain):
        raise SerialdynError(f"chain: {describe(chain)} is not a serialdyn.Chain; expected sd.planar, sd.dh, sd.load...")
    return EquationsOfMotion(chain)
