"""sd.EquationsOfMotion: the mechanics' terms, with numeric evaluation, printing and C
attached by composition (the mechanics import none of them)."""

import numbers

import casadi as ca
import numpy as np

from .descriptions.symbols import MAGNITUDE
from .errors import SerialdynError, describe
from .evaluation import task_space
from .evaluation.cache import DEFAULT_FLAGS
from .evaluation.numeric import Evaluator, as_states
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

    def inverse_dynamics(self, theta, dtheta, ddtheta, params=None, wrenches=None):
        """τ = I θ̈ + h - ½ γ + ∂V/∂θ + friction − Σ J_fᵀ w_f.

        wrenches: {frame: w} of wrenches w = [n; f] (moment first, as the seed's w_i) that the
        environment exerts on the robot at each frame's origin, on the world's axes.
        """
        tau = self.evaluate("tau", theta=theta, dtheta=dtheta, ddtheta=ddtheta, params=params)
        for frame, wrench in _wrenches(wrenches).items():
            tau = tau - self.wrench_torques(frame, theta, wrench, params=params)
        return tau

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

    # Frames and task space, in numbers
    def frame_pose(self, frame, theta, params=None):
        """T_0f: (4, 4), or (N, 4, 4) for N states."""
        return self.evaluator.call(self.frame_function("pose", frame), ("matrix",), theta=theta, params=params)[0]

    def frame_jacobian(self, frame, theta, reference="world", params=None):
        """J (6, n), or (N, 6, n): rows [ω; v] on the world's axes ("world") or the frame's ("local")."""
        return self.evaluator.call(self.frame_function("jacobian", frame, reference), ("matrix",), theta=theta,
                                   params=params)[0]

    def frame_jacobian_dot_dtheta(self, frame, theta, dtheta, reference="world", params=None):
        """J̇ θ̇ (6,), or (N, 6): the classical acceleration of the frame at θ̈ = 0."""
        return self.evaluator.call(self.frame_function("jacobian_dot_dtheta", frame, reference), ("vector",),
                                   theta=theta, dtheta=dtheta, params=params)[0]

    def wrench_torques(self, frame, theta, wrench, reference="world", params=None):
        """Jᵀ w: the joint torques that balance a wrench w = [n; f] at the frame's origin."""
        jacobian = self.frame_jacobian(frame, theta, reference, params)
        w, batch = as_states(wrench, 6, "wrench")
        states = len(jacobian) if jacobian.ndim == 3 else None
        if None not in (batch, states) and batch != states:
            raise SerialdynError(f"wrench: {batch} states where theta has {states}; expected {states} (or one wrench)")
        return (np.swapaxes(jacobian, -1, -2) @ w[..., None])[..., 0]

    def operational_space_inertia(self, frame, theta, reference="world", rows=None, damping=0.0, params=None):
        """Λ = (J I⁻¹ Jᵀ)⁻¹ over the task ``rows`` of [ω; v] (all six by default): an error
        where J loses rank, unless ``damping`` λ > 0 gives (J I⁻¹ Jᵀ + λ² 1)⁻¹."""
        jacobian = self.frame_jacobian(frame, theta, reference, params)[..., task_space.task_rows(rows), :]
        return task_space.operational_space_inertia(jacobian, self.mass_matrix(theta, params), _damping(damping))

    def operational_space_bias(self, frame, theta, dtheta, reference="world", rows=None, damping=0.0, params=None):
        """μ = Λ (J I⁻¹ b − J̇ θ̇), with Λ ẍ + μ = F for the task wrench F (τ = Jᵀ F)."""
        chosen = task_space.task_rows(rows)
        jacobian = self.frame_jacobian(frame, theta, reference, params)[..., chosen, :]
        inertia = self.mass_matrix(theta, params)
        lam = task_space.operational_space_inertia(jacobian, inertia, _damping(damping))
        bias = self.evaluate("bias", theta=theta, dtheta=dtheta, params=params)
        jdot = self.frame_jacobian_dot_dtheta(frame, theta, dtheta, reference, params)[..., chosen]
        return task_space.operational_space_bias(lam, jacobian, inertia, bias, jdot)

    def latex(self, name, form="auto"):
        """LaTeX of a term or entry ("tau", "I[1,1]", "h2"), or of any casadi.SX of the
        chain's symbols, in textbook notation.

        form: "auto" (default) expands each entry where that is at most ~2,000 characters,
        else prints the customized form (see ``customized``) with a warning giving the
        expansion's size; "expanded" always expands; "customized" never does. An SX is
        always expanded.
        """
        from .notation import customized
        from .notation.printing import latex, matrix_tex

        if isinstance(name, (ca.SX, ca.DM)):
            return latex(self, name)
        return customized.latex(self, name, form, lambda entry: latex(self, entry), matrix_tex)

    def customized(self, name="tau"):
        """A term or entry ("tau", "I", "gravity", "I[1,2]") in customized form: short
        assignments of named intermediates ending in the entries (.text, .latex,
        .operations beside .c_operations of the generated C); see docs/customized.md."""
        from .c.codegen import operations
        from .notation.customized import customized
        from .notation.entries import parse

        term, row, _ = parse(self, name)
        return customized(self, name, operations(self, term) if row is None else None)

    def compile(self, cache=None, native=None, flags=DEFAULT_FLAGS, compiler=None, formulation="recursive",
                frames=(), base=None):
        """The numeric methods (a ``serialdyn.Compiled``), backed by generated C compiled once
        and cached; see docs/compiled.md.

        cache: the cache directory (default $SERIALDYN_CACHE, else $XDG_CACHE_HOME/serialdyn
        or ~/.cache/serialdyn); a read-only one serves the libraries it holds.
        native: True adds -march=native, the host's own vector instructions (the host's CPU
        becomes part of the cache key); False builds code for any CPU of the architecture;
        None (default): -march=native when the compiler takes it and flags name no -march=.
        flags: the compiler's flags as a list of strings (-fPIC -shared are always added);
        under -ffast-math, -Ofast and the like the results stay within 1e-12 (docs/c-code.md).
        compiler: the C compiler as a command (default $CC, else cc, gcc or clang on PATH);
        without one, CasADi evaluates instead, with a warning.
        formulation: "recursive" (default) or "lagrange", as for sd.generate_c.
        frames: frames (of eom.frames) whose frame_pose, frame_jacobian and
        frame_jacobian_dot_dtheta are compiled too.
        base: base parameters (sd.regressor(eom).base) whose base_regressor is compiled too.
        """
        from .evaluation.compiled import compile_eom

        return compile_eom(self, cache=cache, native=native, flags=flags, compiler=compiler,
                           formulation=formulation, frames=frames, base=base)

    def _repr_latex_(self):
        from .notation.printing import repr_latex

        return repr_latex(self)

    def _repr_html_(self):
        from .notation.printing import repr_html

        return repr_html(self)


def _wrenches(wrenches):
    if wrenches is None:
        return {}
    if not isinstance(wrenches, dict):
        raise SerialdynError(f"wrenches: {describe(wrenches)} is not a dict; expected {{frame name: [n; f]}}")
    return wrenches


def _damping(damping):
    """λ of the damped Λ: a number from 0 to MAGNITUDE, so that λ² stays finite."""
    if isinstance(damping, bool) or not isinstance(damping, numbers.Real) or not 0 <= damping <= MAGNITUDE:
        raise SerialdynError(f"damping: {describe(damping)}; expected a number from 0 to {MAGNITUDE:g}")
    return float(damping)


def derive(chain):
    """The equations of motion of a Chain (terms are built lazily, on first use)."""
    return EquationsOfMotion(checked_chain(chain))
