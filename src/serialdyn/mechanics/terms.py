"""The registry of derived terms: which exist, what each depends on, what shape it has.

Every surface (numeric evaluation, C, printing, the command line) asks this module, so a
term added here is known to all of them.
"""

import casadi as ca

from ..errors import SerialdynError, describe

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
    "tau_wrt_theta": ("theta", "dtheta", "ddtheta"),
    "tau_wrt_dtheta": ("theta", "dtheta"),
    "ddtheta_wrt_theta": ("theta", "dtheta", "tau"),
    "ddtheta_wrt_dtheta": ("theta", "dtheta"),
    "ddtheta_wrt_tau": ("theta",),
}
SCALARS = ("T", "V")
MATRICES = ("I", "Idot", "Iprime", "C", "tau_wrt_theta", "tau_wrt_dtheta", "ddtheta_wrt_theta",
            "ddtheta_wrt_dtheta", "ddtheta_wrt_tau")
# Functions of several terms at once, name -> the terms, its outputs in this order.
GROUPS = {
    "inverse_dynamics_derivatives": ("tau_wrt_theta", "tau_wrt_dtheta"),
    "forward_dynamics_derivatives": ("ddtheta_wrt_theta", "ddtheta_wrt_dtheta", "ddtheta_wrt_tau"),
}
_ORDER = ("theta", "dtheta", "ddtheta", "tau")
# Terms of one frame (eom.pose(frame), eom.jacobian(frame, reference), ...) and their inputs.
FRAME_TERMS = {
    "pose": ("theta",),
    "jacobian": ("theta",),
    "jacobian_dot_dtheta": ("theta", "dtheta"),
}
# Terms whose attribute on the equations of motion is not their name.
_ATTRIBUTE = {"forward_dynamics": "forward_dynamics_expr"}
# Inputs whose symbol on the equations of motion is not their name.
_SYMBOL = {"tau": "tau_in"}


def input_names(term, n_params):
    """The inputs of a term's casadi.Function: its TERMS entry, then params if any."""
    return inputs(term) + (("params",) if n_params else ())


def inputs(name):
    """What a term or a group depends on, in the contract's order (params aside)."""
    return tuple(x for x in _ORDER if any(x in TERMS[term] for term in outputs(name)))


def outputs(name):
    """The terms a function name computes: a group's, or the term itself."""
    if isinstance(name, str) and name in GROUPS:
        return GROUPS[name]
    return (checked(name),)


def frame_inputs(term, n_params):
    """The inputs of a frame term's casadi.Function."""
    if not isinstance(term, str) or term not in FRAME_TERMS:
        raise SerialdynError(f"kind: {describe(term)} is not a frame term; expected one of {sorted(FRAME_TERMS)}")
    return FRAME_TERMS[term] + (("params",) if n_params else ())


def kind(term):
    """"scalar", "vector" or "matrix": how a term's value is shaped."""
    return "scalar" if term in SCALARS else "matrix" if term in MATRICES else "vector"


def checked(term):
    """``term`` if the registry knows it, else an error listing those it knows (a list or
    a dict too, which a lookup in TERMS would meet with a TypeError)."""
    if not isinstance(term, str) or term not in TERMS:
        raise SerialdynError(f"name: {describe(term)} is not a term; expected one of {sorted(TERMS)} "
                             f"(or, for a function, of {sorted(GROUPS)})")
    return term


def expression(eom, term):
    """The SX of a term of ``eom`` by its registry name."""
    return getattr(eom, _ATTRIBUTE.get(checked(term), term))


def function(eom, name):
    """casadi.Function of one term, or of a group's terms (outputs named as the terms),
    inputs named theta, dtheta, ddtheta, tau, params."""
    names, terms = input_names(name, len(eom.param_names)), outputs(name)
    symbols = [getattr(eom, _SYMBOL.get(k, k)) for k in names]
    return ca.Function(name, symbols, [expression(eom, t) for t in terms], list(names), list(terms))


def smallest(eom, *expressions):
    """The expression of the fewest CasADi instructions, of those that compute one term. For C
    the two algorithms trade places: composite bodies win on coordinate-axis joints (real arms:
    35-45 % fewer), the Jacobian of h - ½γ on short chains with general axes (a random 4-joint
    chain: 861 against 1251); the C and the customized form take the same."""
    inputs = [eom.theta, eom.dtheta, eom.params]
    return min(expressions, key=lambda e: ca.Function("size", inputs, [e]).n_instructions())
