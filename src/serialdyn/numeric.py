"""Numeric evaluation of the derived terms: casadi.Functions and numpy in, numpy out."""

import casadi as ca
import numpy as np

from .errors import SerialdynError, describe
from .symbols import MAGNITUDE

# Each term's inputs, in the contract's order (params is appended when the chain has symbols).
TERMS = {
    "I": ("theta",),
    "Idot": ("theta", "dtheta"),
    "Iprime": ("theta", "dtheta"),
    "h": ("theta", "dtheta"),
    "gamma": ("theta", "dtheta"),
    "gravity": ("theta",),
    "C": ("theta", "dtheta"),
    "coriolis": ("theta", "dtheta"),
    "bias": ("theta", "dtheta"),
    "friction": ("dtheta",),
    "tau": ("theta", "dtheta", "ddtheta"),
    "T": ("theta", "dtheta"),
    "V": ("theta",),
    "forward_dynamics": ("theta", "dtheta", "tau"),
}
SCALARS = ("T", "V")
MATRICES = ("I", "Idot", "Iprime", "C")
_ATTRIBUTE = {"forward_dynamics": "forward_dynamics_expr"}
_SYMBOL = {"theta": "theta", "dtheta": "dtheta", "ddtheta": "ddtheta", "tau": "tau_in", "params": "params"}


def input_names(term, n_params):
    return TERMS[term] + (("params",) if n_params else ())


class Evaluator:
    """casadi.Function per term, and numpy evaluation of one state or of N states at once."""

    def function(self, name):
        """casadi.Function of one term, inputs named theta, dtheta, ddtheta, tau, params."""
        return self._function(name)

    def expression(self, name):
        """The SX of a term by its name in ``TERMS``."""
        self._check_term(name)
        return getattr(self, _ATTRIBUTE.get(name, name))

    def evaluate(self, name, theta=None, dtheta=None, ddtheta=None, tau=None, params=None):
        """A term's value at one state (1-D arrays) or N states (arrays of shape (N, n))."""
        given = {"theta": theta, "dtheta": dtheta, "ddtheta": ddtheta, "tau": tau}
        args, count = [], None
        for key in TERMS[self._check_term(name)]:
            states, batch = as_states(given[key], self.n, key)
            if batch is not None:
                if count not in (None, batch):
                    raise SerialdynError(f"{key}: {batch} states where the other inputs have {count}; expected {count}")
                count = batch
            args.append(states.T)
        if self.chain.params:
            args.append(as_params(params, self.param_names))
        elif params is not None and len(np.atleast_1d(params)):
            raise SerialdynError(f"params: {describe(params)} given, but the chain has no symbolic parameters")
        f = self._function(name) if count is None else self._mapped(name, count)
        return shape_output(f.call(args)[0], _kind(name), self.n, count)

    def inverse_dynamics(self, theta, dtheta, ddtheta, params=None):
        """τ = I θ̈ + h - ½ γ + ∂V/∂θ + friction."""
        return self.evaluate("tau", theta=theta, dtheta=dtheta, ddtheta=ddtheta, params=params)

    def mass_matrix(self, theta, params=None):
        """I(θ)."""
        return self.evaluate("I", theta=theta, params=params)

    def forward_dynamics(self, theta, dtheta, tau, params=None):
        """θ̈ = I⁻¹ (τ - h + ½ γ - ∂V/∂θ - friction)."""
        return self.evaluate("forward_dynamics", theta=theta, dtheta=dtheta, tau=tau, params=params)

    def _check_term(self, name):
        if name not in TERMS:
            raise SerialdynError(f"name: {describe(name)} is not a term; expected one of {sorted(TERMS)}")
        return name

    def _function(self, name):
        cache = self.__dict__.setdefault("_functions", {})
        if name not in cache:
            names = input_names(self._check_term(name), len(self.param_names))
            inputs = [getattr(self, _SYMBOL[k]) for k in names]
            cache[name] = ca.Function(name, inputs, [self.expression(name)], list(names), [name])
        return cache[name]

    def _mapped(self, name, count):
        cache = self.__dict__.setdefault("_mapped_functions", {})
        if (name, count) not in cache:
            cache[name, count] = self._function(name).map(count)
        return cache[name, count]


def as_states(value, n, field):
    """(array (N, n) or (n,), N or None for a single state), or a SerialdynError."""
    if value is None:
        raise SerialdynError(f"{field}: missing; expected an array of {n} values or of shape (N, {n})")
    try:
        array = np.asarray(value)
        if array.dtype.kind not in "fiub":
            raise TypeError
        array = array.astype(float, copy=False)
    except (TypeError, ValueError):
        raise SerialdynError(f"{field}: {describe(value)} is not numeric; expected an array of {n} floats") from None
    if array.ndim == 1 and array.shape[0] == n:
        batch = None
    elif array.ndim == 2 and array.shape[1] == n and array.shape[0] > 0:
        batch = array.shape[0]
    else:
        raise SerialdynError(f"{field}: shape {array.shape}; expected ({n},) or (N, {n})")
    if not np.isfinite(array).all():
        raise SerialdynError(f"{field}: {describe(value)} holds NaN or infinity; expected finite values")
    return array, batch


def as_params(params, names):
    """The parameter column, from an array in ``names`` order or a dict name -> value.

    Numbers only (a string such as "9.81" is refused, not read), one value per name: shape
    (p,), or a plain number when p = 1 (a (2, 5) array is refused, not flattened); each
    within ±MAGNITUDE, as a description's numbers.
    """
    if params is None:
        raise SerialdynError(f"params: missing; the chain has symbols {list(names)}, expected their values")
    given = params
    if isinstance(params, dict):
        unknown = sorted(set(params) - set(names))
        missing = [k for k in names if k not in params]
        if unknown or missing:
            raise SerialdynError(f"params: unknown names {unknown}, missing {missing}; expected exactly {list(names)}")
        params = [params[k] for k in names]
    try:
        array = np.asarray(params)
    except ValueError:
        array = np.asarray(params, dtype=object)
    if array.dtype.kind not in "fiu":
        raise SerialdynError(
            f"params: {describe(given)} is not numeric; expected {len(names)} numbers for {list(names)}"
        )
    if array.ndim == 0 and len(names) == 1:
        array = array.reshape(1)
    if array.ndim != 1:
        raise SerialdynError(f"params: shape {array.shape}; expected ({len(names)},), one value for each of {list(names)}")
    if array.shape[0] != len(names):
        raise SerialdynError(f"params: {array.shape[0]} values; expected {len(names)}, for {list(names)}")
    array = array.astype(float)
    if not np.all(np.isfinite(array)):
        raise SerialdynError(f"params: {describe(given)} holds NaN or infinity; expected finite values")
    for name, value in zip(names, array):
        if abs(value) > MAGNITUDE:
            raise SerialdynError(
                f"params: {name} = {value:g} is beyond ±{MAGNITUDE:g}; expected a number of magnitude at most {MAGNITUDE:g}"
            )
    return array


def _kind(name):
    return "scalar" if name in SCALARS else "matrix" if name in MATRICES else "vector"


def shape_output(value, kind, n, count):
    """CasADi's (rows, cols·N) result as numpy: a float, (n,) or (n, n), with a leading N."""
    array = np.array(ca.DM(value) if not isinstance(value, np.ndarray) else value)
    if count is None:
        return {"scalar": lambda: float(array.reshape(-1)[0]),
                "vector": lambda: array.reshape(n),
                "matrix": lambda: array.reshape(n, n)}[kind]()
    if kind == "scalar":
        return array.reshape(count)
    if kind == "vector":
        return array.reshape(n, count).T.copy()
    return array.reshape(n, count, n).transpose(1, 0, 2).copy()
