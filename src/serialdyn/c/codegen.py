"""Standalone C for controllers: NAME.h and NAME.c from an EquationsOfMotion.

Each function is C99 emitted from the instruction list of a CasADi SX Function by
c_statements.py: one statement per operation, the sine and cosine of each joint computed once
and named after the joint (``c_panda_joint2``), each parameter named after itself (``p_m1``),
long functions cut into static parts. Nothing is allocated, nothing global written; exported
symbols start with NAME, the rest is static.

Formulations: "recursive" (the default) takes each term from the cheapest verified algorithm
(Newton–Euler for τ and h - ½γ, composite rigid bodies for I, ∂V/∂θ and C); "lagrange" from
the Euler–Lagrange expressions of the core (eom.tau, eom.I, ...). Both solve the forward
dynamics I θ̈ = τ - (τ at θ̈ = 0) by a Cholesky factorization written as C loops. In the
recursive one, [∂τ/∂θ, ∂τ/∂θ̇] of more than ``SWEEPS_FROM`` straight-line operations are
tangent sweeps (mechanics.tangent_sweeps), whose code fits the instruction cache, θ_j and
θ̇_j in the two lanes of one sweep where the C has vectors of two doubles.

Straight-line I and C grow as n²; with ``loops`` (the default from ``LOOPS_FROM`` joints on)
they become C loops over O(n) straight-line code: I and C by their composite-body recursions
over tables of link data (``crba.link_table``, ``christoffel.link_table``); in the "lagrange"
formulation, column by column from I v and C v at unit vectors v. The regressors (n² blocks of
ten) likewise, over ``regressor.regressor_table``. The ABI is described in docs/c-code.md.
"""

import datetime
import itertools
import os
import re
import secrets
from dataclasses import dataclass
from pathlib import Path

import casadi as ca

from ..errors import SerialdynError, checked_flag, describe, reason
from ..mechanics import (analytical_derivatives, christoffel, crba, derivatives, newton_euler, regressor,
                         tangent_sweeps)
from ..mechanics.lagrange import EulerLagrange
from ..mechanics.terms import GROUPS, TERMS, inputs, smallest
from ..progress import steps
from .lanes import LANES, LANES_SOURCE, SWEEP_LANES, lanes_code, lanes_name, paired_kernel, paired_primal
from .statements import CHUNK, SCALAR_SOURCE, TRIG_SOURCE, Statements, wrap

FORMULATIONS = ("recursive", "lagrange")
LOOPS_FROM = 16
# Straight-line [∂τ/∂θ, ∂τ/∂θ̇] of more operations than this become tangent sweeps (and stay
# beside them for batches and AVX, see by_encoding): one state a call, -O2, inverse and forward
# derivatives, the sweeps took a random 3-joint chain's (1443 operations) 162 and 259 ns
# against 167 and 298, the UR5's (2700) 301 and 491 against 323 and 546; the IRB 140's (871)
# 130 and 78 against 123 and 63 (docs/derivatives.md, "Sweeps from fewer operations").
SWEEPS_FROM = 1200
# ... but batches pair two states on the straight-line code up to this many operations even
# without AVX: at about 13 bytes an operation (GCC -O2, SSE2) it fits the instruction cache
# (-O2: the Kinova's 4057 268 ns a state against 389 for the sweeps in pairs state by state, a
# random 6-joint chain's 4296 571 against 1303; pybullet's iiwa's 4920 771 against 475).
STATES_PAIRED_UP_TO = 4500
# ... and with AVX (VEX three-operand code, about 9 bytes an operation) of more than this.
SWEEPS_FROM_AVX = 7000
AVX = "defined(__AVX__)"
# With AVX one state takes straight-line code (that fits the instruction cache) over the sweeps in
# pairs where it has less than this many times their operations: both run about as many a ns
# (-O3 -march=native: the xArm7's straight-line 5968 in 606-612 ns, its 5591 in pairs in 574-575).
STRAIGHT_AVX_PER_PAIRED = 1.0
# Batches pair states on the forward derivatives where their straight-line code in pairs (I, the
# bias and ∂τ/∂x; the factor beside it) fits the instruction cache: up to this many operations
# without AVX (about 13 bytes each: 60 KB) ...
FORWARD_PAIRED_UP_TO = 4800
# ... and with AVX. Of ten chains, ns a state in pairs against one at a time: -O2, a random
# 4-joint chain (4668 operations) 439 against 640, the Kinova (4981) 864 against 638;
# -O3 -march=native, the Kinova 482 against 601, the iiwa (5895) 897 against 790, the Z1 (7037)
# 1113 against 857 (docs/derivatives.md, "Forward derivatives in batches").
FORWARD_PAIRED_UP_TO_AVX = 5500
SCALAR = ("mass_matrix", "coriolis_matrix")   # straight-line, marked SD_SCALAR (see c_statements)
# Up to this many joints the products of the forward derivatives hold each column's rows in
# registers, 2 * ceil(n/2) pairs for the two products and ceil(n/2) of I^-1's column: 15 of
# x86-64's 16 vector registers at 10.
PAIRED_ROWS_UP_TO = 10
# ... and the Cholesky factor and the inverse from it are unrolled (n³/2 + n³/3 operations of
# code: about 830 at 10 joints).
UNROLLED_UP_TO = 10

# Per frame F, NAME_<kind>_F: kind -> (inputs, output argument, what the output holds)
FRAME_FUNCTIONS = {
    "pose": (("theta",), "T", "T_0f, 4x4 column-major: the frame in the base frame"),
    "jacobian": (("theta",), "J", "J, 6*NDOF column-major: rows [omega; v] on the world's axes at the frame's origin"),
    "jacobian_dot_dtheta": (("theta", "dtheta"), "a",
                            "dJ/dt dtheta, 6 values [omega; v]: the frame's acceleration at ddtheta = 0"),
}

# C name suffix -> (term, output argument, what the output holds)
FUNCTIONS = {
    "mass_matrix": ("I", "I", "I(theta), NDOF*NDOF, column-major"),
    "inverse_dynamics": ("tau", "tau", "tau = I ddtheta + h - gamma/2 + dV/dtheta + friction"),
    "gravity": ("gravity", "g", "dV/dtheta"),
    "coriolis": ("coriolis", "c", "h - gamma/2 = C dtheta"),
    "bias": ("bias", "b", "h - gamma/2 + dV/dtheta + friction: tau at ddtheta = 0 in one call "
                          "(Pinocchio's nonLinearEffects, with friction)"),
    "forward_dynamics": ("forward_dynamics", "ddtheta",
                         "ddtheta = I^-1 (tau - h + gamma/2 - dV/dtheta - friction); "
                         "returns 1, ddtheta untouched, if I is not positive definite (or so near singular "
                         "that ddtheta is not finite)"),
    "h": ("h", "h", "h = dI/dt dtheta"),
    "gamma": ("gamma", "gamma", "gamma = [d(I dtheta)/dtheta]^T dtheta"),
    "coriolis_matrix": ("C", "C", "C (Christoffel), NDOF*NDOF, column-major: C dtheta = h - gamma/2"),
    "friction": ("friction", "friction", "b dtheta + f sign(dtheta)"),
    "kinetic_energy": ("T", "T", "T, one value"),
    "potential_energy": ("V", "V", "V, one value"),
}

# Functions of several outputs, each NDOF*NDOF column-major: C name suffix -> (group of
# terms.GROUPS, what they hold). Each comes with NAME_<suffix>_stacked, all its outputs in one
# array one after the other, which is what the _batch functions loop over.
DERIVATIVES = {
    "inverse_dynamics_derivatives": ("inverse_dynamics_derivatives",
                                     "d tau/d theta and d tau/d dtheta, NDOF*NDOF each, column-major"),
    "forward_dynamics_derivatives": ("forward_dynamics_derivatives",
                                     "d ddtheta/d theta and d ddtheta/d dtheta at ddtheta = the forward dynamics, "
                                     "and d ddtheta/d tau = I^-1, NDOF*NDOF each, column-major; returns 1 "
                                     "if I is not positive definite, its outputs untouched (or if ddtheta is "
                                     "not finite, only I^-1 written)"),
}

# Exported functions that are not terms of the registry: suffix -> (inputs, output, what the
# output holds, its expression from the equations of motion and the base parameters). The
# regressor has every column sd.regressor can give (friction and armature too, so that
# Y pi = tau of NAME_inverse_dynamics for any chain); straight-line, 10 n (n + 1) / 2 blocks,
# or with ``loops`` C loops over O(n) code (Unit.regressor_loops). The base regressor's
# columns are those of the base parameters given (generate_c's ``base``).
REGRESSORS = {
    "regressor": (("theta", "dtheta", "ddtheta"), "Y",
                  "Y with tau = Y pi, NDOF*NREG, column-major; pi in the order of the REG_ indices",
                  lambda eom, base: regressor.regressor_matrix(eom.chain, eom.theta, eom.dtheta, eom.ddtheta,
                                                               True, True)),
    "base_regressor": (("theta", "dtheta", "ddtheta"), "Y",
                       "Y_B with tau = Y_B beta, NDOF*NBASE, column-major; beta in the order of the BASE_ indices",
                       lambda eom, base: base.Y),
}

# Terms that only the generated code needs: their inputs and what they are.
HELPERS = {
    "link_table": (("theta",), f"per link the {crba.LINK_TABLE} numbers of crba.link_table"),
    "coriolis_table": (("theta", "dtheta"), f"per link the {christoffel.LINK_TABLE} numbers of christoffel.link_table"),
    "inertia_times": (("theta", "v"), "I(theta) v"),
    "coriolis_matrix_times": (("theta", "dtheta", "v"), "C(theta, dtheta) v"),
    "tau_wrt_theta_times": (("theta", "dtheta", "ddtheta", "v"), "(d tau/d theta) v"),
    "viscous": (("dtheta",), "the diagonal of d friction/d dtheta: the viscous coefficients b"),
    "tau_derivatives": (("theta", "dtheta", "ddtheta"),
                        "d tau/d theta, then d tau/d dtheta, NDOF*NDOF each, column-major"),
}
RECURSIVE = {
    "I": lambda eom, v: crba.mass_matrix(eom.chain, eom.theta),
    "tau": lambda eom, v: newton_euler.tau(eom.chain, eom.theta, eom.dtheta, eom.ddtheta),
    "gravity": lambda eom, v: crba.gravity(eom.chain, eom.theta),
    "coriolis": lambda eom, v: newton_euler.coriolis(eom.chain, eom.theta, eom.dtheta),
    "bias": lambda eom, v: newton_euler.tau(eom.chain, eom.theta, eom.dtheta, ca.SX.zeros(eom.n)),
    "C": lambda eom, v: smallest(eom, christoffel.coriolis_matrix(eom.chain, eom.theta, eom.dtheta),
                                 newton_euler.coriolis_matrix(eom.chain, eom.theta, eom.dtheta)),
    "link_table": lambda eom, v: crba.link_table(eom.chain, eom.theta),
    "coriolis_table": lambda eom, v: christoffel.link_table(eom.chain, eom.theta, eom.dtheta),
    "tau_derivatives": lambda eom, v: recursive_tau_derivatives(eom),
    "tau_wrt_theta_times": lambda eom, v: ca.jtimes(RECURSIVE["tau"](eom, v), eom.theta, v),
    "viscous": lambda eom, v: viscous(eom),
}
LAGRANGE = {
    "inertia_times": lambda eom, v: ca.jtimes(eom.p, eom.dtheta, v),   # ∂(I θ̇)/∂θ̇ v
    "coriolis_matrix_times": lambda eom, v: 0.5 * ca.jtimes(eom.coriolis, eom.dtheta, v),
    "tau_derivatives": lambda eom, v: ca.vertcat(ca.vec(derivatives.tau_wrt_theta(eom.tau, eom.theta)),
                                                 ca.vec(derivatives.tau_wrt_dtheta(eom.tau, eom.dtheta))),
    "tau_wrt_theta_times": lambda eom, v: ca.jtimes(eom.tau, eom.theta, v),
    "viscous": lambda eom, v: viscous(eom),
}


def recursive_tau_derivatives(eom):
    """[∂τ/∂θ; ∂τ/∂θ̇] (each vec'd) by forward mode through Newton–Euler's τ, ∂τ/∂θ̇ either so
    or as 2 C + diag(b) with the recursive C, whichever takes fewer instructions: 2 C wins on
    the five arms of docs/derivatives.md (the Panda: 6574 against 8136 for both matrices, the
    UR5: 3023 against 3137)."""
    tau = RECURSIVE["tau"](eom, None)
    wrt_theta = ca.vec(derivatives.tau_wrt_theta(tau, eom.theta))
    by_tau = ca.vertcat(wrt_theta, ca.vec(derivatives.tau_wrt_dtheta(tau, eom.dtheta)))
    by_C = ca.vertcat(wrt_theta, ca.vec(derivatives.tau_wrt_dtheta_by_coriolis_matrix(
        RECURSIVE["C"](eom, None), eom.friction, eom.dtheta)))
    symbols = [eom.theta, eom.dtheta, eom.ddtheta, eom.params]
    return min((by_tau, by_C), key=lambda e: ca.Function("size", symbols, [e]).n_instructions())


def analytical_tau_derivatives(eom):
    """[∂τ/∂θ; ∂τ/∂θ̇] (each vec'd) by the world-frame recursions of
    mechanics.analytical_derivatives: fewer operations than forward mode where joint axes are
    not at right angles (the xArm7: 6180 instructions against 7978), but its long-lived world vectors
    spill, so that where forward mode's straight-line code fits the instruction cache it runs
    faster (the Z1 at -O3 -march=native: 573 against 653 ns; docs/derivatives.md). Hence
    ``Unit.tau_derivatives`` takes it only where forward mode's would not fit even with AVX."""
    return ca.vertcat(*(ca.vec(x) for x in analytical_derivatives.tau_derivatives(
        eom.chain, eom.theta, eom.dtheta, eom.ddtheta, eom.friction)))


def viscous(eom):
    """b, the diagonal of ∂friction/∂θ̇ (Coulomb friction's derivative is 0, see
    mechanics.derivatives)."""
    return ca.diag(ca.jacobian(eom.friction, eom.dtheta))


_IDENTIFIER = re.compile(r"[A-Za-z](_?[A-Za-z0-9])*")
NAME_LENGTH = 64
# NAME.h beside these would hide the system's header from an #include of it (and on a
# case-insensitive file system, also Math.h or STDINT.H).
HEADERS = frozenset("""assert complex ctype errno fenv float inttypes iso646 limits locale math setjmp signal
    stdalign stdarg stdatomic stdbit stdbool stdckdint stddef stdint stdio stdlib stdnoreturn string tgmath
    threads time uchar wchar wctype dirent dlfcn fcntl poll pthread sched semaphore strings termios
    unistd""".split())


def c_name(name, field="name"):
    """``name`` if it can prefix every identifier and file of the generated C, else an error.

    The rule: ASCII letters, digits and single underscores, starting with a letter and not
    ending with an underscore (NAME_f must hold no "__", which C++ reserves), at most
    ``NAME_LENGTH`` characters, and not the name of a standard C or POSIX header.
    """
    if not isinstance(name, str) or not _IDENTIFIER.fullmatch(name) or len(name) > NAME_LENGTH:
        raise SerialdynError(f"{field}: {describe(name)} is not usable as the C name; expected at most "
                             f"{NAME_LENGTH} ASCII letters, digits and single underscores, starting with a "
                             "letter and not ending with an underscore")
    if name.lower() in HEADERS:
        raise SerialdynError(f"{field}: {name!r} would shadow the system header <{name.lower()}.h>; expected "
                             "another name")
    return name


def generate_c(eom, directory, name, formulation="recursive", functions=None, batch=False, loops=None, frames=(),
               base=None):
    """Write ``directory``/NAME.h and NAME.c; return their paths (header first).

    formulation: "recursive" or "lagrange" (see the module docstring). functions: a subset of
    ``FUNCTIONS`` ("mass_matrix", "inverse_dynamics", ...) and ``REGRESSORS``, all by default
    (the base regressor when ``base`` is given: sd.regressor(eom).base); those a function
    calls come along. batch: also emit
    NAME_<function>_batch(int count, ...), looping over
    ``count`` states stored one after the other (C-order arrays of shape (count, n)), params
    shared. loops: I, C and the regressors as C loops over O(n) code (default: from
    LOOPS_FROM joints on).
    frames: names of frames (eom.frames) that get NAME_pose_F, NAME_jacobian_F and
    NAME_jacobian_dot_dtheta_F, F the frame's name as a C identifier.
    """
    if not isinstance(eom, EulerLagrange):
        raise SerialdynError(f"eom: {describe(eom)} is not an EquationsOfMotion; expected sd.derive(chain)")
    if isinstance(directory, bytes) or not isinstance(directory, (str, os.PathLike)):
        raise SerialdynError(f"directory: {describe(directory)} is not a path; expected a str or pathlib.Path")
    c_name(name)
    if formulation not in FORMULATIONS:
        raise SerialdynError(f"formulation: {describe(formulation)} is unknown; expected one of {FORMULATIONS}")
    checked_base(eom, base)
    known = list(FUNCTIONS) + list(DERIVATIVES) + list(REGRESSORS)
    default = list(FUNCTIONS) + list(DERIVATIVES) + ["regressor"] + (["base_regressor"] if base else [])
    chosen = default if functions is None else list(functions) if isinstance(functions, (list, tuple)) else None
    unknown = [f for f in chosen or [] if f not in known]
    if not chosen or unknown:
        raise SerialdynError(f"functions: {describe(functions)} names {unknown or 'nothing'}; "
                             f"expected a list of some of {known}")
    if "base_regressor" in chosen and base is None:
        raise SerialdynError("functions: 'base_regressor' asked for without base=; expected base=sd.regressor(eom).base")
    batch = checked_flag(batch, "batch")
    unit = Unit(eom, name, formulation, eom.n >= LOOPS_FROM if loops is None else checked_flag(loops, "loops"), base)
    for suffix in steps(chosen, f"C of {name}"):
        unit.export(suffix)
    for frame, identifier in frame_identifiers(eom, frames).items():
        for kind in FRAME_FUNCTIONS:
            unit.export_frame(kind, frame, identifier)
        unit.export_pose_jacobian(frame, identifier)
    if batch:   # of one output each: the derivatives through their _stacked form
        for function in [f for f in unit.functions.values() if f.exported and len(outputs(f)) == 1]:
            unit.add(batch_function(name, eom.n, function, unit.lanes(function)))
        for suffix in [s for s in DERIVATIVES if f"{name}_{s}_stacked" in unit.functions]:
            stacked = unit.functions[f"{name}_{suffix}_stacked"]
            unit.add(planes_batch_function(stacked, eom.n, len(GROUPS[DERIVATIVES[suffix][0]]), unit.lanes(stacked)))
    distinct_identifiers(unit)
    directory = Path(directory)
    stamp = provenance(unit)
    header, source = directory / f"{name}.h", directory / f"{name}.c"
    try:
        directory.mkdir(parents=True, exist_ok=True)
        replace(header, header_text(unit, stamp))
        replace(source, stamp + f"#include <float.h>\n#include <math.h>\n#include <stdint.h>\n\n#include \"{name}.h\"\n\n"
                + TRIG_SOURCE + "\n" + SCALAR_SOURCE + "\n" + LANES_SOURCE + "\n"
                + "\n".join(f.text() for f in unit.functions.values()))
    except (OSError, ValueError) as error:   # ValueError: a NUL in the path
        raise SerialdynError(f"directory: {describe(str(directory))} cannot take the files ({reason(error)}); "
                             "expected a directory that can be written") from None
    return [str(header), str(source)]


def replace(path, text):
    """``text`` into a new file moved onto ``path``: a link there is replaced, not written
    through (it might lead to any file of the user's), and a reader never sees half a file."""
    temporary = path.with_name(f".{path.name}.{secrets.token_hex(8)}")
    # O_EXCL: never an existing file or link; 0o666: the user's umask decides, as for open()
    handle = os.open(temporary, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        with os.fdopen(handle, "w") as file:
            file.write(text)
        os.replace(temporary, path)
    except BaseException:
        os.unlink(temporary)
        raise


@dataclass
class CFunction:
    """One C function: signature, body lines (with the return), cost, stack work, linkage."""

    cname: str
    args: list
    body: list
    note: str
    operations: int
    size: int           # doubles of output
    work: int = 0
    exported: bool = True
    parts: str = ""     # the static functions it calls, emitted before it
    attribute: str = ""     # a line before the definition
    code: object = None     # its Statements, for straight-line code (lanes.py pairs them)
    computed_by: object = None  # the CFunction that fills its output, when it only calls one
    guard: str = ""         # a preprocessor condition it is emitted under

    def prototype(self):
        return wrap(("" if self.exported else "static ") + f"int {self.cname}(", self.args, ")")

    def text(self):
        text = (self.parts + f"/* {self.note} ({self.operations} operations) */\n" + self.attribute
                + self.prototype() + "\n{\n" + "".join(indented(line) for line in self.body) + "}\n")
        return f"#if {self.guard}\n{text}#endif\n" if self.guard else text


def indented(line):
    """A body line of C, indented; preprocessor lines stay at the start of the line."""
    return f"{line}\n" if line.startswith("#") else f"    {line}\n"


class Unit:
    """The functions of one NAME.c, in emission order (callees first), each emitted once."""

    def __init__(self, eom, name, formulation, loops, base=None):
        self.eom, self.name, self.formulation, self.loops, self.base = eom, name, formulation, loops, base
        self.v = ca.SX.sym("v", eom.n)
        self.symbols = {"theta": eom.theta, "dtheta": eom.dtheta, "ddtheta": eom.ddtheta,
                        "tau": eom.tau_in, "params": eom.params, "v": self.v}
        self.joints, self.params = joint_identifiers(eom.chain), parameter_identifiers(eom)
        self.functions = {}

    def add(self, function):
        if function.cname in self.functions:
            raise clash(function.cname)
        self.functions[function.cname] = function
        return function

    def expression(self, term):
        table = RECURSIVE if self.formulation == "recursive" else LAGRANGE
        return table[term](self.eom, self.v) if term in table else self.eom.expression(term)

    def export(self, suffix):
        """NAME_<suffix>, and what it calls."""
        cname = f"{self.name}_{suffix}"
        if cname in self.functions:
            return self.functions[cname]
        if suffix in DERIVATIVES:
            return self.derivatives(suffix)
        if suffix in REGRESSORS:
            inputs, output, note, build = REGRESSORS[suffix]
            if self.loops:
                return self.add(self.regressor_loops(cname, suffix))
            return self.add(self.straight(cname, inputs + ("params",), output, build(self.eom, self.base), note))
        term, output, note = FUNCTIONS[suffix]
        inputs = TERMS[term] + ("params",)
        if suffix == "forward_dynamics":
            return self.add(self.forward_dynamics(cname, note))
        if self.loops and suffix == "mass_matrix" and self.formulation == "recursive":
            return self.add(self.composite_columns(cname, note))
        if self.loops and suffix == "coriolis_matrix" and self.formulation == "recursive":
            return self.add(self.coriolis_columns(cname, note))
        if self.loops and suffix in ("mass_matrix", "coriolis_matrix"):
            helper = self.helper("inertia_times" if term == "I" else "coriolis_matrix_times")
            return self.add(columns(cname, inputs, output, note, helper, self.eom.n))
        scalar = "SD_SCALAR\n" if suffix in SCALAR else ""
        return self.add(self.straight(cname, inputs, output, self.expression(term), note, attribute=scalar))

    def export_frame(self, kind, frame, identifier):
        """NAME_<kind>_<identifier>: a frame's pose, Jacobian or J̇ θ̇ (world-aligned)."""
        inputs, output, note = FRAME_FUNCTIONS[kind]
        cname = f"{self.name}_{kind}_{identifier}"
        expression = self.eom.pose(frame) if kind == "pose" else getattr(self.eom, kind)(frame, "world")
        return self.add(self.straight(cname, inputs + ("params",), output,
                                      expression, f"{frame_label(frame, identifier)}: {note}"))

    def export_pose_jacobian(self, frame, identifier):
        """NAME_pose_jacobian_<identifier>(theta, params, T, J): the pose and the Jacobian of
        one pass, their common work shared (as Pinocchio's computeFrameJacobian leaves oMf)."""
        # each term builds its own placements: straight's cse makes them one
        both = [self.eom.pose(frame), self.eom.jacobian(frame, "world")]
        note = (f"{frame_label(frame, identifier)}: {FRAME_FUNCTIONS['pose'][2]}, and "
                f"{FRAME_FUNCTIONS['jacobian'][2]}, in one pass")
        return self.add(self.straight(f"{self.name}_pose_jacobian_{identifier}", ("theta", "params"), ("T", "J"),
                                      both, note))

    def lanes(self, function):
        """The function on two states at once that serves ``function``'s batches, added once:
        its straight-line code's (lanes_function), or the forward dynamics' derivatives' over
        the pair of their ∂τ/∂x; None where there is none."""
        owner = function.computed_by or function
        cname = lanes_name(owner)
        if cname not in self.functions:
            if owner.cname == f"{self.name}_forward_dynamics_derivatives_stacked":
                kernel = self.forward_lanes(owner, cname)
            else:
                # beside sweeps in pairs the straight-line code pairs states only with AVX (by_encoding),
                # or where it fits the instruction cache
                by_encoding = (owner.cname == f"{self.name}_tau_sweeps_or_straight"
                               and owner.code.operations > STATES_PAIRED_UP_TO)
                kernel = lanes_function(owner, self.eom.n,
                                        guarded(LANES, f"{AVX} || !{SWEEP_LANES}") if by_encoding else LANES)
            if kernel is None:
                return None
            self.add(kernel)
        return self.functions[cname]

    def forward_lanes(self, stacked, cname):
        """NAME_forward_dynamics_derivatives_stacked on two states at once, over the pair of
        their ∂τ/∂x; None where ∂τ/∂x has no pair or the pair would not fit the instruction
        cache (``FORWARD_PAIRED_UP_TO``)."""
        tau_derivatives, inertia_bias = self.tau_derivatives(), self.mass_matrix_bias()
        code = (tau_derivatives.computed_by or tau_derivatives).code
        operations = code.operations + inertia_bias.operations if code else None   # of the pair's code
        pair = self.lanes(tau_derivatives) if code and operations <= FORWARD_PAIRED_UP_TO_AVX else None
        if pair is None:
            return None
        guard = pair.guard if operations <= FORWARD_PAIRED_UP_TO else guarded(pair.guard, AVX)
        if f"{self.name}_inverse_dynamics_derivatives" not in self.functions:   # the pair's one caller
            pair.guard = guard
        if inertia_bias.guard:      # beside shared_primal's passes, for the pairs of states only
            inertia_bias.guard = f"{inertia_bias.guard} || ({guard})"
        return CFunction(cname, stacked.args, self.forward_derivatives_body(2, pair),
                         f"{DERIVATIVES['forward_dynamics_derivatives'][1]}; two states at once, one after the other",
                         2 * stacked.operations, 2 * stacked.size, 2 * stacked.work, exported=False, guard=guard)

    def helper(self, term):
        """A static function of the generated code only (see ``HELPERS``)."""
        cname = f"{self.name}_{term}"
        if cname not in self.functions:
            inputs, note = HELPERS[term]
            self.add(self.straight(cname, inputs + ("params",), "out", self.expression(term), note, False))
        return self.functions[cname]

    def straight(self, cname, inputs, output, expression, note, exported=True, attribute=""):
        """Straight-line C of one SX expression: one statement per operation (or of several,
        a tuple of output names for a list of expressions)."""
        outputs, expressions = ((output,), [expression]) if isinstance(output, str) else (output, expression)
        # CasADi's name rules are not C's (they refuse "__"); only the instructions are read. ca.cse
        # merges the equal subexpressions that separate branches of a derivation build twice (the
        # Panda's I 506 -> 453 operations, [dtau/dtheta, dtau/ddtheta] 6293 -> 5926), and those
        # of several outputs computed in one pass.
        function = ca.Function("f", [self.symbols[x] for x in inputs], ca.cse([ca.densify(e) for e in expressions]))
        code = Statements(function, inputs, outputs, self.joints, self.params)
        args = [f"const double *{x}" for x in inputs] + [f"double *{x}" for x in outputs]
        size = sum(e.numel() for e in expressions)
        if len(code.statements) <= CHUNK:
            return CFunction(cname, args, code.local_body() + ["return 0;"], note, code.operations,
                             size, exported=exported, attribute=attribute, code=code)
        parts, body, work = code.chunked(cname, args, attribute)
        return CFunction(cname, args, body + ["return 0;"], note, code.operations, size,
                         work, exported, parts, attribute, code)

    def whole(self, cname, inputs, output, expression, note, offset=None):
        """A static function of one SX expression in one body, never cut into parts (the
        tangent sweeps' primal pass runs whole anyway, and parts would add their loads and
        stores of w); with ``offset``, ``output`` is the last input plus ``offset``, the
        function's last argument then that input, writable."""
        function = ca.Function("f", [self.symbols[x] for x in inputs], [ca.densify(expression)])
        code = Statements(function, inputs, output, self.joints, self.params)
        args = [f"const double *{x}" for x in inputs] + [f"double *{output}"]
        body = code.local_body()
        if offset is not None:
            args[-2:] = [f"double *{inputs[-1]}"]
            body = [f"double *const {output} = {inputs[-1]} + {offset};"] + body
        return CFunction(cname, args, body + ["return 0;"], note, code.operations, expression.numel(), exported=False)

    def forward_dynamics(self, cname, note):
        """θ̈ = I⁻¹ (τ - bias) with I from NAME_mass_matrix and the bias from NAME_bias, solved
        in a local array: ddtheta is written only when I is positive definite and θ̈ finite."""
        n = self.eom.n
        mass, bias, solve = self.export("mass_matrix"), self.export("bias"), self.cholesky()
        body = [f"double inertia[{n * n}], x[{n}];", "int k;",
                f"{mass.cname}(theta, params, inertia);",
                f"{bias.cname}(theta, dtheta, params, x);",
                f"for (k = 0; k < {n}; ++k) x[k] = tau[k] - x[k];",
                f"if ({solve.cname}(inertia, x) != 0) return 1;",
                *overflowed("x", n),
                f"for (k = 0; k < {n}; ++k) ddtheta[k] = x[k];",
                "return 0;"]
        operations = mass.operations + bias.operations + solve.operations + n
        args = [f"const double *{x}" for x in ("theta", "dtheta", "tau", "params")] + ["double *ddtheta"]
        return CFunction(cname, args, body, note, operations, n, n * n + n + max(mass.work, bias.work))

    def mass_matrix_bias(self):
        """NAME_mass_matrix_bias(theta, dtheta, params, I, b): I and the bias of one pass,
        straight-line, their common work (sines, rotations) shared by CasADi's cse, for the
        forward derivatives where ∂τ/∂x are not the sweeps in pairs (else ``shared_primal``)
        and their pairs of states: the Panda's two took 1294 operations apart, 1229 together, and
        less code beside ∂τ/∂x in the instruction cache; and without AVX compiled for size
        (SD_COMPACT), its static parts where it has them. At -O2 the Kinova's forward
        derivatives took 1030-1070 ns so, 1135-1170 without; the xArm7's, whose ∂τ/∂x alone
        fill the cache, 2250-2330 against 2450-2490, but 2410-2610 with the body that calls
        the parts (and computes the sines and cosines) for size too. With ``loops``, the two
        functions."""
        cname = f"{self.name}_mass_matrix_bias"
        if cname not in self.functions:
            args = ("theta", "dtheta", "params")
            note = "I(theta), NDOF*NDOF column-major, and the bias tau(theta, dtheta, ddtheta = 0), in one pass"
            if self.loops:
                mass, bias = self.export("mass_matrix"), self.export("bias")
                body = [f"{mass.cname}(theta, params, I);", f"{bias.cname}(theta, dtheta, params, b);", "return 0;"]
                self.add(CFunction(cname, [f"const double *{x}" for x in args] + ["double *I", "double *b"], body,
                                   note, mass.operations + bias.operations, mass.size + bias.size,
                                   max(mass.work, bias.work), exported=False))
            else:
                both = [self.expression("I"), self.expression("bias")]   # one pass: straight's cse
                function = self.straight(cname, args, ("I", "b"), both, note, exported=False,
                                         attribute="SD_COMPACT\n")
                if function.parts:   # the body calling them, which computes the sines and cosines, stays -O2
                    function.attribute = ""
                self.add(function)
        return self.functions[cname]

    def composite_columns(self, cname, note):
        """I by the composite-rigid-body recursion as C loops over crba.link_table:

            I_kk = S_k . F + J_k,  then for j = k-1 ... 0:  (n, f) <- X*_{j+1} (n, f),
            I_jk = I_kj = S_j . (n, f),  F = (n, f) = C_k S_k
        """
        n, size = self.eom.n, crba.LINK_TABLE
        table, carry = self.helper("link_table"), self.carry()
        body = [f"double t[{n * size}], m[3], f[3];", "int j, k, r;",
                f"{table.cname}(theta, params, t);",
                f"for (k = 0; k < {n}; ++k) {{",
                f"    const double *link = t + {size} * k;",
                "    for (r = 0; r < 3; ++r) { m[r] = link[18 + r]; f[r] = link[21 + r]; }",
                f"    I[k * {n} + k] = {power('link', 12, 'm', 'f')} + link[24];",
                "    for (j = k - 1; j >= 0; --j) {",
                f"        const double *joint = t + {size} * j;",
                f"        {carry.cname}(joint + {size}, m, f);",
                f"        I[k * {n} + j] = {power('joint', 12, 'm', 'f')};",
                f"        I[j * {n} + k] = I[k * {n} + j];",
                "    }", "}", "return 0;"]
        operations = table.operations + 12 * n + 53 * n * (n - 1) // 2
        args = ["const double *theta", "const double *params", "double *I"]
        return CFunction(cname, args, body, f"{note}; composite rigid bodies in loops", operations, n * n,
                         n * size + 6 + table.work)

    def coriolis_columns(self, cname, note):
        """C by composite bodies as C loops over christoffel.link_table (see its docstring):

            C_jj = S_j . W1, then for i = j-1 ... 0, each wrench carried by X*_{i+1}:
            C_ij = S_i . W1,  C_ji = Ṡ_i . W2 + S_i . W3
        """
        n, size = self.eom.n, christoffel.LINK_TABLE
        table, carry, rotate = self.helper("coriolis_table"), self.carry(), self.rotate()
        body = [f"double t[{n * size}], m1[3], f1[3], m2[3], f2[3], m3[3];",
                "int i, j, r;",
                f"{table.cname}(theta, dtheta, params, t);",
                f"for (j = 0; j < {n}; ++j) {{",
                f"    const double *link = t + {size} * j;",
                "    for (r = 0; r < 3; ++r) {",
                "        m1[r] = link[24 + r]; f1[r] = link[27 + r];",
                "        m2[r] = link[30 + r]; f2[r] = link[33 + r]; m3[r] = link[36 + r];",
                "    }",
                f"    C[j * {n} + j] = {power('link', 12, 'm1', 'f1')};",
                "    for (i = j - 1; i >= 0; --i) {",
                f"        const double *child = t + {size} * (i + 1), *joint = t + {size} * i;",
                f"        {carry.cname}(child, m1, f1);",
                f"        {carry.cname}(child, m2, f2);",
                f"        {rotate.cname}(child, m3);",
                f"        C[j * {n} + i] = {power('joint', 12, 'm1', 'f1')};",
                f"        C[i * {n} + j] = {power('joint', 18, 'm2', 'f2')} + {power('joint', 12, 'm3')};",
                "    }", "}", "return 0;"]
        operations = table.operations + 11 * n + 126 * n * (n - 1) // 2
        args = ["const double *theta", "const double *dtheta", "const double *params", "double *C"]
        return CFunction(cname, args, body, f"{note}; composite bodies in loops", operations, n * n,
                         n * size + 18 + table.work)

    def rotate(self):
        """v <- R v, R column-major at the start of a link table's row."""
        cname = f"{self.name}_rotate"
        if cname not in self.functions:
            body = ["const double x = v[0], y = v[1], z = v[2];", "int r;",
                    "for (r = 0; r < 3; ++r) v[r] = link[r] * x + link[3 + r] * y + link[6 + r] * z;",
                    "return 0;"]
            self.add(CFunction(cname, ["const double *link", "double *v"], body,
                               "v <- R v (link: R column-major, then p)", 15, 3, exported=False))
        return self.functions[cname]

    def carry(self):
        """A wrench (m, f) from frame k to frame k-1: f <- R f, m <- R m + p x f."""
        cname = f"{self.name}_carry"
        if cname not in self.functions:
            rotate = self.rotate().cname
            body = [f"{rotate}(link, f);", f"{rotate}(link, m);",
                    "m[0] += link[10] * f[2] - link[11] * f[1];",
                    "m[1] += link[11] * f[0] - link[9] * f[2];",
                    "m[2] += link[9] * f[1] - link[10] * f[0];", "return 0;"]
            self.add(CFunction(cname, ["const double *link", "double *m", "double *f"], body,
                               "(m, f) <- (R m + p x R f, R f) (link: R column-major, then p)", 42, 6,
                               exported=False))
        return self.functions[cname]

    def regressor_loops(self, cname, suffix):
        """Y, or Y_B (the base's columns of Y), as C loops over regressor.regressor_table:

            s = S_j,  Y[j, block j] = s . A_j,  then for i = j+1 ... n-1:  s <- X_i s,  Y[j, block i] = s . A_i

        and the joints' columns θ̇_j, sign θ̇_j, θ̈_j; each value is written to the output's
        column ``at[c]`` of Y's column c (-1: not in the output)."""
        n, size = self.eom.n, regressor.REGRESSOR_TABLE
        full = regressor.parameter_names(n, friction=True, armature=True)
        if suffix == "base_regressor":
            base, at = self.base, [-1] * len(full)
            for k, column in enumerate(base.indices):
                at[full.index(base.regressor.names[column])] = k
            table, width = self.regressor_table(base.fixed), base.b
        else:
            at, table, width = list(range(len(full))), self.regressor_table(None), len(full)
        carry = self.carry_twist()
        store = lambda column, value: f"if ((b = at[{column}]) >= 0) Y[b * {n} + j] = {value};"
        dot = lambda first, last, offset: " + ".join(f"s[{r}] * a[{offset + r - first}]" for r in range(first, last))
        rows = [", ".join(map(str, at[k:k + 20])) for k in range(0, len(at), 20)]
        body = [f"static const int at[{len(full)}] = {{", *(f"    {row}," for row in rows), "};",
                f"double t[{n * size}], s[6];", "const double *a;", "int b, c, i, j, k;",
                f"{table.cname}(theta, dtheta, ddtheta, params, t);",
                f"for (k = 0; k < {n * width}; ++k) Y[k] = 0.0;",
                f"for (j = 0; j < {n}; ++j) {{",
                f"    for (k = 0; k < 6; ++k) s[k] = t[{size} * j + 12 + k];",
                f"    for (i = j; i < {n}; ++i) {{",
                f"        if (i > j) {carry.cname}(t + {size} * i, s);",
                f"        a = t + {size} * i + 18;",
                f"        {store('10 * i', dot(3, 6, 0))}",
                "        a += 3;",
                "        for (c = 1; c < 4; ++c, a += 6) {",
                f"            {store('10 * i + c', dot(0, 6, 0))}", "        }",
                "        for (c = 4; c < 10; ++c, a += 3) {",
                f"            {store('10 * i + c', dot(0, 3, 0))}", "        }",
                "    }",
                f"    {store(f'{10 * n} + 3 * j', 'dtheta[j]')}",
                f"    {store(f'{10 * n} + 3 * j + 1', '(dtheta[j] > 0 ? 1.0 : dtheta[j] < 0 ? -1.0 : 0.0)')}",
                f"    {store(f'{10 * n} + 3 * j + 2', 'ddtheta[j]')}",
                "}", "return 0;"]
        operations = table.operations + 45 * n * (n - 1) // 2 + 68 * n * (n + 1) // 2
        args = [f"const double *{x}" for x in ("theta", "dtheta", "ddtheta", "params")] + ["double *Y"]
        return CFunction(cname, args, body, f"{REGRESSORS[suffix][2]}; body columns in loops", operations,
                         n * width, n * size + 6 + table.work)

    def regressor_table(self, fixed):
        """NAME_regressor_table, static; NAME_base_regressor_table with the base's symbols
        ``fixed`` (symbols, values), as its straight-line Y_B has them."""
        cname = f"{self.name}_{'regressor' if fixed is None else 'base_regressor'}_table"
        if cname not in self.functions:
            eom = self.eom
            table = regressor.regressor_table(eom.chain, eom.theta, eom.dtheta, eom.ddtheta)
            table = table if fixed is None else ca.substitute(table, *fixed)
            self.add(self.straight(cname, ("theta", "dtheta", "ddtheta", "params"), "out", table,
                                   f"per link the {regressor.REGRESSOR_TABLE} numbers of regressor.regressor_table",
                                   False))
        return self.functions[cname]

    def carry_twist(self):
        """A twist s = (σ, u) from frame k-1 to frame k: σ <- Rᵀ σ, u <- Rᵀ (u + σ x p)."""
        cname = f"{self.name}_carry_twist"
        if cname not in self.functions:
            body = ["const double w[3] = {s[0], s[1], s[2]};",
                    "const double u[3] = {s[3] + s[1] * link[11] - s[2] * link[10],",
                    "                     s[4] + s[2] * link[9] - s[0] * link[11],",
                    "                     s[5] + s[0] * link[10] - s[1] * link[9]};",
                    "int r;",
                    "for (r = 0; r < 3; ++r) {",
                    "    s[r] = link[3 * r] * w[0] + link[3 * r + 1] * w[1] + link[3 * r + 2] * w[2];",
                    "    s[3 + r] = link[3 * r] * u[0] + link[3 * r + 1] * u[1] + link[3 * r + 2] * u[2];",
                    "}", "return 0;"]
            self.add(CFunction(cname, ["const double *link", "double *s"], body,
                               "(w, u) <- (R^T w, R^T (u + w x p)) (link: R column-major, then p)", 45, 6,
                               exported=False))
        return self.functions[cname]

    def derivatives(self, suffix):
        """NAME_<suffix> of several outputs (see DERIVATIVES), and NAME_<suffix>_stacked."""
        group, note = DERIVATIVES[suffix]
        cname, names, n = f"{self.name}_{suffix}", GROUPS[group], self.eom.n
        args = [f"const double *{x}" for x in inputs(group) + ("params",)] + [f"double *{x}" for x in names]
        if suffix == "inverse_dynamics_derivatives":
            stacked = self.tau_derivatives()
            body = [f"double both[{2 * n * n}];", "int k;",
                    f"{stacked.cname}(theta, dtheta, ddtheta, params, both);",
                    f"for (k = 0; k < {n * n}; ++k) {{",
                    f"    tau_wrt_theta[k] = both[k];", f"    tau_wrt_dtheta[k] = both[{n * n} + k];", "}",
                    "return 0;"]
            function = self.add(CFunction(cname, args, body, note, stacked.operations, n * n,
                                          2 * n * n + stacked.work))
            self.add(stacked_function(function, n, stacked))
        else:
            function = self.add(self.forward_derivatives(cname, args, note))
            self.add(stacked_function(function, n))
        return function

    def tau_derivatives(self):
        """[∂τ/∂θ, ∂τ/∂θ̇] into one array: straight-line up to ``SWEEPS_FROM`` operations,
        beyond that (formulation "recursive") as tangent sweeps (``tau_sweeps``); with
        ``loops`` ∂τ/∂θ column by column from directional derivatives of τ, and ∂τ/∂θ̇ =
        2 C + diag(b) from the C of NAME_coriolis_matrix (its loops compiled once for both)."""
        if not self.loops:
            sweeps, cname = f"{self.name}_tau_sweeps", f"{self.name}_tau_derivatives"
            for chosen in (f"{sweeps}_or_straight", sweeps, cname):
                if chosen in self.functions:
                    return self.functions[chosen]
            inputs, note = HELPERS["tau_derivatives"]
            straight = self.straight(cname, inputs + ("params",), "out", self.expression("tau_derivatives"), note,
                                     False)
            if self.formulation != "recursive" or straight.operations <= SWEEPS_FROM:
                return self.add(straight)
            if straight.operations > SWEEPS_FROM_AVX:
                straight = self.straight(cname, inputs + ("params",), "out", analytical_tau_derivatives(self.eom),
                                         note + "; analytical recursions", False)
                if straight.operations > SWEEPS_FROM_AVX:
                    return self.tau_sweeps(sweeps, note)
            return self.by_encoding(straight, sweeps, note)
        cname, n = f"{self.name}_tau_derivatives_columns", self.eom.n
        if cname not in self.functions:
            helper, coriolis, b = (self.helper("tau_wrt_theta_times"), self.export("coriolis_matrix"),
                                   self.helper("viscous"))
            body = [f"double unit[{n}];", "int k;",
                    f"for (k = 0; k < {n}; ++k) unit[k] = 0.0;",
                    f"for (k = 0; k < {n}; ++k) {{",
                    "    unit[k] = 1.0;",
                    f"    {helper.cname}(theta, dtheta, ddtheta, unit, params, out + k * {n});",
                    "    unit[k] = 0.0;", "}",
                    f"{coriolis.cname}(theta, dtheta, params, out + {n * n});",
                    f"for (k = 0; k < {n * n}; ++k) out[{n * n} + k] *= 2.0;",
                    f"{b.cname}(dtheta, params, unit);",
                    f"for (k = 0; k < {n}; ++k) out[{n * n} + k * {n + 1}] += unit[k];",
                    "return 0;"]
            args = [f"const double *{x}" for x in ("theta", "dtheta", "ddtheta", "params")] + ["double *out"]
            self.add(CFunction(cname, args, body, HELPERS["tau_derivatives"][1] + "; column by column",
                               n * helper.operations + coriolis.operations + b.operations + n * n + n, 2 * n * n,
                               n + max(helper.work, coriolis.work, b.work), exported=False))
        return self.functions[cname]

    def tau_sweeps(self, cname, note, straight=None):
        """[∂τ/∂θ, ∂τ/∂θ̇] by the tangent sweeps of mechanics.tangent_sweeps: where the C has
        pairs of doubles (SD_PAIRED_SWEEPS, see lanes.py) θ_j and θ̇_j in the two lanes of one
        sweep, else one direction at a time; ``straight`` (see ``by_encoding``) where the
        compiler has AVX and it takes fewer operations than the sweeps in pairs (times
        ``STRAIGHT_AVX_PER_PAIRED``), or has no pairs. Each definition is emitted only where a
        call reaches it."""
        eom = self.eom
        one = self.swept(f"{cname}_one", note, 1, tangent_sweeps.tangent_sweeps(
            eom.chain, eom.theta, eom.dtheta, eom.ddtheta),
            f"!{SWEEP_LANES}" if straight is None else guarded(f"!{AVX}", f"!{SWEEP_LANES}"))
        zero = [d for d, (_, taus) in enumerate(one.plan.directions) if not any(taus)]
        paired = self.swept(f"{cname}_paired", note, 2, tangent_sweeps.paired_sweeps(
            eom.chain, eom.theta, eom.dtheta, eom.ddtheta, zero), SWEEP_LANES)
        note += (f"; tangent sweeps in pairs where the C has pairs ({paired.operations} operations on pairs), else "
                 "one direction at a time")
        if straight is None:
            return self.add(dispatcher(cname, [(SWEEP_LANES, paired)], one, note))
        also = f"; straight-line with AVX ({straight.operations} operations)"
        pairs_first = [(SWEEP_LANES, paired), (AVX, straight)]
        if straight.operations >= STRAIGHT_AVX_PER_PAIRED * paired.operations:
            straight.guard = guarded(AVX, f"!{SWEEP_LANES}")
            return self.add(dispatcher(f"{cname}_or_straight", pairs_first, one, note + also + " without pairs",
                                       straight.code))
        emitted_where(paired, guarded(f"!{AVX}", SWEEP_LANES))     # its kernels with AVX too: see shared_primal
        return self.add(dispatcher(f"{cname}_or_straight", pairs_first[::-1], one, note + also + " first",
                                   straight.code))

    def swept(self, cname, note, lanes, plan, condition):
        """The sweeps of ``plan`` (of tangent_sweeps or paired_sweeps) with ``lanes`` directions
        a sweep: one pass writes P (the bodies' motions and wrenches, every coefficient the
        kernels need, and the viscous b of ∂friction/∂θ̇ = diag(b)), then each sweep calls
        its kernels on the tangents T, each kernel a static function emitted once; in two
        lanes P and T are arrays of pairs (lanes.paired_primal, paired_kernel). The
        CFunction keeps ``plan``."""
        eom, n = self.eom, self.eom.n
        self.symbols.update(P=plan.P, T=plan.T)
        viscous_at = plan.P.numel()
        primal = self.whole(f"{cname}_primal", ("theta", "dtheta", "ddtheta", "params"), "P",
                            ca.vertcat(plan.primal, viscous(eom)), "the primal quantities of the tangent sweeps")
        kernels = [self.whole(f"{cname}_kernel{k}", ("P", "T"), "out", kernel.values,
                              f"a kernel of the tangent sweeps, into T + {kernel.offset}", kernel.offset)
                   for k, kernel in enumerate(plan.kernels)]
        for function, kernel in zip(kernels, plan.kernels):
            function.body = into_rows(function.body, kernel.rows)
        kind, lane = ("double", lambda k: "") if lanes == 1 else ("sd_vec", lambda k: f"[{k}]")
        if lanes == 2:
            primal.args[-1], primal.body = "sd_vec *P", paired_primal(primal.body, viscous_at, plan.seconds)
            for kernel in kernels:
                kernel.args, kernel.body = ["const sd_vec *P", "sd_vec *T"], paired_kernel(kernel.body)
        for function in [primal] + kernels:
            function.guard = condition
            self.add(function)
        size = tangent_sweeps.BLOCK * n
        body = [f"{kind} T[{size}];", "int k;"]
        tau = lambda k, l: f"T[{tangent_sweeps.BLOCK * k + tangent_sweeps.TAU}]{lane(l)}"
        for (calls, taus), columns in zip(plan.directions, plan.columns):
            body += [f"{kernels[k].cname}(P, T);" for k in calls]
            body += [f"out[{c * n + k}] = {tau(k, l) if nonzero else '0.0'};"
                     for l, c in enumerate(columns) if c is not None for k, nonzero in enumerate(taus)]
        swept = {c for columns in plan.columns for c in columns}
        body += [f"out[{c * n + k}] = 0.0;" for c in range(2 * n) if c not in swept for k in range(n)]
        body += [f"for (k = 0; k < {n}; ++k) out[{n * n} + k * {n + 1}] += P[{viscous_at} + k]{lane(0)};",
                 "return 0;"]
        # the kernels' one caller, which GCC with AVX inlines them into; the forward derivatives call it too
        on_primal = self.add(CFunction(f"{cname}_kernels", [f"const {kind} *P", "double *out"], body,
                                       note + "; the sweeps on P", n + sum(kernels[k].operations for calls, _
                                                                           in plan.directions for k in calls),
                                       2 * n * n, lanes * size, exported=False, guard=condition))
        body = [f"{kind} P[{viscous_at + n}];", f"{primal.cname}(theta, dtheta, ddtheta, params, P);",
                f"return {on_primal.cname}(P, out);"]
        args = [f"const double *{x}" for x in ("theta", "dtheta", "ddtheta", "params")] + ["double *out"]
        function = CFunction(cname, args, body, note + f"; tangent sweeps, {lanes} direction(s) a sweep",
                             primal.operations + on_primal.operations, 2 * n * n, lanes * (viscous_at + n + size),
                             exported=False, guard=condition)
        function.plan, function.pieces = plan, [primal] + kernels + [on_primal]
        return self.add(function)

    def by_encoding(self, straight, cname, note):
        """[∂τ/∂θ, ∂τ/∂θ̇] by tangent sweeps (in pairs where the C has pairs) or straight-line
        where the compiler has AVX: with AVX's VEX encoding (three operands, about 9 bytes an
        operation) the straight-line code of up to ``SWEEPS_FROM_AVX`` operations fits the
        L1i, and for one state it runs as many operations a ns as the sweeps in pairs, so it
        is taken where it has fewer (-O3 -march=native: the xArm7's analytical recursions,
        5968 operations, 606-612 ns, against 574-575 for its 5591 in pairs; the Panda's forward
        mode, 5926, 558-564 against 421-422 for 4435). Batches pair states on the straight-line code (lanes.py)
        with AVX, without sweeps in pairs, or up to ``STATES_PAIRED_UP_TO`` operations (see
        ``Unit.lanes``): the Panda's 431 ns a state."""
        straight.guard = AVX
        self.add(straight)
        return self.tau_sweeps(cname, note, straight)

    def forward_derivatives(self, cname, args, note):
        """∂θ̈/∂τ = I⁻¹ from the Cholesky factor, then ∂θ̈/∂x = -I⁻¹ ∂τ/∂x at θ̈ = FD(θ, θ̇, τ)
        by products with it (as Pinocchio's computeABADerivatives); nothing written before I
        is known to be positive definite. Where ∂τ/∂x are tangent sweeps in pairs, I, the bias
        and the sweeps' primal pass share one pass (``shared_primal``), else I and the bias
        come from NAME_mass_matrix_bias, ∂τ/∂x from NAME_tau_derivatives' choice."""
        n = self.eom.n
        inertia_bias, stacked = self.mass_matrix_bias(), self.tau_derivatives()
        factor, inverse, products = self.cholesky_factor(), self.cholesky_inverse(), self.negated_products()
        own = factor.operations + inverse.operations + 2 * n * n + n + products.operations
        body = self.forward_derivatives_body(1, stacked)
        work = n * n + 2 * n + 2 * n * n + max(inertia_bias.work, stacked.work)
        paired = self.functions.get(f"{self.name}_tau_sweeps_paired")
        if paired is None:
            return CFunction(cname, args, body, note, inertia_bias.operations + stacked.operations + own, n * n, work)
        early, late = self.shared_primal(paired)
        kernels = paired.pieces[-1]
        inertia_bias.guard = f"!{SWEEP_LANES}"
        if f"{self.name}_inverse_dynamics_derivatives" not in self.functions:   # then called only without pairs
            for function in (stacked, paired, paired.pieces[0]):
                function.attribute = "SD_MAYBE_UNUSED\n" + function.attribute
        body = [f"#if {SWEEP_LANES}"] + self.shared_forward_body(early, late, kernels) + ["#else"] + body + ["#endif"]
        shared = n * n + 2 * n + 2 * n * n + early.kept + 2 * late.size + max(early.work, late.work, kernels.work)
        # for size too without AVX, which inlines the two passes: the Panda's 1043-1052 -> 1008-1024 ns at -O2
        return CFunction(cname, args, body, note, early.operations + late.operations + kernels.operations + own,
                         n * n, max(work, shared), attribute="SD_COMPACT\n")

    def forward_derivatives_body(self, states, tau_derivatives):
        """The lines of the forward dynamics' derivatives of ``states`` states (1, or 2 whose
        inputs and outputs lie one after the other, the outputs stacked), with
        ``tau_derivatives`` of as many states: all factored before anything is written."""
        n, nn = self.eom.n, self.eom.n ** 2
        inertia_bias, factor = self.mass_matrix_bias(), self.cholesky_factor()
        names = ("ddtheta_wrt_theta", "ddtheta_wrt_dtheta", "ddtheta_wrt_tau")
        target = ((lambda l, j: names[j]) if states == 1 else (lambda l, j: shifted("out", (3 * l + j) * nn)))
        body = [f"double inertia[{states * nn}], ddtheta[{states * n}], rest[{states * n}], both[{states * 2 * nn}];",
                "int i, k;"]
        for l in range(states):
            body += [f"{inertia_bias.cname}({shifted('theta', l * n)}, {shifted('dtheta', l * n)}, params, "
                     f"{shifted('inertia', l * nn)}, {shifted('rest', l * n)});",
                     f"if ({factor.cname}({shifted('inertia', l * nn)})) return 1;"]
        for l in range(states):
            body += self.inverse_and_acceleration(shifted("inertia", l * nn), target(l, 2), shifted("tau", l * n),
                                                  shifted("rest", l * n), shifted("ddtheta", l * n))
        body.append(f"{tau_derivatives.cname}(theta, dtheta, ddtheta, params, both);")
        products = self.negated_products()
        for l in range(states):
            wrt_theta, wrt_dtheta, inverted = (target(l, j) for j in range(3))
            body.append(f"{products.cname}({inverted}, {shifted('both', l * 2 * nn)}, {wrt_theta}, {wrt_dtheta});")
        return body + ["return 0;"]

    def inverse_and_acceleration(self, factored, inverted, tau, rest, ddtheta):
        """The lines that write I⁻¹ from the factor into ``inverted``, then θ̈ = I⁻¹ (τ - bias),
        the bias in ``rest``, returning 1 where θ̈ is not finite (``overflowed``; I⁻¹ is
        written then, the other outputs not)."""
        n = self.eom.n
        return [f"{self.cholesky_inverse().cname}({factored}, {inverted});",
                f"for (k = 0; k < {n}; ++k) {rest}[k] = {tau}[k] - {rest}[k];",
                f"for (i = 0; i < {n}; ++i) {{  /* the forward dynamics: I^-1 (tau - bias) */",
                "    double s = 0.0;",
                f"    for (k = 0; k < {n}; ++k) s += {inverted}[k * {n} + i] * {rest}[k];",
                f"    {ddtheta}[i] = s;", "}", *overflowed(ddtheta, n)]

    def shared_forward_body(self, early, late, kernels):
        """The lines of the forward dynamics' derivatives of one state on ``shared_primal``'s
        passes: I, the bias and what of the sweeps' primal pass does not read θ̈; the factor,
        I⁻¹ and θ̈; the rest of the primal pass; the sweeps' kernels; the products."""
        n, nn = self.eom.n, self.eom.n ** 2
        body = [f"sd_vec P[{late.size}];",
                f"double inertia[{nn}], ddtheta[{n}], rest[{n}], both[{2 * nn}], kept[{max(early.kept, 1)}];",
                "int i, k;",
                f"{early.cname}(theta, dtheta, params, P, kept, inertia, rest);",
                f"if ({self.cholesky_factor().cname}(inertia)) return 1;"]
        body += self.inverse_and_acceleration("inertia", "ddtheta_wrt_tau", "tau", "rest", "ddtheta")
        return body + [f"{late.cname}(theta, dtheta, ddtheta, params, kept, P);", f"{kernels.cname}(P, both);",
                       f"{self.negated_products().cname}(ddtheta_wrt_tau, both, ddtheta_wrt_theta, ddtheta_wrt_dtheta);",
                       "return 0;"]

    def shared_primal(self, paired):
        """(early, late): I, the bias and the primal pass of the sweeps in pairs ``paired`` (P
        at θ̈) as one expression through CasADi's cse, cut by ``split_by_input`` at what reads
        θ̈: NAME_forward_primal_early(theta, dtheta, params, P, kept, I, b) writes the entries
        of P that do not read θ̈, the values the rest reads (kept; ``early.kept`` of them), I
        and the bias; NAME_forward_primal_late(theta, dtheta, ddtheta, params, kept, P) the
        rest of P (``late.size`` pairs), once θ̈ = I⁻¹ (τ - bias) is known. The sines, the
        rotations and the velocities are computed once: the Panda's I and bias took 1229
        operations and the primal pass 1524, these 1703 and 713 with 97 kept (the xArm7's
        1774 + 1789 against 2232 + 934, 122 kept). With AVX the kernels are compiled for
        them even where the inverse derivatives take the straight-line code: the xArm7's
        straight-line ∂τ/∂x (the analytical recursions, fewer operations than its sweeps in
        pairs) took 604 ns alone against 663 for the sweeps in pairs at -O3 -march=native,
        but within its forward derivatives 1515-1529 ns against 1009-1058."""
        eom, plan, n = self.eom, paired.plan, self.eom.n
        cname = f"{self.name}_forward_primal"
        if f"{cname}_early" in self.functions:
            return self.functions[f"{cname}_early"], self.functions[f"{cname}_late"]
        function = ca.Function("f", [eom.theta, eom.dtheta, eom.ddtheta, eom.params], ca.cse(
            [ca.densify(e) for e in (self.expression("I"), self.expression("bias"), ca.vertcat(plan.primal,
                                                                                               viscous(eom)))]))
        (inertia, bias, early), (kept, stand_ins), (_, _, late) = split_by_input(function, 2)
        ordered = lambda entries: ca.vertcat(*(value for _, value in sorted(entries, key=lambda e: e[0])))
        first = self.primal_part(f"{cname}_early", ("theta", "dtheta", "params"), [eom.theta, eom.dtheta, eom.params],
                                 ("P", "kept", "I", "b"), [ordered(early), kept, ordered(inertia), ordered(bias)],
                                 [at for at, _ in early], plan,
                                 "the entries of the sweeps' P that do not read ddtheta, what the rest reads, I, the bias")
        second = self.primal_part(f"{cname}_late", ("theta", "dtheta", "ddtheta", "params", "kept"),
                                  [eom.theta, eom.dtheta, eom.ddtheta, eom.params, stand_ins], ("P",),
                                  [ordered(late)], [at for at, _ in late], plan, "the rest of the sweeps' P, at ddtheta")
        first.kept, second.size = kept.numel(), plan.P.numel() + n
        for piece in paired.pieces[1:]:
            piece.guard = SWEEP_LANES
        return first, second

    def primal_part(self, cname, inputs, symbols, outputs, expressions, places, plan, note):
        """A static function of one body writing ``expressions`` to ``outputs``, the first of
        which holds entries ``places`` of the sweeps' P of ``plan``, as pairs; compiled for
        size without AVX (SD_COMPACT). One body and P first: the xArm7's forward derivatives
        took 1440-1465 ns at -O2 so, 1720-1760 with I, the bias and what is kept first, 1540
        with the early pass in static parts (Statements.chunked), 1790-1850 not compiled for
        size (docs/derivatives.md, "The forward derivatives' shared primal pass")."""
        code = Statements(ca.Function("f", symbols, [ca.densify(e) for e in expressions]), inputs, outputs,
                          self.joints, self.params)
        row = re.compile(r"^P\[(\d+)\] = ")
        texts = paired_primal([row.sub(lambda m: f"P[{places[int(m[1])]}] = ", text) for text, *_ in code.statements],
                              plan.P.numel(), plan.seconds)
        code.statements = [(text, *rest) for text, (_, *rest) in zip(texts, code.statements)]
        args = [f"const double *{x}" for x in inputs] + [f"{'sd_vec' if x == 'P' else 'double'} *{x}" for x in outputs]
        return self.add(CFunction(cname, args, code.local_body() + ["return 0;"], note, code.operations, 0,
                                  exported=False, attribute="SD_COMPACT\n", guard=SWEEP_LANES))

    def negated_products(self):
        """X = -M D and V = -M E for n x n M, D and E = D + n² (column-major): ∂θ̈/∂x = -I⁻¹ ∂τ/∂x
        for both x, 4n³ operations. From 2 to ``PAIRED_ROWS_UP_TO`` joints each column's rows are
        pairs of doubles (sd_vec) held in registers over the sum, the loads of M's column shared
        by X and V: GCC -O2 vectorises no loop that needs an epilogue (n odd), and the loops
        below took 300 ns of the 7-joint arms' forward derivatives at -O2 (docs/derivatives.md)."""
        cname, n = f"{self.name}_negated_products", self.eom.n
        if cname not in self.functions:
            loops = [f"for (j = 0; j < {n}; ++j) {{  /* column j of each */",
                     f"    for (i = 0; i < {n}; ++i) {{",
                     f"        X[j * {n} + i] = 0.0;",
                     f"        V[j * {n} + i] = 0.0;",
                     "    }",
                     f"    for (k = 0; k < {n}; ++k) {{",
                     f"        const double x = D[j * {n} + k], v = D[{n * n} + j * {n} + k];",
                     f"        const double *column = M + k * {n};",
                     f"        for (i = 0; i < {n}; ++i) {{",
                     f"            X[j * {n} + i] -= column[i] * x;",
                     f"            V[j * {n} + i] -= column[i] * v;",
                     "        }", "    }", "}"]
            body = ["int i, j, k;"]
            if 2 <= n <= PAIRED_ROWS_UP_TO:
                body = (["int j, k;", "#if SD_LANES == 2"] + self.paired_rows() + ["#else", "int i;"] + loops
                        + ["#endif"])
            else:
                body += loops
            self.add(CFunction(cname, ["const double *M", "const double *D", "double *X", "double *V"],
                               body + ["return 0;"], "X <- -M D, V <- -M (D + NDOF*NDOF), NDOF*NDOF each, "
                               "column-major", 4 * n ** 3, 2 * n * n, exported=False))
        return self.functions[cname]

    def paired_rows(self):
        """The lines of negated_products on sd_vec pairs of rows (and a last row alone for odd n)."""
        n = self.eom.n
        pairs, odd = range(n // 2), n % 2
        zero = "{0.0, 0.0}"
        stores = [f"X[j * {n} + {2 * r + h}] = x{r}[{h}]; V[j * {n} + {2 * r + h}] = v{r}[{h}];"
                  for r in pairs for h in (0, 1)]
        return ([f"for (j = 0; j < {n}; ++j) {{",
                 f"    const double *d = D + j * {n}, *e = D + {n * n} + j * {n};",
                 "    sd_vec " + ", ".join(f"x{r} = {zero}, v{r} = {zero}" for r in pairs) + ";"]
                + ([f"    double x{n // 2} = 0.0, v{n // 2} = 0.0;"] if odd else [])
                + [f"    for (k = 0; k < {n}; ++k) {{",
                   f"        const double *m = M + k * {n};",
                   "        const sd_vec dk = {d[k], d[k]}, ek = {e[k], e[k]};"]
                + [f"        const sd_vec m{r} = {{m[{2 * r}], m[{2 * r + 1}]}};" for r in pairs]
                + [f"        x{r} -= m{r} * dk; v{r} -= m{r} * ek;" for r in pairs]
                + ([f"        x{n // 2} -= m[{n - 1}] * d[k]; v{n // 2} -= m[{n - 1}] * e[k];"] if odd else [])
                + ["    }"] + [f"    {line}" for line in stores]
                + ([f"    X[j * {n} + {n - 1}] = x{n // 2}; V[j * {n} + {n - 1}] = v{n // 2};"] if odd else [])
                + ["}"])

    def cholesky_inverse(self):
        """B = A⁻¹ = L⁻ᵀ L⁻¹ (all n x n entries, column-major) from L in A's lower triangle
        (cholesky_factor's, 1/L_jj on the diagonal): L⁻¹ into B's lower triangle column by
        column, by multiplications only, then each B_ij = Σ_k≥i L⁻¹_ki L⁻¹_kj
        (i ≥ j) in place, row i before the rows below it are read: n³/2 operations. Up to
        ``UNROLLED_UP_TO`` joints the same sums unrolled (``unrolled_inverse``)."""
        cname, n = f"{self.name}_cholesky_inverse", self.eom.n
        if cname not in self.functions:
            at, inv = column_major("A", n), column_major("B", n)
            body = self.unrolled_inverse() if n <= UNROLLED_UP_TO else ["int i, j, k;",
                    f"for (j = 0; j < {n}; ++j) {{  /* L^-1, column j: L x = e_j */",
                    f"    {inv('j', 'j')} = {at('j', 'j')};",
                    f"    for (i = j + 1; i < {n}; ++i) {{",
                    "        double s = 0.0;",
                    f"        for (k = j; k < i; ++k) s -= {at('i', 'k')} * {inv('k', 'j')};",
                    f"        {inv('i', 'j')} = s * {at('i', 'i')};",
                    "    }", "}",
                    f"for (i = 0; i < {n}; ++i)  /* (L^-T L^-1)_ij for j <= i, rows top down */",
                    "    for (j = 0; j <= i; ++j) {",
                    "        double s = 0.0;",
                    f"        for (k = i; k < {n}; ++k) s += {inv('k', 'i')} * {inv('k', 'j')};",
                    f"        {inv('i', 'j')} = s;",
                    "    }",
                    f"for (j = 0; j < {n}; ++j)",
                    f"    for (i = 0; i < j; ++i) {inv('i', 'j')} = {inv('j', 'i')};"]
            self.add(CFunction(cname, ["const double *A", "double *B"], body + ["return 0;"],
                               "B <- (L Lt)^-1, L in A's lower triangle", n ** 3 // 2, n * n, exported=False))
        return self.functions[cname]

    def unrolled_inverse(self):
        """The lines of cholesky_inverse for known n, its sums written out in their order: the
        loops' trip counts change with every row and column, and at -O2 the Panda's inverse
        took 100 ns by them, 32 so. L⁻¹ in locals (u_i_j), B written last: stores
        through B would make the compiler reload A, which it cannot know B does not overlap."""
        n = self.eom.n
        at, out, inv = column_major("A", n), column_major("B", n), (lambda i, j: f"u{i}_{j}")
        lines = []
        for j in range(n):
            lines.append(f"const double {inv(j, j)} = {at(j, j)};")
            for i in range(j + 1, n):
                terms = " - ".join(f"{at(i, k)} * {inv(k, j)}" for k in range(j, i))
                lines.append(f"const double {inv(i, j)} = (-{terms}) * {at(i, i)};")
        for i in range(n):
            for j in range(i + 1):
                total = " + ".join(f"{inv(k, i)} * {inv(k, j)}" for k in range(i, n))
                lines.append(f"{out(i, j)} = {total};" if i == j else f"{out(i, j)} = {out(j, i)} = {total};")
        return lines

    def cholesky(self):
        """x <- A⁻¹ x by A = L Lᵀ, L over A's lower triangle: n³/3 + 2n² operations."""
        cname, n = f"{self.name}_cholesky_solve", self.eom.n
        if cname not in self.functions:
            factor, apply = self.cholesky_factor(), self.cholesky_apply()
            body = [f"if ({factor.cname}(A)) return 1;", f"{apply.cname}(A, x);", "return 0;"]
            note = "x <- A^-1 x for symmetric positive definite A; 1 if A is not"
            self.add(CFunction(cname, ["double *A", "double *x"], body, note,
                               factor.operations + apply.operations, n, exported=False))
        return self.functions[cname]

    def cholesky_factor(self):
        """A's lower triangle <- L with A = L Lᵀ (n³/3 operations), but 1/L_jj on the diagonal:
        L_jj only ever divides, so each pivot takes one division, not one per entry below it
        (the Panda's factor and inverse took 49 divisions, 7 with this); 1 if A is not positive
        definite. Up to ``UNROLLED_UP_TO`` joints its sums unrolled, in the loops' order."""
        cname, n = f"{self.name}_cholesky_factor", self.eom.n
        if cname not in self.functions:
            at = column_major("A", n)
            body = self.unrolled_factor() if n <= UNROLLED_UP_TO else ["int i, j, k;",
                    f"for (j = 0; j < {n}; ++j) {{",
                    f"    double d = {at('j', 'j')};",
                    f"    for (k = 0; k < j; ++k) d -= {at('j', 'k')} * {at('j', 'k')};",
                    "    if (!(d > 0.0)) return 1;",
                    "    d = 1.0 / sqrt(d);",
                    f"    {at('j', 'j')} = d;",
                    f"    for (i = j + 1; i < {n}; ++i) {{",
                    f"        double s = {at('i', 'j')};",
                    f"        for (k = 0; k < j; ++k) s -= {at('i', 'k')} * {at('j', 'k')};",
                    f"        {at('i', 'j')} = s * d;",
                    "    }", "}"]
            note = ("L Lt = A into A's lower triangle, 1/L_jj on its diagonal, for symmetric positive definite A; "
                    "1 if A is not")
            self.add(CFunction(cname, ["double *A"], body + ["return 0;"], note, n ** 3 // 3, n * n, exported=False))
        return self.functions[cname]

    def unrolled_factor(self):
        """The lines of cholesky_factor for known n: each pivot tested before the column below
        it is written (only A, a local copy of I in the callers, is written before a return 1)."""
        n = self.eom.n
        at = column_major("A", n)
        lines = ["double d;"]
        for j in range(n):
            lines += [f"d = {' - '.join([at(j, j)] + [f'{at(j, k)} * {at(j, k)}' for k in range(j)])};",
                      "if (!(d > 0.0)) return 1;",
                      f"{at(j, j)} = d = 1.0 / sqrt(d);"]
            lines += [f"{at(i, j)} = ({' - '.join([at(i, j)] + [f'{at(i, k)} * {at(j, k)}' for k in range(j)])}) * d;"
                      for i in range(j + 1, n)]
        return lines

    def cholesky_apply(self):
        """x <- (L Lᵀ)⁻¹ x, L from cholesky_factor in A's lower triangle: 2n² operations."""
        cname, n = f"{self.name}_cholesky_apply", self.eom.n
        if cname not in self.functions:
            columns = self.cholesky_apply_columns()
            self.add(CFunction(cname, ["const double *A", "double *x"], [f"return {columns.cname}(A, x, 1);"],
                               "x <- (L Lt)^-1 x, L in A's lower triangle", 2 * n * n, n, exported=False))
        return self.functions[cname]

    def cholesky_apply_columns(self):
        """X <- (L Lᵀ)⁻¹ X for the ``count`` columns of X (n x count, column-major), row by row
        across the columns, multiplying by cholesky_factor's 1/L_ii: the columns' substitutions are
        independent, so they overlap where one column's chain would wait."""
        cname, n = f"{self.name}_cholesky_apply_columns", self.eom.n
        if cname not in self.functions:
            at = column_major("A", n)
            body = ["int i, k, c;",
                    f"for (i = 0; i < {n}; ++i) {{  /* L Y = X */",
                    f"    const double r = {at('i', 'i')};",
                    "    for (c = 0; c < count; ++c) {",
                    f"        double *x = X + c * {n}, s = x[i];",
                    f"        for (k = 0; k < i; ++k) s -= {at('i', 'k')} * x[k];",
                    "        x[i] = s * r;", "    }", "}",
                    f"for (i = {n - 1}; i >= 0; --i) {{  /* L^T X = Y */",
                    f"    const double r = {at('i', 'i')};",
                    "    for (c = 0; c < count; ++c) {",
                    f"        double *x = X + c * {n}, s = x[i];",
                    f"        for (k = i + 1; k < {n}; ++k) s -= {at('k', 'i')} * x[k];",
                    "        x[i] = s * r;", "    }", "}",
                    "return 0;"]
            self.add(CFunction(cname, ["const double *A", "double *X", "int count"], body,
                               "X <- (L Lt)^-1 X for count columns, L in A's lower triangle", 2 * n * n, n,
                               exported=False))
        return self.functions[cname]


def overflowed(x, n):
    """The lines that return 1 where an entry of θ̈ (the n doubles of ``x``) is not finite: a
    positive definite I so near singular (a link of 1e-300 kg) that I⁻¹ (τ - bias) overflows."""
    return [f"for (k = 0; k < {n}; ++k)", f"    if (!(fabs({x}[k]) <= DBL_MAX)) return 1;"]


def split_by_input(function, late):
    """An SX ``function``'s work cut in two: what reads its input ``late`` (directly or
    through other work) and the rest, which can run before ``late`` is known. Returns (early,
    (kept, stand_ins), latecomers): per output the (nonzero, SX) pairs of each side, and the
    early values that the late side reads (a column) with the symbols that stand for them
    there; the late side reads the other inputs as they are."""
    inputs = [function.sx_in(k) for k in range(function.n_in())]
    slots, kept, stand_ins, standing = {}, [], [], {}
    early, latecomers = ([[] for _ in range(function.n_out())] for _ in range(2))

    def stand_in(value, is_late, at):
        if is_late or at is None:   # inputs and constants are read in place
            return value
        if at not in standing:
            standing[at] = ca.SX.sym(f"kept_{len(kept)}")
            kept.append(value)
            stand_ins.append(standing[at])
        return standing[at]

    for k in range(function.n_instructions()):
        op, args, out = function.instruction_id(k), function.instruction_input(k), function.instruction_output(k)
        if op == ca.OP_INPUT:
            slots[out[0]] = (inputs[args[0]].nz[args[1]], args[0] == late, None)
        elif op == ca.OP_CONST:
            slots[out[0]] = (ca.SX(function.instruction_constant(k)), False, None)
        elif op == ca.OP_OUTPUT:
            value, is_late, _ = slots[args[0]]
            (latecomers if is_late else early)[out[0]].append((out[1], value))
        else:
            operands = [slots[a] for a in args]
            is_late = any(o[1] for o in operands)
            x = [stand_in(*o) if is_late else o[0] for o in operands]
            slots[out[0]] = (ca.SX.unary(op, *x) if len(x) == 1 else ca.SX.binary(op, *x), is_late, k)
    column = lambda values: ca.vertcat(*values) if values else ca.SX(0, 1)
    return early, (column(kept), column(stand_ins)), latecomers


def dispatcher(cname, branches, otherwise, note, code=None):
    """A static function that returns the first of ``branches`` ((preprocessor condition,
    CFunction) pairs) whose condition holds, else ``otherwise``, on the same arguments."""
    call = f"({', '.join(helper_inputs(otherwise))}, out);"
    body = [line for k, (condition, function) in enumerate(branches)
            for line in (f"#{'el' if k else ''}if {condition}", f"return {function.cname}{call}")]
    return CFunction(cname, otherwise.args, body + ["#else", f"return {otherwise.cname}{call}", "#endif"], note,
                     otherwise.operations, otherwise.size, max(f.work for _, f in branches + [(None, otherwise)]),
                     exported=False, code=code)


def into_rows(lines, rows):
    """The body lines of a kernel of the tangent sweeps, its output j written to out[rows[j]]."""
    return [re.sub(r"^out\[(\d+)\]", lambda m: f"out[{rows[int(m[1])]}]", line) for line in lines]


def emitted_where(sweeps, condition):
    """The preprocessor condition of a function of ``Unit.swept`` and of its primal pass and kernels."""
    for function in [sweeps] + sweeps.pieces:
        function.guard = condition


def guarded(*conditions):
    """The preprocessor condition that all of ``conditions`` (those not empty) hold."""
    return " && ".join(f"({c})" if " " in c else c for c in conditions if c)


def column_major(array, n):
    """C for entry (row, col) of an n x n column-major array."""
    return lambda row, col: f"{array}[{col} * {n} + {row}]"


def outputs(function):
    """The output arguments of a C function: those not const."""
    return [a for a in function.args if a.startswith("double *")]


def power(link, at, moment, force=None):
    """C for the twist link[at..at+5] on the wrench (moment, force): its spin . moment + slide
    . force (without force, the first part only)."""
    return " + ".join([f"{link}[{at + r}] * {moment}[{r}]" for r in range(3)]
                      + [f"{link}[{at + 3 + r}] * {force}[{r}]" for r in range(3) if force])


def columns(cname, inputs, output, note, helper, n):
    """An n x n matrix M column by column: column k = helper(..., v = e_k)."""
    call = ", ".join("unit" if x == "v" else x for x in helper_inputs(helper)) + f", {output} + k * {n}"
    body = [f"double unit[{n}];", "int k;",
            f"for (k = 0; k < {n}; ++k) unit[k] = 0.0;",
            f"for (k = 0; k < {n}; ++k) {{",
            "    unit[k] = 1.0;",
            f"    {helper.cname}({call});",
            "    unit[k] = 0.0;", "}", "return 0;"]
    args = [f"const double *{x}" for x in inputs] + [f"double *{output}"]
    return CFunction(cname, args, body, f"{note}; column by column", n * helper.operations, n * n,
                     n + helper.work)


def shifted(pointer, offset):
    """A C pointer ``offset`` doubles on."""
    return f"({pointer} + {offset})" if offset else pointer


def helper_inputs(function):
    return [arg.split("*")[-1] for arg in function.args[:-1]]


def stacked_function(function, n, computed_by=None):
    """NAME_<f>_stacked(inputs..., out): ``function``'s n x n outputs one after the other in
    out; by a call of ``function``, or of ``computed_by``, which fills out so itself."""
    count = len(outputs(function))
    inputs = [a.split("*")[-1] for a in function.args[:-count]]
    call = (f"{computed_by.cname}({', '.join(inputs)}, out)" if computed_by else
            f"{function.cname}({', '.join(inputs + [f'out + {k * n * n}' for k in range(count)])})")
    return CFunction(f"{function.cname}_stacked", function.args[:-count] + ["double *out"], [f"return {call};"],
                     f"{function.cname} with its outputs one after the other in out ({count}*NDOF*NDOF)",
                     function.operations, count * n * n, function.work, computed_by=computed_by)


def batch_function(name, n, single, lanes=None):
    """NAME_f_batch(count, ...): ``single`` for ``count`` states stored one after the other,
    two at a time by ``lanes`` (lanes_function) where the C has lanes."""
    inputs, output = helper_inputs(single), single.args[-1].split("*")[-1]
    args = ", ".join(x if x == "params" else f"{x} + (long)k * {n}" for x in inputs)
    body = ["int k = 0, status;"]
    if lanes is not None:   # a pair that fails leaves k there: the states run one by one, as without lanes
        body += [f"#if {lanes.guard}", f"while (k + 1 < count && {lanes.cname}({args}, {output} + (long)k * {single.size}) == 0)",
                 "    k += 2;", "#endif"]
    body += ["for (; k < count; ++k) {",
             f"    status = {single.cname}({args}, {output} + (long)k * {single.size});",
             "    if (status != 0) return status;", "}", "return 0;"]
    return CFunction(f"{single.cname}_batch", ["int count"] + single.args, body,
                     f"{single.cname} for count states, params shared", single.operations,
                     single.size, single.work)


def lanes_function(function, n, condition=LANES):
    """NAME_f_lanes: ``function`` on two states at once (see lanes.py), or None where it is
    not straight-line arithmetic."""
    code = lanes_code(function, n)
    if code is None:
        return None
    parts, body = code
    return CFunction(lanes_name(function), function.args, body + ["return 0;"],
                     f"{function.cname} on two states at once, one after the other in each array",
                     function.operations, 2 * function.size, 2 * function.work, exported=False, parts=parts,
                     guard=condition)


def planes_batch_function(stacked, n, count, lanes=None):
    """NAME_<f>_planes_batch(states, inputs..., params, planes): ``stacked``'s ``count``
    matrices for each state, in numpy's layout: planes[j] holds matrix j of every state, each
    row-major, so that each is one C-order (states, n, n) array (eom.compile()'s, new or the
    caller's out=). Two states at a time by ``lanes`` where the C has lanes."""
    inputs, size = helper_inputs(stacked), count * n * n
    args = ", ".join(x if x == "params" else f"{x} + (long)k * {n}" for x in inputs)
    body = [f"double m[{2 * size}];", "int k, got, l, j, r, c, status;",
            "for (k = 0; k < states; k += got) {", "    got = 1;"]
    if lanes is not None:
        body += [f"#if {lanes.guard}", f"    if (k + 1 < states && {lanes.cname}({args}, m) == 0)", "        got = 2;",
                 "    else", "#endif"]
    body += ["    {", f"        status = {stacked.cname}({args}, m);", "        if (status != 0) return status;",
             "    }",
             "    for (l = 0; l < got; ++l)",
             f"        for (j = 0; j < {count}; ++j)",
             f"            for (r = 0; r < {n}; ++r)",
             f"                for (c = 0; c < {n}; ++c)",
             f"                    planes[j][((long)(k + l) * {n} + r) * {n} + c] = m[l * {size} + j * {n * n} + c * {n} + r];",
             "}", "return 0;"]
    return CFunction(f"{stacked.cname[:-len('_stacked')]}_planes_batch",
                     ["int states"] + stacked.args[:-1] + ["double *const *planes"], body,
                     f"{stacked.cname} for states states, params shared, as {count} arrays (states, NDOF, NDOF) "
                     "at planes[0..], each row-major", stacked.operations, size,
                     2 * size + (2 if lanes else 1) * stacked.work)


def joint_identifiers(chain):
    """Each joint's name as the tail of a C identifier (see ``identifiers``)."""
    return identifiers([joint.name for joint in chain.joints])


def identifiers(names):
    """Names as tails of C identifiers: ASCII letters, digits and single _ only (any run of
    other characters and underscores becomes one _, since __ is reserved in C++), cut to 40
    characters so that identifiers built on them differ within the 63 a C99 compiler must tell
    apart, and made unique among themselves (_k, k the 1-based position)."""
    out = []
    for k, name in enumerate(names):
        text = re.sub(r"[^0-9A-Za-z]+", "_", name).strip("_")[:40] or "f"
        others = (f"{text[:32]}_{k + 1}" + (f"_{m}" if m else "") for m in itertools.count())
        out.append(next(x for x in itertools.chain([text], others) if x not in out))
    return out


def clash(identifier):
    """The error of two things of the generated C named alike: only frames' names can do it."""
    return SerialdynError(f"frames: two of the frames asked for give the C identifier {identifier}; expected "
                          "frames whose names differ in C, also after the suffixes _batch, _WORK, _partK (see "
                          "docs/c-code.md)")


def distinct_identifiers(unit):
    """Every function, static part and _WORK macro of the unit named differently."""
    seen = set()
    for function in unit.functions.values():
        names = [function.cname] + re.findall(r"static void (\w+)\(", function.parts)
        names += [f"{function.cname}_WORK"] if function.exported else []
        for identifier in names:
            if identifier in seen:
                raise clash(identifier)
            seen.add(identifier)


def frame_identifiers(eom, frames):
    """{frame name: C identifier} for the frames asked for, each a frame of the chain."""
    if isinstance(frames, str) or not isinstance(frames, (list, tuple)):
        raise SerialdynError(f"frames: {describe(frames)} is not a list; expected names from eom.frames")
    for frame in frames:
        eom.chain.frame(frame)
    chosen = list(dict.fromkeys(frames))
    return dict(zip(chosen, identifiers(chosen)))


def frame_label(frame, identifier):
    """The frame as a comment names it: its identifier, and its own name where that differs
    (a name outside C's identifiers, such as 'münchen', whose identifier is f_...), escaped."""
    return f"frame {identifier}" if frame == identifier else comment(f"frame {identifier} ({frame!r} in the chain)")


def parameter_identifiers(eom):
    """The parameter names, which become C identifiers (p_<name>, NAME_PARAM_<name>) as they are."""
    for k, name in enumerate(eom.param_names):
        if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name):
            raise SerialdynError(f"params[{k}]: {describe(name)} is not a C identifier; expected ASCII "
                                 "letters, digits and _, not starting with a digit")
    return eom.param_names


def provenance(unit):
    """The comment opening both files: where the code comes from and what each function costs."""
    from .. import __version__

    eom, exported = unit.eom, [f for f in unit.functions.values() if f.exported]
    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    day = (datetime.datetime.fromtimestamp(int(epoch), datetime.timezone.utc).date() if epoch
           else datetime.date.today())
    width = max(len(f.cname) for f in exported)
    lines = [f"{unit.name}: equations of motion of the serial chain '{eom.chain.name}'",
             f"generated by serialdyn {__version__} on {day.isoformat()}",
             f"formulation: {unit.formulation}{', I and C column by column' if unit.loops else ''}",
             f"source: {eom.chain.source or 'built in Python'}",
             "joints, base to tip (theta[0] first):"]
    lines += [f"  {j.name} ({j.kind})" for j in eom.chain.joints]
    lines.append(f"parameters (params[k] in this order): {', '.join(eom.param_names) or 'none'}")
    lines.append("operations per call (CasADi instructions that compute, sines and cosines included):")
    lines += [f"  {f.cname:<{width}}  {f.operations}" for f in exported if not f.cname.endswith("_batch")]
    return "/*\n" + "".join(f" * {comment(line)}\n" for line in lines) + " */\n"


def header_text(unit, stamp):
    name, eom = unit.name, unit.eom
    exported = [f for f in unit.functions.values() if f.exported]
    guard = f"{name.upper()}_H_INCLUDED"
    macros = [f"#define {name}_NDOF {eom.n}", f"#define {name}_NPARAM {len(eom.param_names)}"]
    macros += [f"#define {name}_PARAM_{p} {k}" for k, p in enumerate(eom.param_names)]
    macros += [f"#define {f.cname}_WORK {f.work}" for f in exported if not f.cname.endswith("_batch")]
    if f"{name}_regressor" in unit.functions:
        macros += regressor_macros(name, eom.n)
    if f"{name}_base_regressor" in unit.functions:
        macros += base_macros(name, unit.base)
    declarations = [f"/* {comment(f.note)} */\n{f.prototype()};\n" for f in exported]
    return (stamp + f"#ifndef {guard}\n#define {guard}\n\n#ifdef __cplusplus\nextern \"C\" {{\n#endif\n\n"
            "/* Degrees of freedom, parameters, each parameter's index in params, and the doubles of\n"
            " * work each function keeps in arrays on the stack. */\n"
            + "\n".join(macros) + "\n\n"
            "/* Arrays hold NDOF values (theta, dtheta, ddtheta, tau) or NPARAM (params, which may be\n"
            " * NULL when NPARAM is 0). Outputs must not overlap inputs. Every function returns 0\n"
            " * unless said otherwise. */\n\n"
            + "\n".join(declarations)
            + "\n#ifdef __cplusplus\n}\n#endif\n\n#endif\n")


def comment(text):
    """``text`` as inert content of one line of a C block comment: printable ASCII, every
    other character (line breaks, control characters, non-ASCII) and the backslash (which
    could splice lines) spelled <U+hhhh> (hex), no ?? (which could start a trigraph such as ??/),
    no */ that would end the comment and no /* that -Wcomment warns of."""
    text = "".join(c if " " <= c <= "~" and c != "\\" else f"<U+{ord(c):04X}>" for c in text)
    text = re.sub(r"\?(?=\?)", "<U+003F>", text)
    while "*/" in text or "/*" in text:
        text = text.replace("*/", "* /").replace("/*", "/ *")
    return text


def regressor_macros(name, n):
    """NAME_NREG, the regressor's columns, and NAME_REG_<parameter>, each one's index (M1, MX1, ...)."""
    names = regressor.parameter_names(n, friction=True, armature=True)
    return [f"#define {name}_NREG {len(names)}"] + [f"#define {name}_REG_{p} {k}" for k, p in enumerate(names)]


def base_macros(name, base):
    """NAME_NBASE and NAME_BASE_<name>, each base parameter's index, with its combination of
    standard parameters in a comment (names, numbers and, for exact ones, powers written a1^2)."""
    return [f"#define {name}_NBASE {base.b}"] + [
        f"#define {name}_BASE_{b} {k}   /* {comment(ascii_powers(text))} */"
        for k, (b, text) in enumerate(zip(base.names, base.combinations))]


def ascii_powers(text):
    """"a1² M2" as "a1^2 M2"."""
    superscripts = "⁰¹²³⁴⁵⁶⁷⁸⁹"
    return re.sub(f"[{superscripts}]+", lambda m: "^" + "".join(str(superscripts.index(c)) for c in m.group()), text)


def checked_base(eom, base):
    """``base`` if it is None or base parameters of ``eom``'s regressor, else an error."""
    if base is not None and getattr(getattr(base, "regressor", None), "eom", None) is not eom:
        raise SerialdynError(f"base: {describe(base)} is not base parameters of these equations of motion; "
                             "expected sd.regressor(eom).base")
    return base


def operations(eom, term, formulation="recursive"):
    """Operations per call of the C function that computes ``term`` (None when generate_c
    has none): what a printout's operation count is set beside."""
    suffix = next((s for s, (t, _, _) in FUNCTIONS.items() if t == term), None)
    if suffix is None:
        return None
    return Unit(eom, "sd", formulation, eom.n >= LOOPS_FROM).export(suffix).operations
