"""Evaluation at one state or N: CasADi's map, and its side-by-side results stacked as
least squares wants them."""

import numpy as np

from ..evaluation.numeric import arguments, mapped


class Stacked:
    """A casadi.Function of states, evaluated at one state or mapped over N."""

    def __init__(self, function):
        self.function, self._mapped = function, {}

    def __call__(self, args, count):
        if count is None:
            return np.array(self.function.call(args)[0])
        return np.array(mapped(self._mapped, count, self.function, count).call(args)[0])


def stacked(eom, evaluator, states, params, rows):
    """Evaluate at one or N states; a matrix of ``rows`` rows per state is stacked
    vertically, a row vector (rows None) becomes (p,) or (N, p)."""
    args, count = arguments(eom, zip(("theta", "dtheta", "ddtheta"), states), params)
    value = evaluator(args, count)
    width = value.shape[1] // (count or 1)
    if rows is None:
        return value.reshape(-1) if count is None else value.reshape(count, width)
    return value if count is None else stack_rows(value, rows, count)


def stack_rows(value, rows, count):
    """CasADi's map lays N results side by side, [Y_1 Y_2 ... Y_N]: stacked instead, (N·rows) x p."""
    return value.reshape(rows, count, -1).transpose(1, 0, 2).reshape(rows * count, -1)
