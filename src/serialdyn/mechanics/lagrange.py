"""Euler–Lagrange equations by automatic differentiation of T and V (the seed's way).

    d/dt(∂L/∂θ̇) - ∂L/∂θ = φ_n,   L = T - V
    I(θ) θ̈ + h - ½ γ + ∂V/∂θ + ∂D/∂θ̇ = τ,
    I = ∂²T/∂θ̇²,  h = İ θ̇,  γ = [∂(I θ̇)/∂θ]ᵀ θ̇ = 2 ∂T/∂θ

with D the Rayleigh dissipation function of the joints' friction.
"""

from functools import cached_property

import casadi as ca

from ..descriptions.chain import Chain
from ..errors import SerialdynError, describe
from . import derivatives, energy, frames, newton_euler, terms
from .kinematics import links
from .linalg import cholesky_factor, factored_solve


class EulerLagrange:
    """Every symbolic term derived from one Chain, built on first access and kept.

    The mechanics only: sd.EquationsOfMotion adds numeric evaluation, printing and C to it.
    """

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
    def cholesky(self):
        """L with I = L Lᵀ (rows of SX), shared by the forward dynamics and its derivatives."""
        return cholesky_factor(self.I)

    @cached_property
    def forward_dynamics_expr(self):
        """θ̈ = I⁻¹ (τ - h + ½ γ - ∂V/∂θ - friction), by a Cholesky solve; not finite where I
        is not positive definite, which numeric evaluation turns into a SerialdynError."""
        return factored_solve(self.cholesky, self.tau_in - self.bias)

    # Derivatives for optimal control (see mechanics.derivatives)
    @cached_property
    def recursive_tau(self):
        """τ by the Newton–Euler recursion: the same τ in half the operations of ``tau``, and
        so are its derivatives (docs/derivatives.md measures both)."""
        return newton_euler.tau(self.chain, self.theta, self.dtheta, self.ddtheta)

    @cached_property
    def tau_wrt_theta(self):
        """∂τ/∂θ = ∂(I θ̈)/∂θ + ∂(h - ½ γ)/∂θ + ∂²V/∂θ², forward mode through Newton–Euler."""
        return derivatives.tau_wrt_theta(self.recursive_tau, self.theta)

    @cached_property
    def tau_wrt_dtheta(self):
        """∂τ/∂θ̇ = ∂(h - ½ γ)/∂θ̇ + ∂friction/∂θ̇ = 2 C + diag(b), forward mode through Newton–Euler."""
        return derivatives.tau_wrt_dtheta(self.recursive_tau, self.dtheta)

    @cached_property
    def ddtheta_wrt_theta(self):
        """∂θ̈/∂θ = -I⁻¹ ∂τ/∂θ at θ̈ = FD(θ, θ̇, τ)."""
        at = derivatives.at_acceleration(self.tau_wrt_theta, self.ddtheta, self.forward_dynamics_expr)
        return derivatives.ddtheta_wrt(self.cholesky, at)

    @cached_property
    def ddtheta_wrt_dtheta(self):
        """∂θ̈/∂θ̇ = -I⁻¹ ∂τ/∂θ̇ (which holds no θ̈)."""
        return derivatives.ddtheta_wrt(self.cholesky, self.tau_wrt_dtheta)

    @cached_property
    def ddtheta_wrt_tau(self):
        """∂θ̈/∂τ = I⁻¹."""
        return derivatives.ddtheta_wrt_tau(self.cholesky)

    # Frames and task space
    @property
    def frames(self):
        """The names of the chain's frames: base, every link (lumped ones included), tool."""
        return self.chain.frame_names

    def pose(self, frame):
        """T_0f (4 × 4): the frame in the base frame."""
        return frames.pose(self.links, self.chain.frame(frame))

    def jacobian(self, frame, reference="world"):
        """J (6 × n), t_f = [ω; v] = J θ̇, on the world's axes at the frame's origin or on the frame's."""
        return self._frame_term("jacobian", frame, reference)

    def jacobian_dot_dtheta(self, frame, reference="world"):
        """J̇ θ̇ (6 × 1): the frame's acceleration at θ̈ = 0, with ẍ = J θ̈ + J̇ θ̇."""
        return self._frame_term("jacobian_dot_dtheta", frame, reference)

    def frame_function(self, kind, frame, reference="world"):
        """casadi.Function of a frame's "pose" (theta), "jacobian" (theta) or
        "jacobian_dot_dtheta" (theta, dtheta), with params when the chain has symbols."""
        cache = self.__dict__.setdefault("_frame_functions", {})
        terms.frame_inputs(kind, 0)
        self.chain.frame(frame)
        key = (kind, frame, frames.checked_reference(reference))
        if key not in cache:
            expression = self.pose(frame) if kind == "pose" else self._frame_term(kind, frame, reference)
            names = terms.frame_inputs(kind, len(self.param_names))
            cache[key] = ca.Function(f"{kind}_{len(cache)}", [getattr(self, k) for k in names], [expression],
                                     list(names), [kind])
        return cache[key]

    def _frame_term(self, kind, frame, reference):
        cache = self.__dict__.setdefault("_frame_terms", {})
        chosen = self.chain.frame(frame)
        key = (kind, frame, frames.checked_reference(reference))
        if key not in cache:
            cache[key] = (frames.jacobian(self.chain.joints, self.links, chosen, reference) if kind == "jacobian" else
                          frames.jacobian_dot_dtheta(self.chain.joints, self.links, chosen, reference, self.dtheta))
        return cache[key]

    # The registry's view of the terms
    def expression(self, name):
        """The SX of a term by its name in ``terms.TERMS``."""
        return terms.expression(self, name)

    def function(self, name):
        """casadi.Function of one term, inputs named theta, dtheta, ddtheta, tau, params."""
        cache = self.__dict__.setdefault("_functions", {})
        if not (isinstance(name, str) and name in cache):   # terms.function refuses a name that is no term
            cache[name] = terms.function(self, name)
        return cache[name]

    def __repr__(self):
        return f"<serialdyn.EquationsOfMotion of {self.chain!r}>"

    def __reduce__(self):
        """Pickled as its chain: the other side derives again, term by term on first use, as
        here (for the Panda 30 times smaller than its terms serialised, which would save the
        receiver the tens of milliseconds of deriving them)."""
        return type(self), (self.chain,)


def _symbols(name, n):
    """theta1..thetan: 1-based names, as people read them."""
    return ca.vertcat(*(ca.SX.sym(f"{name}{i + 1}") for i in range(n)))


def checked_chain(chain):
    """``chain`` if it is a Chain, else an error saying where chains come from."""
    if not isinstance(chain, Chain):
        raise SerialdynError(f"chain: {describe(chain)} is not a serialdyn.Chain; expected sd.planar, sd.dh, sd.load...")
    return chain
