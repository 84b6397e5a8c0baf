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
first bodies of a sweep see sparse tangents) and to the rows of its output that a later step
reads (at the base only τ'_0 is), and takes the cheapest of its expression, its matrix form
k(0) + (∂k/∂T) T and the sum of its parts in each body's tangents in their cheaper forms. P
holds each value once: the constants among its primal quantities become literals, the
quantities no kernel reads are left out. The same n(n + 1) kernel calls as the straight-line
Jacobian's blocks, but the code is about one sweep per body and kind (see docs/derivatives.md,
"Choosing the formulation").

Paired (``paired_sweeps``): directions θ_j and θ̇_j enter the chain at the same body and call
kernels of the same kinds on the same bodies, and the motion, wrench and carry kernels are
one linear map of T in both, so two directions run at once in the two lanes of a vector of
two doubles. A paired kernel is its T-linear part, specialised to the union of the two
lanes' structurally nonzero tangents, plus a T-free part that may differ by lane (a seed,
∂X_j/∂θ_j (n, f)_j of the carry below body j), a pair of P: every entry of P is a pair, the
same value twice but for those. Two directions entering at different bodies pair too: the
later one's lane holds zero tangents until it enters, on which the map of the earlier one is
its own (a motion kernel gives zero motion tangents, a wrench kernel the carry). So the
directions whose τ' is structurally 0 (the Panda's θ_0, its axis along gravity) are left
out, and the others paired in the order they enter: the Panda's 13 in 7 sweeps, 4435
operations on pairs, against 6962 one at a time.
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
    to T[offset + r] for r in ``rows``."""

    values: ca.SX
    offset: int
    rows: tuple


@dataclass(frozen=True)
class Sweeps:
    """What the C needs: P = ``primal`` (an SX of θ, θ̇, θ̈ and params), the kernels, and per
    direction (θ_0 ... θ_{n-1}, then θ̇_0 ... θ̇_{n-1}; paired, the n pairs (θ_j, θ̇_j)) the
    kernels it calls in order and, per joint, whether τ' is structurally nonzero in some lane
    (its value then at T[BLOCK k + 15])."""

    P: ca.SX
    T: ca.SX
    primal: ca.SX
    kernels: tuple
    directions: tuple
    seconds: tuple = ()     # paired: the entries of P whose lane 1 differs, its values primal[P.numel():]
    columns: tuple = ()     # per direction the column of [∂τ/∂θ, ∂τ/∂θ̇] of each lane (None: no direction)


def tangent_sweeps(chain, theta, dtheta, ddtheta):
    """The sweeps of ∂τ/∂θ and ∂τ/∂θ̇ of ``chain``, friction apart (its ∂/∂θ̇ is diag(b))."""
    n = chain.n
    return planned(chain, theta, dtheta, ddtheta, [(d,) for d in range(2 * n)])


def paired_sweeps(chain, theta, dtheta, ddtheta, skip=()):
    """The sweeps two directions at a time, in the two lanes of a vector (see the module
    docstring), their kernels' P and T pairs: the directions (columns: θ_j is j, θ̇_j is n + j)
    but those of ``skip`` (whose τ' is structurally 0), in the order of the body they enter
    (θ_j before θ̇_j), paired in turn, so that the two of a pair enter at the same body or at
    neighbours; the last alone if they are odd in number."""
    n = chain.n
    order = sorted((d for d in range(2 * n) if d not in skip), key=lambda d: (d % n, d >= n))
    order += [None] * (len(order) % 2)
    return planned(chain, theta, dtheta, ddtheta, list(zip(order[0::2], order[1::2])))


def planned(chain, theta, dtheta, ddtheta, lanes):
    """Sweeps of ``lanes``: per sweep the column (direction) of each lane, None for none."""
    n = chain.n
    P0, T = ca.SX.sym("P", PRIMAL * n), ca.SX.sym("T", BLOCK * n)
    primal = primal_pass(chain, theta, dtheta, ddtheta)
    kernels, hoist, chosen = known(body_kernels(chain, theta, dtheta, ddtheta, P0, T), P0, primal), Hoist(P0, T), {}
    directions = [direction(chain, kernels, sweep(n, columns), hoist, chosen) for columns in lanes]
    used = list(dict.fromkeys(kernel for calls, _ in directions for kernel in calls))
    symbols, values, pairs, merged, into = distinct(P0, primal, *hoist.hoisted())
    kernels = tuple(Kernel(ca.substitute(kernel.values, merged, into), kernel.offset, kernel.rows) for kernel in used)
    # the primal quantities that no kernel reads (their coefficients are read instead) stay out of P
    read = [i for i, d in enumerate(ca.which_depends(ca.vertcat(*(k.values for k in kernels)), P0, 1, False)) if d]
    return Sweeps(ca.vertcat(P0[read], symbols), T, ca.vertcat(values[read], values[P0.numel():]), kernels,
                  tuple((tuple(used.index(c) for c in calls), taus) for calls, taus in directions),
                  tuple(len(read) + k for k in pairs), tuple(lanes))


def distinct(P0, primal, symbols, firsts, seconds):
    """(the hoisted symbols kept, the values of P (``primal``, then the kept entries' in lane
    0, then in lane 1 of those whose lanes differ, in terms of θ, θ̇, θ̈ and params), the
    indices among the kept of those, the symbols of the others, what replaces them): an entry
    whose lanes hold the values of an entry of P0 or of an earlier one is merged into it (the
    specialisations of one kernel each hoist its coefficients, through nodes of their own: the
    Panda's 419 entries hold 283 values), one whose lanes hold one constant becomes it."""
    m, h = P0.numel(), symbols.numel()
    if not h:
        return symbols, primal, [], ca.SX(0, 1), ca.SX(0, 1)
    values = ca.cse(ca.vertcat(primal, ca.substitute(ca.vertcat(*firsts, *seconds), P0, primal)))
    first, second = (lambda k: values[m + k]), (lambda k: values[m + h + k])
    seen, kept, merged, into = {}, [], [], []
    for i in range(m):
        seen.setdefault((values[i].element_hash(),) * 2, P0[i])
    for k in range(h):
        a, b = first(k), second(k)
        key = (a.element_hash(), b.element_hash())
        if a.is_constant() and b.is_constant() and float(a) == float(b):
            merged.append(symbols[k]), into.append(a)
        elif key in seen:
            merged.append(symbols[k]), into.append(seen[key])
        else:
            seen[key] = symbols[k]
            kept.append(k)
    pairs = [j for j, k in enumerate(kept) if not ca.is_equal(first(k), second(k))]
    return (ca.vertcat(*(symbols[k] for k in kept)), ca.vertcat(values[:m], *(first(k) for k in kept),
                                                               *(second(kept[j]) for j in pairs)),
            pairs, ca.vertcat(*merged), ca.vertcat(*into))


def known(kernels, P, primal):
    """``kernels`` with the entries of P that are structurally constant (the base's ω_x, ω_y,
    its -g, ...) as those constants, so that they leave out their products by them."""
    constant = [i for i in range(P.numel()) if primal[i].is_constant()]
    if not constant:
        return kernels
    symbols, values = ca.vertcat(*(P[i] for i in constant)), ca.vertcat(*(primal[i] for i in constant))
    return {key: (ca.substitute(values_, symbols, values), offset) for key, (values_, offset) in kernels.items()}


def direction(chain, kernels, steps, hoist, chosen):
    """(the kernels one sweep calls, whether each τ'_k is structurally nonzero in some lane):
    each step (body k, the kind of each lane) specialised to the entries of T the sweep has
    made nonzero so far in any lane, and to the rows of its output that a later step or τ'
    reads (at the base only τ'_0 is: the wrench there is not carried further), ``chosen``
    holding the specialisations made, shared by all sweeps."""
    T, nonzero, made = hoist.T, set(), []
    for k, kinds in steps:
        motion = kinds[0] in MOTION_KINDS
        common, own = lane_parts(kernels, kinds, k)
        offset = BLOCK * k + (0 if motion else MOTION)
        reads = [i for i, d in enumerate(ca.which_depends(common, T, 1, False)) if d]
        zero = [i for i in reads if i not in nonzero]
        made.append((kinds, k, tuple(i for i in reads if i in nonzero), common, own, zero, motion, offset))
        written = structural(common, own, T, zero, motion)[0]
        nonzero -= set(range(offset, offset + (MOTION if motion else BLOCK - MOTION)))
        nonzero |= {offset + r for r in written}
    taus = tuple(BLOCK * k + TAU in nonzero for k in range(chain.n))
    live, calls = {BLOCK * k + TAU for k in range(chain.n)}, []
    for kinds, k, key, common, own, zero, motion, offset in reversed(made):
        block = set(range(offset, offset + (MOTION if motion else BLOCK - MOTION)))
        rows = tuple(sorted(i - offset for i in live & block))
        if (kinds, k, key, rows) not in chosen:
            chosen[kinds, k, key, rows] = specialised(common, own, T, zero, hoist, chain.joints[k], motion, offset,
                                                      rows)
        kernel = chosen[kinds, k, key, rows]
        live -= block
        if kernel is not None:
            live |= {i for i, d in enumerate(ca.which_depends(kernel.values, T, 1, False)) if d}
            calls.append(kernel)
    return tuple(reversed(calls)), taus


def lane_parts(kernels, kinds, k):
    """(the part of body k's kernels ``kinds`` (one per lane) that is linear in T, the same in
    every lane; per lane the rest, free of T). One lane keeps its kernel whole. In two, the
    map of T is the motion kernel on the way out (none at the base), the wrench kernel on the
    way back where a lane is there, else the carry; a seed is all T-free, a carry_seed the
    carry plus ∂X/∂θ (n, f), and a lane that the sweep has not reached ("idle", or "carry"
    beside a "wrench") holds zero tangents of the body, on which the common map is its own."""
    if len(kinds) == 1 or len(set(kinds)) == 1:
        values = kernels[kinds[0], k][0]
        return values, [ca.SX.zeros(values.shape)] * len(kinds)
    if kinds[0] in MOTION_KINDS:
        common = kernels["motion", k][0] if k else ca.SX.zeros(MOTION)
        return common, [kernels[kind, k][0] if kind.startswith("seed") else ca.SX.zeros(MOTION) for kind in kinds]
    common = kernels["wrench" if "wrench" in kinds else "carry", k][0]
    return common, [kernels["moved_joint", k][0] if kind == "carry_seed" else ca.SX.zeros(common.shape)
                    for kind in kinds]


MOTION_KINDS = ("seed_theta", "seed_dtheta", "motion", "idle")


def sweep(n, columns):
    """The steps of the sweep of the directions ``columns`` (θ_j is j, θ̇_j is n + j, None no
    direction), one per lane: (body, the kind of each lane), out to the tip from the first
    body a lane enters, back to it, then down to the base."""
    enters = [n if c is None else c % n for c in columns]
    first = min(enters)

    def out(k):
        return tuple("idle" if k < j else "motion" if k > j else "seed_theta" if c < n else "seed_dtheta"
                     for c, j in zip(columns, enters))

    def back(k):
        return tuple("wrench" if k >= j else "carry_seed" if k == j - 1 and c is not None and c < n else "carry"
                     for c, j in zip(columns, enters))
    return [(k, out(k)) for k in range(first, n)] + [(k, back(k)) for k in reversed(range(n))]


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
            out["moved_joint", k] = (moved_joint, BLOCK * k + MOTION)
        else:
            out["wrench", k] = (wrench, BLOCK * k + MOTION)
    return out


def structural(common, own, T, zero, motion):
    """(the rows of a kernel that are structurally nonzero in some lane, ``common`` with the T
    entries ``zero`` set to 0, ``own``), both dense: a wrench kernel's (not ``motion``) row 6 is
    τ' (see ``specialised``)."""
    if zero:
        common = ca.substitute(common, ca.vertcat(*(T[i] for i in zero)), ca.SX.zeros(len(zero)))
    common, own = ca.densify(common), [ca.densify(x) for x in own]
    written = [r for r in range(common.numel()) if not (common[r].is_zero() and all(x[r].is_zero() for x in own))]
    return written + ([6] if written and not motion else []), common, own


def specialised(common, own, T, zero, hoist, joint, motion, offset, live):
    """The Kernel of rows ``live`` of ``common`` (the lanes' T-linear part) with the T entries
    ``zero`` set to 0, in its cheaper form, its state-only parts hoisted, plus each lane's
    T-free part ``own`` (a pair of P where the lanes differ), or None when none is nonzero; a
    wrench kernel (not ``motion``) also gets τ' = a · n' (or a · f') as its row 6. It writes
    the rows both structurally nonzero and live: no later step reads the others."""
    written, common, own = structural(common, own, T, zero, motion)
    rows = [r for r in written if r in live]
    if not rows:
        return None
    axis = range(0, 3) if joint.kind == "revolute" else range(3, 6)
    tau = not motion and 6 in rows
    needed = sorted({r for r in rows if motion or r != 6} | (set(axis) if tau else set()))
    form = dict(zip(needed, ca.vertsplit(hoist.cheaper(common[needed]))))
    if not motion:   # τ' from the rows chosen (for an axis along z, the row itself)
        form[6] = ca.dot(joint.axis, ca.vertcat(*(form[r] for r in axis)))
        own = [ca.vertcat(x, ca.dot(joint.axis, x[axis[0]:axis[-1] + 1])) for x in own]
    return Kernel(hoist(ca.vertcat(*(form[r] for r in rows))) + ca.vertcat(*(hoist.pair(*(x[r] for x in own))
                                                                             for r in rows)), offset, tuple(rows))


class Hoist:
    """Moves what kernels compute from the state alone into the primal pass: each maximal
    subexpression free of T that a T-dependent operation reads (and each symbol other than
    P's) becomes a new entry of P.

    SX nodes are matched by element_hash, their address: ``alive`` holds every node seen, so
    that no address is reused while the table refers to it.
    """

    def __init__(self, P, T, kept=None, tangent=None):
        self.kept = {P[i].element_hash() for i in range(P.numel())} if kept is None else kept
        self.tangent = {T[i].element_hash() for i in range(T.numel())} if tangent is None else tangent
        self.P, self.T, self.entries, self.memo, self.varying, self.alive = P, T, {}, {}, {}, []

    def __call__(self, expression):
        out = []
        for r in range(expression.numel()):
            value, varies = self.rebuilt(expression[r])
            out.append(value if varies else self.entry(value))
        return ca.vertcat(*out)

    def hoisted(self):
        """(the new symbols of P, their values in terms of θ, θ̇, θ̈, params and P's first part
        in lane 0, and in lane 1: the same SX but for pairs)."""
        entries = list(self.entries.values())
        return (ca.vertcat(*(symbol for symbol, _, _ in entries)), [value for _, value, _ in entries],
                [second for _, _, second in entries])

    def pair(self, *values):
        """The entry of P holding ``values``, one per lane (T-free): 0 where all are, the
        value itself where all are the same constant or entry of P."""
        first = values[0]
        if all(x.is_zero() for x in values):
            return ca.SX(0)
        if all(ca.is_equal(x, first, 1) for x in values[1:]):
            return self.entry(first)
        key = tuple(x.element_hash() for x in values)
        if key not in self.entries:
            self.alive.extend(values)
            self.entries[key] = (ca.SX.sym(f"H_{len(self.entries)}"), first, values[1])
        return self.entries[key][0]

    def cheaper(self, values):
        """``values``, its matrix form values(T = 0) + (∂values/∂T) T, or, where it is linear in
        the tangents of several bodies, the sum of its parts in each body's block of T each in
        its cheaper form (a wrench kernel's body wrench as a matrix, the carry of the child's
        wrench as a rotation: the xArm7's wrench kernels 718 operations whole, 684 in parts),
        whichever takes fewest operations per call once hoisted (``cost``)."""
        T = self.T
        free = ca.substitute(values, T, ca.SX.zeros(T.shape))
        matrix = lambda x: ca.substitute(x, T, ca.SX.zeros(T.shape)) + ca.mtimes(ca.jacobian(x, T), T)
        forms = [values, matrix(values)]
        reads = [i for i, d in enumerate(ca.which_depends(values, T, 1, False)) if d]
        blocks = sorted({i // BLOCK for i in reads})
        if len(blocks) > 1 and ca.densify(free).is_zero():
            others = [[i for i in reads if i // BLOCK != b] for b in blocks]
            parts = [ca.substitute(values, T[zero], ca.SX.zeros(len(zero))) for zero in others]
            forms.append(sum((min((part, matrix(part)), key=self.cost) for part in parts), ca.SX.zeros(values.shape)))
        return min(forms, key=self.cost)

    def cost(self, values):
        """Operations per call of ``values`` once hoisted: its distinct operations that depend on T."""
        seen, stack, count = set(), [values[r] for r in range(values.numel())], 0
        while stack:
            node = stack.pop()
            key = node.element_hash()
            if key in seen or node.is_symbolic() or node.is_constant() or not self.varies(node):
                continue
            seen.add(key)
            count += 1
            stack.extend(node.dep(i) for i in range(node.n_dep()))
        return count

    def varies(self, node):
        """Whether ``node`` depends on T."""
        key = node.element_hash()
        if key not in self.varying:
            self.varying[key] = (key in self.tangent if node.is_symbolic() else
                                 any(self.varies(node.dep(i)) for i in range(node.n_dep())))
            self.alive.append(node)
        return self.varying[key]

    def entry(self, value):
        if value.is_constant() or (value.is_symbolic() and value.element_hash() in self.kept):
            return value
        key = value.element_hash()
        if key not in self.entries:
            self.entries[key] = (ca.SX.sym(f"H_{len(self.entries)}"), value, value)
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
