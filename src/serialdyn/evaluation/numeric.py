"""Numeric evaluation of the derived terms: casadi.Functions and numpy in, numpy out."""

import casadi as ca
import numpy as np

from ..errors import SerialdynError, describe
from ..mechanics.terms import TERMS, checked, kind


class Evaluator:
    """numpy evaluation of one state or of N states at once, of the terms of one
    equations of motion (held, not inherited: the mechanics know nothing of numpy)."""

    def __init__(self, eom):
        self.eom = eom
        self._mapped = {}

    def evaluate(self, name, theta=None, dtheta=None, ddtheta=None, tau=None, params=None):
        """A term's value at one state (1-D arrays) or N states (arrays of shape (N, n))."""
        eom = self.eom
        given = {"theta": theta, "dtheta": dtheta, "ddtheta": ddtheta, "tau": tau}
        args, count = arguments(eom, [(key, given[key]) for key in TERMS[checked(name)]], params)
        f = eom.function(name) if count is None else self._map(name, count)
        return shape_output(f.call(args)[0], kind(name), eom.n, count)

    def _map(self, name, count):
        if (name, count) not in self._mapped:
            self._mapped[name, count] = self.eom.function(name).map(count)
        return self._mapped[name, count]


def arguments(eom, states, params):
    """(CasADi's arguments: each of ``states``, (field, value) pairs, as n x N or n, then
    params when the chain has symbols; N, or None for one state), checked."""
    args, count = [], None
    for key, value in states:
        array, batch = as_states(value, eom.n, key)
        if batch is not None:
            if count not in (None, batch):
                raise SerialdynError(f"{key}: {batch} states where the other inputs have {count}; expected {count}")
            count = batch
        args.append(array.T)
    if eom.param_names:
        args.append(as_params(params, eom.param_names))
    elif params is not None and len(np.atleast_1d(params)):
        raise SerialdynError(f"params: {describe(params)} given, but the chain has no symbolic parameters")
    return args, count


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
    """The parameter column, from an array in ``names`` order or a dict name -> value."""
    if params is None:
        raise SerialdynError(f"params: missing; the chain has symbols {list(names)}, expected their values")
    if isinstance(params, dict):
        unknown = sorted(set(params) - set(names))
        missing = [k for k in names if k not in params]
        if unknown or missing:
            raise SerialdynError(f"params: unknown names {unknown}, missing {missing}; expected exactly {list(names)}")
        params = [params[k] for k in names]
    try:
        array = np.asarray(params, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise SerialdynError(f"params: {describe(params)} is not numeric; expected {len(names)} floats") from None
    if array.shape[0] != len(names):
        raise SerialdynError(f"params: {array.shape[0]} values; expected {len(names)}, for {list(names)}")
    if not np.all(np.isfinite(array)):
        raise SerialdynError(f"params: {describe(params)} holds NaN or infinity; expected finite values")
    return array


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
