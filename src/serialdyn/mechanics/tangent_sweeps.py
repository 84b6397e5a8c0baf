"""∂τ/∂θ and ∂τ/∂θ̇ by tangent sweeps of the Newton–Euler recursion, body by body.

Forward mode differentiates τ along one direction x_j = θ_j or θ̇_j at a time. The bodies
before joint j do not move with x_j, so the sweep of direction j enters the chain at body j
(' the tangent along x_j, all vectors of body k in frame k, X_k the wrench carry of crba.carry):

    (ω, ω̇, v̇)'_j = ∂(ω, ω̇, v̇)_j/∂x_j                                      seed
    (ω, ω̇, v̇)'_k = ∂(ω, ω̇, v̇)_k/∂(ω, ω̇, v̇)_{k-1} · (ω, ω̇, v̇)'_{k-1}       k > j, to the tip
    (n, f)'_k = ∂(n, f)_k^body/∂(ω, ω̇, v̇)_k · (ω, ω̇, v̇)'_k + X_{k+1} (n, f)'_{k+1}   k ≥ j, back
    (n, f)'_{j-1} = X_j (n, f)'_j + ∂X_j/∂θ_j (n, f)_j   (the last term for x_j = θ_j only)
    (n, f)'_k = X_{k+1} (n, f)'_{k+1}                                          k < j - 1
    τ'_k = a_kᵀ n'_k (revolute) or a_kᵀ f'_k (prismatic)

Each line is a kernel: a small SX function of one body of what one pass computed (the
primal quantities P: ω, ω̇, v̇, n, f of every body) and of the tangents T. Whatever a
kernel computes from P alone (its coefficients: products of sines, cosines and inertias, the
rotation's entries) is moved into the pass that computes P, once per state; each kernel is
specialised to the entries of T that are structurally nonzero where it is called (the
first bodies of a sweep see sparse tangents), and takes the cheaper of its expression and
its matrix form k(0) + (∂k/∂T) T. The same n(n + 1) kernel calls as the straight-line
Jacobian's blocks, but the code is about one sweep per body and kind (see docs/derivatives.md,
"Choosing the formulation").
"""

from dataclasses import dataclass

import casadi as ca

from .crba import carry
from .kinematics import joint_placement
from .newton_euler import Motion, body_wrench, joint_wrenches, motion_step, motions

MOTION = 9      # (ω, ω̇, v̇) of a body, first in its block of T
BLOCK = 16      # a body's block of T: its motion tangent, (n, f)' (6) and τ' (1)
TAU = 15        # where τ' is in the block
PRIMAL = 15     # a body's block of P: ω, ω̇, v̇, n, f


@dataclass(frozen=True, eq=False)   # told apart by identity: one per specialisation
class Kernel:
    """One specialised kernel: its values (an SX of ``Sweeps.P`` and ``Sweeps.T``), written
    to T from ``offset`` on."""

    values: ca.SX
    offset: int


@dataclass(frozen=True)
class Sweeps:
    """What the C needs: P = ``primal`` (an SX of θ, θ̇, θ̈ and params), the kernels, and per
    direction (θ_0 ... θ_{n-1}, then θ̇_0 ... θ̇_{n-1}) the kernels it calls in order and,
    per joint, whether τ' is structurally nonzero (its value then at T[BLOCK k + 15])."""

    P: ca.SX
    T: ca.SX
    primal: ca.SX
    kernels: tuple
    directions: tuple


def tangent_sweeps(chain, theta, dtheta, ddtheta):
    """The sweeps of ∂τ/∂θ and ∂τ/∂θ̇ of ``chain``, friction apart (its ∂/∂θ̇ is diag(b))."""
    n = chain.n
    P0, T = ca.SX.sym("P", PRIMAL * n), ca.SX.sym("T", BLOCK * n)
    kernels, hoist, chosen = body_kernels(chain, theta, dtheta, ddtheta, P0, T), Hoist(P0, T), {}
    directions = [direction(chain, kernels, sweep(n, j % n, j < n), hoist, chosen) for j in range(2 * n)]
    primal = primal_pass(chain, theta, dtheta, ddtheta)
    symbols, values = hoist.hoisted()
    used = list(dict.fromkeys(kernel for calls, _ in directions for kernel in calls))
    return Sweeps(ca.vertcat(P0, symbols), T, ca.cse(ca.vertcat(primal, ca.substitute(values, P0, primal))),
                  tuple(used), tuple((tuple(used.index(c) for c in calls), taus) for calls, taus in directions))


def direction(chain, kernels, steps, hoist, chosen):
    """(the kernels one direction calls, whether each τ'_k is structurally nonzero): each step
    specialised to the entries of T the direction has made nonzero so far (``chosen`` holds
    the specialisations made, shared by all directions)."""
    T, nonzero, calls = hoist.T, set(), []
    for kind, k in steps:
        values, offset = kernels[kind, k]
        reads = [i for i, d in enumerate(ca.which_depends(values, T, 1, False)) if d]
        key = (kind, k, tuple(i for i in reads if i in nonzero))
        if key not in chosen:
            chosen[key] = specialised(values, T, [i for i in reads if i not in nonzero], hoist, chain.joints[k],
                                      kind, offset)
        written, kernel = chosen[key]
        nonzero -= set(range(offset, offset + (MOTION if kind in MOTION_KINDS else BLOCK - MOTION)))
        nonzero |= {offset + r for r in written}
        if kernel is not None:
            calls.append(kernel)
    return tuple(calls), tuple(BLOCK * k + TAU in nonzero for k in range(chain.n))


MOTION_KINDS = ("seed_theta", "seed_dtheta", "motion")


def sweep(n, j, wrt_theta):
    """The kernels direction θ_j (``wrt_theta``) or θ̇_j calls, in order: (kind, body)."""
    steps = [("seed_theta" if wrt_theta else "seed_dtheta", j)] + [("motion", k) for k in range(j + 1, n)]
    steps += [("wrench", k) for k in reversed(range(j, n))]
    if j > 0:
        steps += [("carry_seed" if wrt_theta else "carry", j - 1)] + [("carry", k) for k in reversed(range(j - 1))]
    return steps


def primal_pass(chain, theta, dtheta, ddtheta):
    """P: per body ω, ω̇, v̇ (gravity's -g included) and the joint wrench (n, f)."""
    moving = motions(chain, theta, dtheta, ddtheta, -chain.gravity)
    wrenches = joint_wrenches(chain, moving)
    return ca.vertcat(*(ca.vertcat(m.omega, m.domega, m.accel, *w) for m, w in zip(moving, wrenches)))


def body_kernels(chain, theta, dtheta, ddtheta, P, T):
    """{(kind, body): (values, offset in T)} of every kernel, dense (see the module docstring)."""
    n, out = chain.n, {}
    primal = lambda k, a, b: P[PRIMAL * k + a: PRIMAL * k + b]
    tangent = lambda k, a, b: T[BLOCK * k + a: BLOCK * k + b]
    for k, joint in enumerate(chain.joints):
        parent = primal(k - 1, 0, MOTION) if k else ca.vertcat(ca.SX.zeros(6), -chain.gravity)
        step = motion_step(joint, theta[k], dtheta[k], ddtheta[k], parent[0:3], parent[3:6], parent[6:9])
        moved = ca.vertcat(step.omega, step.domega, step.accel)
        out["seed_theta", k] = (ca.jtimes(moved, theta[k], ca.SX(1)), BLOCK * k)
        out["seed_dtheta", k] = (ca.jtimes(moved, dtheta[k], ca.SX(1)), BLOCK * k)
        if k:
            out["motion", k] = (ca.jtimes(moved, parent, tangent(k - 1, 0, MOTION)), BLOCK * k)
        own = primal(k, 0, MOTION)
        body = ca.vertcat(*body_wrench(chain.bodies[k], Motion(None, None, own[0:3], own[3:6], own[6:9])))
        wrench = ca.jtimes(body, own, tangent(k, 0, MOTION))
        if k + 1 < n:
            rotation, translation = joint_placement(chain.joints[k + 1], theta[k + 1])
            carried = ca.vertcat(*carry(rotation, translation, tangent(k + 1, 9, 12), tangent(k + 1, 12, 15)))
            moved_joint = ca.jtimes(ca.vertcat(*carry(rotation, translation, primal(k + 1, 9, 12),
                                                      primal(k + 1, 12, 15))), theta[k + 1], ca.SX(1))
            out["wrench", k] = (wrench + carried, BLOCK * k + MOTION)
            out["carry", k] = (carried, BLOCK * k + MOTION)
            out["carry_seed", k] = (carried + moved_joint, BLOCK * k + MOTION)
        else:
            out["wrench", k] = (wrench, BLOCK * k + MOTION)
    return out


def specialised(values, T, zero, hoist, joint, kind, offset):
    """(the rows of the kernel that are structurally nonzero, Kernel or None when all are
    zero): ``values`` with the T entries ``zero`` set to 0, in its cheaper form, its state-only
    parts hoisted; a wrench kernel also gets τ' = a · n' (or a · f') as its last row."""
    if zero:
        values = ca.substitute(values, ca.vertcat(*(T[i] for i in zero)), ca.SX.zeros(len(zero)))
    values = ca.densify(values)
    written = [r for r in range(values.numel()) if not values[r].is_zero()]
    if not written:
        return written, None
    form = hoist.cheaper(values)
    if kind not in MOTION_KINDS:
        form = ca.vertcat(form, ca.dot(joint.axis, form[0:3] if joint.kind == "revolute" else form[3:6]))
        written.append(6)
    return written, Kernel(hoist(form), offset)


class Hoist:
    """Moves what kernels compute from the state alone into the primal pass: each maximal
    subexpression free of T that a T-dependent operation reads (and each symbol other than
    P's) becomes a new entry of P.

    SX nodes are matched by element_hash, their address: ``alive`` holds every node seen, so
    that no address is reused while the table refers to it.
    """

    def __init__(self, P, T):
        self.kept = {P[i].element_hash() for i in range(P.numel())}
        self.tangent = {T[i].element_hash() for i in range(T.numel())}
        self.P, self.T, self.entries, self.memo, self.alive = P, T, {}, {}, []

    def __call__(self, expression):
        out = []
        for r in range(expression.numel()):
            value, varies = self.rebuilt(expression[r])
            out.append(value if varies else self.entry(value))
        return ca.vertcat(*out)

    def hoisted(self):
        """(the new symbols of P, their values in terms of θ, θ̇, θ̈, params and P's first part)."""
        symbols = [symbol for symbol, _ in self.entries.values()]
        return ca.vertcat(*symbols), ca.vertcat(*(value for _, value in self.entries.values()))

    def cheaper(self, values):
        """``values`` or its matrix form values(T = 0) + (∂values/∂T) T, whichever takes fewer
        operations per call once hoisted (a trial hoist, thrown away)."""
        T = self.T
        matrix = ca.substitute(values, T, ca.SX.zeros(T.shape)) + ca.mtimes(ca.jacobian(values, T), T)
        return min((values, matrix), key=self.cost)

    def cost(self, values):
        """Operations per call of ``values`` once hoisted."""
        hoisted = Hoist(self.P, self.T)(values)
        function = ca.Function("f", ca.symvar(hoisted), [hoisted])
        return sum(1 for k in range(function.n_instructions())
                   if function.instruction_id(k) not in (ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST))

    def entry(self, value):
        if value.is_constant() or (value.is_symbolic() and value.element_hash() in self.kept):
            return value
        key = value.element_hash()
        if key not in self.entries:
            self.entries[key] = (ca.SX.sym(f"H_{len(self.entries)}"), value)
        return self.entries[key][0]

    def rebuilt(self, node):
        """(node with its T-free operands hoisted, whether it depends on T)."""
        key = node.element_hash()
        if key not in self.memo:
            if node.is_symbolic() or node.is_constant():
                result = (node, key in self.tangent)
            else:
                operands = [self.rebuilt(node.dep(i)) for i in range(node.n_dep())]
                if any(varies for _, varies in operands):
                    args = [value if varies else self.entry(value) for value, varies in operands]
                    result = (ca.SX.unary(node.op(), *args) if len(args) == 1 else ca.SX.binary(node.op(), *args), True)
                else:
                    result = (node, False)
            self.memo[key] = result
            self.alive.append(node)
        return self.memo[key]
