"""Standalone C for controllers: NAME.h and NAME.c from an EquationsOfMotion.

Each function is C99 emitted from the instruction list of a CasADi SX Function, one statement
per operation: inputs read in place, constants as literals, the sine and cosine of each joint
computed once and named after the joint (``c_panda_joint2``), each parameter named after itself
(``p_m1``), intermediates in local doubles. GCC's register allocation and alias analysis take
time superlinear in a function's length, so past ``CHUNK`` statements a function becomes
static parts of ``CHUNK`` statements each, which pass the values live across parts in a work
array on the stack. Nothing is allocated, nothing global written; exported symbols start
with NAME, the rest is static.

Formulations: "recursive" (the default) takes each term from the cheapest verified algorithm
(Newton–Euler for τ, h - ½γ and C, composite rigid bodies for I and ∂V/∂θ); "lagrange" from
the Euler–Lagrange expressions of the core (eom.tau, eom.I, ...). Both solve the forward
dynamics I θ̈ = τ - (τ at θ̈ = 0) by a Cholesky factorization written as C loops.

Straight-line I and C grow as n²; with ``loops`` (the default from ``LOOPS_FROM`` joints on)
they become C loops over O(n) straight-line code: I by the composite-rigid-body recursion over
a table of link data (``crba.link_table``), C column by column from C v at unit vectors v (and
I likewise from I v in the "lagrange" formulation). The ABI is described in docs/c-code.md.
"""

import datetime
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path

import casadi as ca

from . import crba, newton_euler
from .errors import SerialdynError, describe
from .numeric import TERMS

FORMULATIONS = ("recursive", "lagrange")
CHUNK = 1000
LOOPS_FROM = 16

# C name suffix -> (term, output argument, what the output holds)
FUNCTIONS = {
    "mass_matrix": ("I", "I", "I(theta), NDOF*NDOF, column-major"),
    "inverse_dynamics": ("tau", "tau", "tau = I ddtheta + h - gamma/2 + dV/dtheta + friction"),
    "gravity": ("gravity", "g", "dV/dtheta"),
    "coriolis": ("coriolis", "c", "h - gamma/2 = C dtheta"),
    "forward_dynamics": ("forward_dynamics", "ddtheta",
                         "ddtheta = I^-1 (tau - h + gamma/2 - dV/dtheta - friction); "
                         "returns 1 if I is not positive definite"),
    "h": ("h", "h", "h = dI/dt dtheta"),
    "gamma": ("gamma", "gamma", "gamma = [d(I dtheta)/dtheta]^T dtheta"),
    "coriolis_matrix": ("C", "C", "C (Christoffel), NDOF*NDOF, column-major: C dtheta = h - gamma/2"),
    "friction": ("friction", "friction", "b dtheta + f sign(dtheta)"),
    "kinetic_energy": ("T", "T", "T, one value"),
    "potential_energy": ("V", "V", "V, one value"),
}

# Terms that only the generated code needs: their inputs and what they are.
HELPERS = {
    "link_table": (("theta",), f"per link the {crba.LINK_TABLE} numbers of crba.link_table"),
    "inertia_times": (("theta", "v"), "I(theta) v"),
    "coriolis_matrix_times": (("theta", "dtheta", "v"), "C(theta, dtheta) v"),
}
RECURSIVE = {
    "I": lambda eom, v: crba.mass_matrix(eom.chain, eom.theta),
    "tau": lambda eom, v: newton_euler.tau(eom.chain, eom.theta, eom.dtheta, eom.ddtheta),
    "gravity": lambda eom, v: crba.gravity(eom.chain, eom.theta),
    "coriolis": lambda eom, v: newton_euler.coriolis(eom.chain, eom.theta, eom.dtheta),
    "C": lambda eom, v: newton_euler.coriolis_matrix(eom.chain, eom.theta, eom.dtheta),
    "link_table": lambda eom, v: crba.link_table(eom.chain, eom.theta),
    "coriolis_matrix_times": lambda eom, v: newton_euler.coriolis_matrix_times(eom.chain, eom.theta, eom.dtheta, v),
}
LAGRANGE = {
    "inertia_times": lambda eom, v: ca.jtimes(eom.p, eom.dtheta, v),   # ∂(I θ̇)/∂θ̇ v
    "coriolis_matrix_times": lambda eom, v: 0.5 * ca.jtimes(eom.coriolis, eom.dtheta, v),
}
_IDENTIFIER = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def generate_c(eom, directory, name, formulation="recursive", functions=None, batch=False, loops=None):
    """Write ``directory``/NAME.h and NAME.c; return their paths (header first).

    formulation: "recursive" or "lagrange" (see the module docstring). functions: a subset of
    ``FUNCTIONS`` ("mass_matrix", "inverse_dynamics", ...), all by default; those a function
    calls come along. batch: also emit NAME_<function>_batch(int count, ...), looping over
    ``count`` states stored one after the other (C-order arrays of shape (count, n)), params
    shared. loops: I and C column by column (default: from LOOPS_FROM joints on).
    """
    from .lagrange import EquationsOfMotion

    if not isinstance(eom, EquationsOfMotion):
        raise SerialdynError(f"eom: {describe(eom)} is not an EquationsOfMotion; expected sd.derive(chain)")
    if not isinstance(name, str) or not _IDENTIFIER.match(name):
        raise SerialdynError(f"name: {describe(name)} is not a C identifier; expected letters, digits "
                             "and _, not starting with a digit")
    if formulation not in FORMULATIONS:
        raise SerialdynError(f"formulation: {describe(formulation)} is unknown; expected one of {FORMULATIONS}")
    chosen = list(FUNCTIONS) if functions is None else list(functions) if isinstance(functions, (list, tuple)) else None
    unknown = [f for f in chosen or [] if f not in FUNCTIONS]
    if not chosen or unknown:
        raise SerialdynError(f"functions: {describe(functions)} names {unknown or 'nothing'}; "
                             f"expected a list of some of {list(FUNCTIONS)}")
    unit = Unit(eom, name, formulation, eom.n >= LOOPS_FROM if loops is None else bool(loops))
    for suffix in chosen:
        unit.export(suffix)
    if batch:
        for function in [f for f in unit.functions.values() if f.exported]:
            unit.add(batch_function(name, eom.n, function))
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    stamp = provenance(unit)
    header, source = directory / f"{name}.h", directory / f"{name}.c"
    header.write_text(header_text(unit, stamp))
    source.write_text(stamp + f"#include <math.h>\n\n#include \"{name}.h\"\n\n"
                      + "\n".join(f.text() for f in unit.functions.values()))
    return [str(header), str(source)]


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

    def prototype(self):
        return _wrap(("" if self.exported else "static ") + f"int {self.cname}(", self.args, ")")

    def text(self):
        return (self.parts + f"/* {self.note} ({self.operations} operations) */\n" + self.prototype()
                + "\n{\n" + "".join(f"    {line}\n" for line in self.body) + "}\n")


class Unit:
    """The functions of one NAME.c, in emission order (callees first), each emitted once."""

    def __init__(self, eom, name, formulation, loops):
        self.eom, self.name, self.formulation, self.loops = eom, name, formulation, loops
        self.v = ca.SX.sym("v", eom.n)
        self.symbols = {"theta": eom.theta, "dtheta": eom.dtheta, "ddtheta": eom.ddtheta,
                        "tau": eom.tau_in, "params": eom.params, "v": self.v}
        self.joints = joint_identifiers(eom.chain)
        self.functions = {}

    def add(self, function):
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
        term, output, note = FUNCTIONS[suffix]
        inputs = TERMS[term] + ("params",)
        if suffix == "forward_dynamics":
            return self.add(self.forward_dynamics(cname, note))
        if self.loops and suffix == "mass_matrix" and self.formulation == "recursive":
            return self.add(self.composite_columns(cname, note))
        if self.loops and suffix in ("mass_matrix", "coriolis_matrix"):
            helper = self.helper("inertia_times" if term == "I" else "coriolis_matrix_times")
            return self.add(columns(cname, inputs, output, note, helper, self.eom.n))
        return self.add(self.straight(cname, inputs, output, self.expression(term), note))

    def helper(self, term):
        """A static function of the generated code only (see ``HELPERS``)."""
        cname = f"{self.name}_{term}"
        if cname not in self.functions:
            inputs, note = HELPERS[term]
            self.add(self.straight(cname, inputs + ("params",), "out", self.expression(term), note, False))
        return self.functions[cname]

    def straight(self, cname, inputs, output, expression, note, exported=True):
        """Straight-line C of one SX expression: one statement per operation."""
        function = ca.Function(cname, [self.symbols[x] for x in inputs], [ca.densify(expression)])
        code = Statements(function, inputs, output, self.joints, self.eom.param_names)
        args = [f"const double *{x}" for x in inputs] + [f"double *{output}"]
        if len(code.statements) <= CHUNK:
            return CFunction(cname, args, code.local_body() + ["return 0;"], note, code.operations,
                             expression.numel(), exported=exported)
        parts, body, work = code.chunked(cname, args)
        return CFunction(cname, args, body + ["return 0;"], note, code.operations, expression.numel(),
                         work, exported, parts)

    def forward_dynamics(self, cname, note):
        """θ̈ = I⁻¹ (τ - bias) with I from NAME_mass_matrix and the bias from
        NAME_inverse_dynamics at θ̈ = 0 (some operations on zeros, no code of its own)."""
        n = self.eom.n
        mass, bias, solve = self.export("mass_matrix"), self.export("inverse_dynamics"), self.cholesky()
        body = [f"double inertia[{n * n}], zero[{n}];", "int k;",
                f"for (k = 0; k < {n}; ++k) zero[k] = 0.0;",
                f"{mass.cname}(theta, params, inertia);",
                f"{bias.cname}(theta, dtheta, zero, params, ddtheta);",
                f"for (k = 0; k < {n}; ++k) ddtheta[k] = tau[k] - ddtheta[k];",
                f"return {solve.cname}(inertia, ddtheta);"]
        operations = mass.operations + bias.operations + solve.operations + n
        args = [f"const double *{x}" for x in ("theta", "dtheta", "tau", "params")] + ["double *ddtheta"]
        return CFunction(cname, args, body, note, operations, n, n * n + n + max(mass.work, bias.work))

    def composite_columns(self, cname, note):
        """I by the composite-rigid-body recursion as C loops over crba.link_table:

            I_kk = S_k . F + J_k,  then for j = k-1 ... 0:  f <- R_{j+1} f,
            n <- R_{j+1} n + p_{j+1} x f,  I_jk = I_kj = S_j . (n, f),  F = (n, f) = C_k S_k
        """
        n, size = self.eom.n, crba.LINK_TABLE
        table = self.helper("link_table")
        body = [f"double t[{n * size}], f[3], m[3], g[3];", "int j, k, r;",
                f"{table.cname}(theta, params, t);",
                f"for (k = 0; k < {n}; ++k) {{",
                f"    const double *link = t + {size} * k;",
                "    for (r = 0; r < 3; ++r) { m[r] = link[18 + r]; f[r] = link[21 + r]; }",
                f"    I[k * {n} + k] = link[12] * m[0] + link[13] * m[1] + link[14] * m[2]"
                " + link[15] * f[0] + link[16] * f[1] + link[17] * f[2] + link[24];",
                "    for (j = k - 1; j >= 0; --j) {",
                f"        const double *child = t + {size} * (j + 1), *joint = t + {size} * j;",
                "        for (r = 0; r < 3; ++r) g[r] = child[r] * f[0] + child[3 + r] * f[1] + child[6 + r] * f[2];",
                "        for (r = 0; r < 3; ++r) f[r] = child[r] * m[0] + child[3 + r] * m[1] + child[6 + r] * m[2];",
                "        m[0] = f[0] + child[10] * g[2] - child[11] * g[1];",
                "        m[1] = f[1] + child[11] * g[0] - child[9] * g[2];",
                "        m[2] = f[2] + child[9] * g[1] - child[10] * g[0];",
                "        for (r = 0; r < 3; ++r) f[r] = g[r];",
                "        I[k * %d + j] = joint[12] * m[0] + joint[13] * m[1] + joint[14] * m[2]"
                " + joint[15] * f[0] + joint[16] * f[1] + joint[17] * f[2];" % n,
                f"        I[j * {n} + k] = I[k * {n} + j];",
                "    }", "}", "return 0;"]
        operations = table.operations + 12 * n + 53 * n * (n - 1) // 2
        args = ["const double *theta", "const double *params", "double *I"]
        return CFunction(cname, args, body, f"{note}; composite rigid bodies in loops", operations, n * n,
                         n * size + 9 + table.work)

    def cholesky(self):
        """x <- A⁻¹ x by A = L Lᵀ, L over A's lower triangle: n³/3 + 2n² operations."""
        cname, n = f"{self.name}_cholesky_solve", self.eom.n
        if cname not in self.functions:
            def at(row, col):   # column-major
                return f"A[{col} * {n} + {row}]"

            body = ["int i, j, k;",
                    f"for (j = 0; j < {n}; ++j) {{",
                    f"    double d = {at('j', 'j')};",
                    f"    for (k = 0; k < j; ++k) d -= {at('j', 'k')} * {at('j', 'k')};",
                    "    if (!(d > 0.0)) return 1;",
                    "    d = sqrt(d);",
                    f"    {at('j', 'j')} = d;",
                    f"    for (i = j + 1; i < {n}; ++i) {{",
                    f"        double s = {at('i', 'j')};",
                    f"        for (k = 0; k < j; ++k) s -= {at('i', 'k')} * {at('j', 'k')};",
                    f"        {at('i', 'j')} = s / d;",
                    "    }", "}",
                    f"for (i = 0; i < {n}; ++i) {{  /* L y = x */",
                    f"    for (k = 0; k < i; ++k) x[i] -= {at('i', 'k')} * x[k];",
                    f"    x[i] /= {at('i', 'i')};", "}",
                    f"for (i = {n - 1}; i >= 0; --i) {{  /* L^T x = y */",
                    f"    for (k = i + 1; k < {n}; ++k) x[i] -= {at('k', 'i')} * x[k];",
                    f"    x[i] /= {at('i', 'i')};", "}",
                    "return 0;"]
            note = "x <- A^-1 x for symmetric positive definite A; 1 if A is not"
            self.add(CFunction(cname, ["double *A", "double *x"], body, note,
                               n ** 3 // 3 + 2 * n * n, n, exported=False))
        return self.functions[cname]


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


def helper_inputs(function):
    return [arg.split("*")[-1] for arg in function.args[:-1]]


def batch_function(name, n, single):
    """NAME_f_batch(count, ...): ``single`` for ``count`` states stored one after the other."""
    inputs, output = helper_inputs(single), single.args[-1].split("*")[-1]
    args = ", ".join(x if x == "params" else f"{x} + (long)k * {n}" for x in inputs)
    body = ["int k, status;",
            "for (k = 0; k < count; ++k) {",
            f"    status = {single.cname}({args}, {output} + (long)k * {single.size});",
            "    if (status != 0) return status;", "}", "return 0;"]
    return CFunction(f"{single.cname}_batch", ["int count"] + single.args, body,
                     f"{single.cname} for count states, params shared", single.operations,
                     single.size, single.work)


class Statements:
    """An SX Function's instruction list as C statements, one per operation.

    Instruction k writes work slot o from slots i; a computed slot is the local double
    ``w<o>``. Inputs, constants, ±θ_i and each joint's sine and cosine are used in place, the
    last two through locals (``c_joint1``, ``p_m1``) declared only where read. Past ``CHUNK``
    statements the function becomes static parts of ``CHUNK`` statements each: a part keeps
    its slots in locals and passes only the slots live across parts in the work array w, so
    that each part is short and reads little memory (both cost GCC superlinear time).
    """

    def __init__(self, function, inputs, output, joints, params):
        self.inputs, self.output, self.joints, self.params = inputs, output, joints, params
        self.sources = {}       # local -> (C expression, the input it reads, where it is declared)
        self.statements = []    # (text, names of the inputs and locals it reads, slot written, slots read)
        value, angle, reads = {}, {}, {}
        for k in range(function.n_instructions()):
            op, args, out = (function.instruction_id(k), function.instruction_input(k),
                             function.instruction_output(k))
            operands = [value[a] for a in args] if op not in (ca.OP_INPUT, ca.OP_CONST) else []
            if op == ca.OP_INPUT:
                text = self._input(*args)
                value[out[0]], reads[text] = text, {self.inputs[args[0]] if text[-1] == "]" else text}
                if self.inputs[args[0]] == "theta":
                    angle[text] = (args[1], "")
            elif op == ca.OP_CONST:
                value[out[0]] = literal(function.instruction_constant(k))
            elif op == ca.OP_OUTPUT:
                self._emit(f"{output}[{out[1]}] = {operands[0]};", operands, reads, None)
            elif op == ca.OP_NEG and operands[0] in angle:
                joint, sign = angle[operands[0]]
                value[out[0]] = f"(-{operands[0]})"
                angle[value[out[0]]], reads[value[out[0]]] = (joint, "" if sign else "-"), reads[operands[0]]
            elif op in (ca.OP_SIN, ca.OP_COS) and operands[0] in angle:
                value[out[0]] = self._trig(op, *angle[operands[0]], reads)
            else:
                self._emit(f"w{out[0]} = {_OPERATIONS[op].format(*operands)};", operands, reads, out[0])
                value[out[0]] = f"w{out[0]}"
                reads[value[out[0]]] = {out[0]}
        self.size = function.sz_w()

    @property
    def operations(self):
        """Arithmetic per call: the computed statements and the joints' sines and cosines."""
        _, used, _ = self._gather(self.statements)
        return (sum(1 for s in self.statements if s[2] is not None)
                + sum(1 for local in used if local[:2] in ("c_", "s_")))

    def local_body(self):
        """The whole function in one body: its locals, then the statements."""
        return self._part(self.statements, {}, set(), set())

    def chunked(self, cname, args):
        """(the static parts, the body that calls them, doubles of work): the body computes
        the joints' cos and sin into w once, then runs the parts on w in turn."""
        _, used, _ = self._gather(self.statements)
        table = {local: self.size + k for k, local in enumerate(x for x in used if x[:2] in ("c_", "s_"))}
        count = -(-len(self.statements) // CHUNK)
        chunks = [self.statements[k * len(self.statements) // count:(k + 1) * len(self.statements) // count]
                  for k in range(count)]
        live, ends = set(), []      # slots a later part reads before writing them
        for chunk in reversed(chunks):
            ends.append(live)
            live = self._live_in(chunk) | (live - {s[2] for s in chunk})
        names = [a.split("*")[-1] for a in args]
        parts, body = [], [f"double w[{self.size + len(table)}];"]
        body += [f"w[{slot}] = {self.sources[local][0]};  /* {local} */" for local, slot in table.items()]
        for k, (chunk, live_out) in enumerate(zip(chunks, reversed(ends))):
            part = f"{cname}_part{k}"
            lines = self._part(chunk, table, self._live_in(chunk), live_out)
            parts.append(_wrap(f"static void {part}(", args + ["double *w"], ")") + "\n{\n"
                         + "".join(f"    {line}\n" for line in lines) + "}\n\n")
            body.append(f"{part}({', '.join(names + ['w'])});")
        return "".join(parts), body, self.size + len(table)

    def _part(self, statements, table, live_in, live_out):
        """Locals (trig from ``table`` in w), loads of ``live_in``, statements, stores of
        ``live_out`` slots they write."""
        texts, used, read = self._gather(statements)
        slots = sorted({x for _, _, slot, reads in statements for x in (slot, *reads) if x is not None})
        written = {slot for _, _, slot, _ in statements if slot is not None}
        lines = [f"const double {local} = " + (f"w[{table[local]}];" if local in table else f"{self.sources[local][0]};")
                 for local in used]
        lines += ["double " + ", ".join(f"w{x}" for x in slots[k:k + 16]) + ";" for k in range(0, len(slots), 16)]
        read |= {self.sources[local][1] for local in used if local not in table}
        lines += [f"(void){x};" for x in self.inputs + (self.output,) if x not in read]
        lines += [f"w{x} = w[{x}];" for x in sorted(live_in)]
        return lines + texts + [f"w[{x}] = w{x};" for x in sorted(written & live_out)]

    @staticmethod
    def _live_in(statements):
        """The slots these statements read before they write them."""
        written, first_reads = set(), set()
        for _, _, slot, slots in statements:
            first_reads.update(x for x in slots if x not in written)
            if slot is not None:
                written.add(slot)
        return first_reads

    def _gather(self, statements):
        """(their texts, the locals they read: parameters, then cos and sin joint by joint,
        and the arguments they use)."""
        used, read = set(), set()
        for text, names, _, _ in statements:
            used.update(name for name in names if name in self.sources)
            read.update(name for name in names if name in self.inputs)
            if text.startswith(f"{self.output}["):
                read.add(self.output)
        return [s[0] for s in statements], sorted(used, key=lambda x: self.sources[x][2]), read

    def _emit(self, text, operands, reads, slot):
        names = set()
        for operand in operands:
            names.update(reads.get(operand, ()))
        self.statements.append((text, {x for x in names if not isinstance(x, int)}, slot,
                                tuple(x for x in names if isinstance(x, int))))

    def _input(self, index, nz):
        """The operand of entry ``nz`` of input ``index``: theta[nz], or p_<name> for params."""
        if self.inputs[index] != "params":
            return f"{self.inputs[index]}[{nz}]"
        local = f"p_{self.params[nz]}"
        self.sources[local] = (f"params[{nz}]", "params", (-1, nz))
        return local

    def _trig(self, op, joint, sign, reads):
        """c_<joint> or s_<joint> (negated for a negative angle's sine)."""
        kind, function = ("c", "cos") if op == ca.OP_COS else ("s", "sin")
        local = f"{kind}_{self.joints[joint]}"
        self.sources[local] = (f"{function}(theta[{joint}])", "theta", (joint, kind))
        text = f"(-{local})" if sign and kind == "s" else local
        reads[text] = {local}
        return text


# C for each CasADi operation; operands are atomic (names, array entries, parenthesized literals).
_OPERATIONS = {
    ca.OP_ADD: "{0} + {1}", ca.OP_SUB: "{0} - {1}", ca.OP_MUL: "{0} * {1}", ca.OP_DIV: "{0} / {1}",
    ca.OP_NEG: "-{0}", ca.OP_SQ: "{0} * {0}", ca.OP_TWICE: "2.0 * {0}", ca.OP_INV: "1.0 / {0}",
    ca.OP_SQRT: "sqrt({0})", ca.OP_SIN: "sin({0})", ca.OP_COS: "cos({0})", ca.OP_TAN: "tan({0})",
    ca.OP_ASIN: "asin({0})", ca.OP_ACOS: "acos({0})", ca.OP_ATAN: "atan({0})",
    ca.OP_ATAN2: "atan2({0}, {1})", ca.OP_SINH: "sinh({0})", ca.OP_COSH: "cosh({0})",
    ca.OP_TANH: "tanh({0})", ca.OP_EXP: "exp({0})", ca.OP_LOG: "log({0})",
    ca.OP_POW: "pow({0}, {1})", ca.OP_CONSTPOW: "pow({0}, {1})", ca.OP_FABS: "fabs({0})",
    ca.OP_SIGN: "(double)(({0} > 0) - ({0} < 0))", ca.OP_COPYSIGN: "copysign({0}, {1})",
    ca.OP_FMIN: "fmin({0}, {1})", ca.OP_FMAX: "fmax({0}, {1})", ca.OP_FLOOR: "floor({0})",
    ca.OP_CEIL: "ceil({0})", ca.OP_FMOD: "fmod({0}, {1})", ca.OP_HYPOT: "hypot({0}, {1})",
    ca.OP_LT: "(double)({0} < {1})", ca.OP_LE: "(double)({0} <= {1})", ca.OP_EQ: "(double)({0} == {1})",
    ca.OP_NE: "(double)({0} != {1})", ca.OP_NOT: "(double)!{0}", ca.OP_AND: "(double)({0} && {1})",
    ca.OP_OR: "(double)({0} || {1})", ca.OP_IF_ELSE_ZERO: "({0} != 0 ? {1} : 0.0)",
}


def literal(x):
    """A C double literal that reads back exactly; negative ones parenthesized."""
    if math.isnan(x):
        return "NAN"
    if math.isinf(x):
        return "HUGE_VAL" if x > 0 else "(-HUGE_VAL)"
    text = repr(float(x))
    return f"({text})" if text.startswith("-") else text


def joint_identifiers(chain):
    """Each joint's name as a C identifier, unique within the chain."""
    out = []
    for k, joint in enumerate(chain.joints):
        text = re.sub(r"[^0-9A-Za-z_]", "_", joint.name)
        out.append(text if text not in out else f"{text}_{k + 1}")
    return out


def provenance(unit):
    """The comment opening both files: where the code comes from and what each function costs."""
    from . import __version__

    eom, exported = unit.eom, [f for f in unit.functions.values() if f.exported]
    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    day = (datetime.datetime.fromtimestamp(int(epoch), datetime.timezone.utc).date() if epoch
           else datetime.date.today())
    width = max(len(f.cname) for f in exported)
    lines = [f"{unit.name}: equations of motion of the serial chain {eom.chain.name!r}",
             f"generated by serialdyn {__version__} on {day.isoformat()}",
             f"formulation: {unit.formulation}{', I and C column by column' if unit.loops else ''}",
             f"source: {eom.chain.source or 'built in Python'}",
             "joints, base to tip (theta[0] first):"]
    lines += [f"  {j.name} ({j.kind})" for j in eom.chain.joints]
    lines.append(f"parameters (params[k] in this order): {', '.join(eom.param_names) or 'none'}")
    lines.append("operations per call (CasADi instructions that compute, sines and cosines included):")
    lines += [f"  {f.cname:<{width}}  {f.operations}" for f in exported if not f.cname.endswith("_batch")]
    return "/*\n" + "".join(f" * {_ascii(line)}\n" for line in lines) + " */\n"


def header_text(unit, stamp):
    name, eom = unit.name, unit.eom
    exported = [f for f in unit.functions.values() if f.exported]
    guard = f"{name.upper()}_H_INCLUDED"
    macros = [f"#define {name}_NDOF {eom.n}", f"#define {name}_NPARAM {len(eom.param_names)}"]
    macros += [f"#define {name}_PARAM_{p} {k}" for k, p in enumerate(eom.param_names)]
    macros += [f"#define {f.cname}_WORK {f.work}" for f in exported if not f.cname.endswith("_batch")]
    declarations = [f"/* {_ascii(f.note)} */\n{f.prototype()};\n" for f in exported]
    return (stamp + f"#ifndef {guard}\n#define {guard}\n\n#ifdef __cplusplus\nextern \"C\" {{\n#endif\n\n"
            "/* Degrees of freedom, parameters, each parameter's index in params, and the doubles of\n"
            " * work each function keeps in arrays on the stack. */\n"
            + "\n".join(macros) + "\n\n"
            "/* Arrays hold NDOF values (theta, dtheta, ddtheta, tau) or NPARAM (params, which may be\n"
            " * NULL when NPARAM is 0). Outputs must not overlap inputs. Every function returns 0\n"
            " * unless said otherwise. */\n\n"
            + "\n".join(declarations)
            + "\n#ifdef __cplusplus\n}\n#endif\n\n#endif\n")


def _wrap(opening, args, closing):
    """A C prototype, its arguments wrapped at 100 columns under the opening parenthesis."""
    pad = " " * len(opening)
    lines, line = [], opening
    for k, arg in enumerate(args):
        piece = arg + (", " if k + 1 < len(args) else closing)
        if len(line) + len(piece) > 100 and line != opening:
            lines.append(line.rstrip())
            line = pad
        line += piece
    return "\n".join(lines + [line])


def _ascii(text):
    """C comments in plain ASCII."""
    return text.encode("ascii", "replace").decode("ascii")
