"""sd.EquationsOfMotion: the mechanics' terms, with numeric evaluation, printing and C
attached by composition (the mechanics import none of them)."""

from .evaluation.numeric import Evaluator
from .mechanics.lagrange import EulerLagrange, checked_chain


class EquationsOfMotion(EulerLagrange):
    """Everything derived from one Chain; terms are built on first access and kept.

    The symbolic terms (I, h, gamma, gravity, C, tau, T, V, ...) come from the mechanics;
    the methods below hand them to numeric evaluation, the printer and the C compiler.
    """

    def __init__(self, chain):
        super().__init__(chain)
        self.evaluator = Evaluator(self)

    def evaluate(self, name, theta=None, dtheta=None, ddtheta=None, tau=None, params=None):
        """A term's value at one state (1-D arrays) or N states (arrays of shape (N, n))."""
        return self.evaluator.evaluate(name, theta=theta, dtheta=dtheta, ddtheta=ddtheta, tau=tau, params=params)

    def inverse_dynamics(self, theta, dtheta, ddtheta, params=None):
        """τ = I θ̈ + h - ½ γ + ∂V/∂θ + friction."""
        return self.evaluate("tau", theta=theta, dtheta=dtheta, ddtheta=ddtheta, params=params)

    def mass_matrix(self, theta, params=None):
        """I(θ)."""
        return self.evaluate("I", theta=theta, params=params)

    def forward_dynamics(self, theta, dtheta, tau, params=None):
        """θ̈ = I⁻¹ (τ - h + ½ γ - ∂V/∂θ - friction)."""
        return self.evaluate("forward_dynamics", theta=theta, dtheta=dtheta, tau=tau, params=params)

    def inverse_dynamics_derivatives(self, theta, dtheta, ddtheta, params=None):
        """(∂τ/∂θ, ∂τ/∂θ̇): each (n, n), or (N, n, n) for N states."""
        return self.evaluate("inverse_dynamics_derivatives", theta=theta, dtheta=dtheta, ddtheta=ddtheta,
                             params=params)

    def forward_dynamics_derivatives(self, theta, dtheta, tau, params=None):
        """(∂θ̈/∂θ, ∂θ̈/∂θ̇, ∂θ̈/∂τ = I⁻¹) at θ̈ = FD(θ, θ̇, τ): each (n, n), or (N, n, n)."""
        return self.evaluate("forward_dynamics_derivatives", theta=theta, dtheta=dtheta, tau=tau, params=params)

    def latex(self, name):
        """LaTeX of a term or entry ("tau", "I[1,1]", "h2") in textbook notation."""
        from .notation.printing import latex

        return latex(self, name)

    def compile(self, **options):
        """The numeric methods, backed by generated C compiled once and cached."""
        from .evaluation.compiled import compile_eom

        return compile_eom(self, **options)

    def _repr_latex_(self):
        from .notation.printing import repr_latex

        return repr_latex(self)

    def _repr_html_(self):
        from .notation.printing import repr_html

        return repr_html(self)


def derive(chain):
    """The equations of motion of a Chain (terms are built lazily, on first use)."""
    return EquationsOfMotion(checked_chain(chain))
