"""Numeric evaluation of the derived terms: casadi.Functions and numpy in, numpy out."""

import casadi as ca
import numpy as np

from ..descriptions.symbols import MAGNITUDE
from ..errors import SerialdynError, describe
from ..mechanics.terms import GROUPS, kind, outputs


# The terms solved with the Cholesky factor of I, which CasADi leaves NaN at a pivot <= 0.
FACTORED = ("forward_dynamics", "ddtheta_wrt_theta", "ddtheta_wrt_dtheta", "ddtheta_wrt_tau")
# Mapped Functions kept per cache, one per function and number of states, the oldest dropped
# first: a process evaluating ever new batch sizes kept one each (27 MB for 1000 sizes of the
# planar 3R's).
MAPPED_KEPT = 16


class Evaluator:
    """numpy evaluation of one state or of N states at once, of the terms of one
    equations of motion (held, not inherited: the mechanics know nothing of numpy)."""

    def __init__(self, eom):
        self.eom = eom
        self._mapped = {}

    def evaluate(self, name, theta=None, dtheta=None, ddtheta=None, tau=None, params=None):
        """A term's value at one state (1-D arrays) or N states (arrays of shape (N, n));
        for a group of terms (terms.GROUPS), the tuple of their values."""
        kinds = tuple(kind(t) for t in outputs(name))
        values = self.call(self.eom.function(name), kinds, theta=theta, dtheta=dtheta, ddtheta=ddtheta, tau=tau,
                           params=params)
        if any(term in FACTORED for term in outputs(name)) and not all(np.all(np.isfinite(v)) for v in values):
            single = {"vector": 1, "matrix": 2}[kinds[0]]
            raise not_positive_definite(theta, len(values[0]) if np.ndim(values[0]) > single else 0)
        return values if name in GROUPS else values[0]

    def call(self, function, kinds, params=None, **given):
        """``function`` (inputs named theta, dtheta, ddtheta, tau, params) at one state or N
        states: its outputs, each shaped as ``kinds`` says ("scalar", "vector" or "matrix"),
        with a leading N for N states."""
        args, count = arguments(self.eom, [(key, given.get(key)) for key in function.name_in() if key != "params"],
                                params)
        f = function if count is None else self._map(function, count)
        return tuple(shape_output(value, shape, function.size_out(k), count)
                     for k, (value, shape) in enumerate(zip(f.call(args), kinds)))

    def _map(self, function, count):
        return mapped(self._mapped, (function.name(), function.size_out(0), count), function, count)


def mapped(cache, key, function, count):
    """``function.map(count)``, kept in ``cache`` (a dict) under ``key``, with at most
    MAPPED_KEPT entries."""
    if key not in cache:
        if len(cache) >= MAPPED_KEPT:
            del cache[next(iter(cache))]
        cache[key] = function.map(count)
    return cache[key]


def not_positive_definite(theta, count):
    """The error of a forward dynamics at ``theta`` (or one of ``count`` states) where the
    Cholesky factorization of I meets a pivot <= 0, or θ̈ is not finite: I so near singular
    (masses of 1e-300) that its inverse overflows."""
    at = f"one of the {count} states" if count else f"theta={describe(np.asarray(theta).tolist())}"
    return SerialdynError(f"forward_dynamics: I(theta) is not positive definite at {at} (or so near singular that "
                          "theta'' is not finite); expected a chain (and params) in which every joint moves some mass "
                          "or rotational inertia (a massless tip body moves none)")


def arguments(eom, states, params):
    """(CasADi's arguments: each of ``states``, (field, value) pairs, as n x N or n, then
    params when the chain has symbols; N, or None for one state), checked."""
    states = [(key, as_states(value, eom.n, key)) for key, value in states]
    count = common_count((key, batch) for key, (_, batch) in states)
    args = [array.T for _, (array, _) in states]
    if eom.param_names:
        args.append(as_params(params, eom.param_names))
    elif params is not None and len(np.atleast_1d(params)):
        raise SerialdynError(f"params: {describe(params)} given, but the chain has no symbolic parameters")
    return args, count


def common_count(batches):
    """The N of the (field, N or None) pairs that have one, or None; a SerialdynError naming
    the first field whose N differs from those before it."""
    count = None
    for key, batch in batches:
        if batch is not None and count not in (None, batch):
            raise SerialdynError(f"{key}: {batch} states where the other inputs have {count}; expected {count}")
        count = batch if batch is not None else count
    return count


def as_states(value, n, field):
    """(array (N, n) or (n,), N or None for a single state), or a SerialdynError."""
    if value is None:
        raise SerialdynError(f"{field}: missing; expected an array of {n} values or of shape (N, {n})")
    try:
        array = np.asarray(value)
        if array.dtype.kind not in "fiu":     # booleans are not angles or rates
            raise TypeError
        array = array.astype(float, copy=False)
    except (TypeError, ValueError):
        raise SerialdynError(f"{field}: {describe(value)} is not numeric; expected an array of {n} floats") from None
    if array.ndim == 1 and array.shape[0] == n:
        batch = None
    elif array.ndim == 2 and array.shape[1] == n and array.shape[0] > 0:
        batch = array.shape[0]
    else:
        raise SerialdynError(f"{field}: shape {array.shape}; expected ({n},) or (N, {n}) with N >= 1")
    if not np.isfinite(array).all():
        raise SerialdynError(f"{field}: {describe(value)} holds NaN or infinity; expected finite values")
    if array.size and np.abs(array).max() > MAGNITUDE:
        raise SerialdynError(f"{field}: {describe(value)} holds a value beyond ±{MAGNITUDE:g}; expected values of "
                             f"magnitude at most {MAGNITUDE:g}, as a description's numbers")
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


def shape_output(value, kind, size, count):
    """CasADi's (rows, cols·N) result as numpy: a float, (rows,) or (rows, cols) as ``kind``
    says, with a leading N for N states."""
    rows, cols = size
    array = np.array(ca.DM(value) if not isinstance(value, np.ndarray) else value)
    if count is None:
        return {"scalar": lambda: float(array.reshape(-1)[0]),
                "vector": lambda: array.reshape(rows),
                "matrix": lambda: array.reshape(rows, cols)}[kind]()
    if kind == "scalar":
        return array.reshape(count)
    if kind == "vector":
        return array.reshape(rows, count).T.copy()
    return array.reshape(rows, count, cols).transpose(1, 0, 2).copy()
