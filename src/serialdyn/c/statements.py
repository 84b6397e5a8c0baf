"""An SX Function's instruction list as C99 statements: the emitter behind generate_c.

One statement per CasADi operation; inputs read in place, constants as literals that read
back exactly, the sine and cosine of each joint computed once into a local named after the
joint. Long functions are cut into static parts (see ``Statements.chunked``).
"""

import math

import casadi as ca

# Past this many statements a function becomes static parts: GCC's time grows superlinearly
# in a function's length.
CHUNK = 1000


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
        self.inputs, self.joints, self.params = inputs, joints, params
        self.outputs = (output,) if isinstance(output, str) else tuple(output)   # one per output of function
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
                self._emit(f"{self.outputs[out[0]]}[{out[1]}] = {operands[0]};", operands, reads, None)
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

    def chunked(self, cname, args, attribute=""):
        """(the static parts, the body that calls them, doubles of work): the body computes
        the joints' cos and sin into w once, then runs the parts on w in turn. ``attribute``:
        a line to put before each part."""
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
        body += self._computed(table, table)
        for k, (chunk, live_out) in enumerate(zip(chunks, reversed(ends))):
            part = f"{cname}_part{k}"
            lines = self._part(chunk, table, self._live_in(chunk), live_out)
            parts.append(attribute + wrap(f"static void {part}(", args + ["double *w"], ")") + "\n{\n"
                         + "".join(f"    {line}\n" for line in lines) + "}\n\n")
            body.append(f"{part}({', '.join(names + ['w'])});")
        return "".join(parts), body, self.size + len(table)

    def _part(self, statements, table, live_in, live_out):
        """Locals (trig from ``table`` in w), loads of ``live_in``, statements, stores of
        ``live_out`` slots they write."""
        texts, used, read = self._gather(statements)
        slots = sorted({x for _, _, slot, reads in statements for x in (slot, *reads) if x is not None})
        written = {slot for _, _, slot, _ in statements if slot is not None}
        lines = [f"const double {local} = w[{table[local]}];" for local in used if local in table]
        lines += self._computed([x for x in used if x not in table])
        lines += ["double " + ", ".join(f"w{x}" for x in slots[k:k + 16]) + ";" for k in range(0, len(slots), 16)]
        read |= {self.sources[local][1] for local in used if local not in table}
        lines += [f"(void){x};" for x in self.inputs + self.outputs if x not in read]
        lines += [f"w{x} = w[{x}];" for x in sorted(live_in)]
        return lines + texts + [f"w[{x}] = w{x};" for x in sorted(written & live_out)]

    def _computed(self, computed, into=None):
        """The lines that compute the locals ``computed`` (parameters, sines and cosines): as
        const locals, or with ``into`` ({local: slot}) into w. The joints whose cosine and
        sine are both read get them two by two from sd_sincos2 (one pass of the kernel in a
        vector; the Panda's pose 64 -> 48 ns at -O2), an odd one from sd_sincos: GCC at
        -march=native inlined sd_cos and sd_sin of one angle without sharing their work."""
        place = (lambda local: local) if into is None else (lambda local: f"w[{into[local]}]")
        note = (lambda names: "") if into is None else (lambda names: f"  /* {', '.join(names)} */")
        both = [local for local in computed if local[:2] == "c_" and "s" + local[1:] in computed]
        paired = set(both) | {"s" + cosine[1:] for cosine in both}
        lines = [("const double " if into is None else "") + f"{place(local)} = {self.sources[local][0]};"
                 + note([local]) for local in computed if local not in paired]
        for group in (both[k:k + 2] for k in range(0, len(both), 2)):
            names = [name for cosine in group for name in (cosine, "s" + cosine[1:])]
            angles = ", ".join(f"theta[{self.sources[cosine][2][0]}]" for cosine in group)
            pointers = ", ".join(f"&{place(name)}" for cosine in group for name in ("s" + cosine[1:], cosine))
            lines += [f"double {', '.join(names)};"] if into is None else []
            lines.append(f"sd_sincos{len(group) if len(group) > 1 else ''}({angles}, {pointers});" + note(names))
        return lines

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
            read.update(x for x in self.outputs if text.startswith(f"{x}["))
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
        kind, function = ("c", "sd_cos") if op == ca.OP_COS else ("s", "sd_sin")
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


def wrap(opening, args, closing):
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


# The sine and cosine of joint angles, written into every NAME.c. libm's sin and cos branch on
# the argument's range and quadrant, which random joint angles mispredict: 20-35 ns a pair,
# most of the time of gravity or inverse dynamics on a 7-joint arm. This reduces by pi/2 in
# three parts (Cody-Waite; k times each part is exact for |x| < 1e6, libm beyond and for
# NaN and infinities), evaluates fdlibm's kernels on [-pi/4, pi/4] and applies the quadrant
# with bit masks, so the same instructions run for every angle. Value-changing
# optimizations (-ffast-math, -Ofast, -fassociative-math) folded (y + 1.5 * 2^52) - 1.5 * 2^52
# into y, so that sin x was 0 near pi/2: SD_OPAQUE hides the rounded value and the first step
# of the reduction from them (GCC when it reassociates, clang always; tests/test_c_flags.py),
# and other compilers refuse -ffast-math with #error. It is empty under GCC's exact flags;
# where it is on, it costs about 5 % of the Panda's I (measured with GCC -O2: it keeps GCC
# from pairing two joints' reductions in one vector). Joints whose sine and cosine are both
# read get them two at a time from sd_sincos2, one pass of the kernel on a vector of two
# angles where GCC's vector types allow (Statements._computed). Within 2 ulp of glibc, and
# within 2 ulp of 1 near the zeros of sin at large angles (tests/test_c_trig.py). On x87
# (-mfpmath=387, -mno-sse2, 32-bit x86) the sum carries excess precision, is no integer, and
# GCC's default -fexcess-precision=fast kept it in a register for k while the quadrant came
# from the rounded bits (a 2R arm's tau came out 7.5e-3 for -7.98). Wherever doubles may
# carry excess precision (SD_EXCESS), SD_OPAQUE is a volatile double, which rounds to double
# and no optimizer sees through, and libm's sin and cos are called through pointers: GCC's
# -funsafe-math-optimizations made them the fsin and fcos instructions, 1e-14 off at 3e7 and
# returning 1e300 for sin(1e300).
TRIG_SOURCE = r"""/* Joint sines and cosines without branches (see serialdyn's c_statements.py). */
#include <float.h>

/* Whether doubles may carry excess precision (x87: FLT_EVAL_METHOD 2, or -1). 16 is GCC's
 * value where the machine has AVX512-FP16 (-march=native here), which widens no double:
 * taken as excess, it had put every reduction through memory and libm behind pointers. */
#if FLT_EVAL_METHOD != 0 && FLT_EVAL_METHOD != 16
#define SD_EXCESS 1
#else
#define SD_EXCESS 0
#endif

/* A value the optimizer cannot see through (no instruction in a register), so that
 * value-changing optimizations keep the reduction: they would fold (y + shifter) - shifter
 * into y and merge its steps. GCC says when it may reassociate (-ffast-math, -Ofast,
 * -fassociative-math); clang does not (-funsafe-math-optimizations), so there it is always on.
 * Where doubles may carry excess precision (SD_EXCESS), the value goes through memory as a
 * double, so that adding shifter rounds to an integer and k is the quadrant's k under any
 * flags. */
#if SD_EXCESS
#define SD_OPAQUE(v) do { volatile double sd_rounded = (v); (v) = sd_rounded; } while (0)
#elif defined(__GNUC__) && (defined(__clang__) || defined(__ASSOCIATIVE_MATH__))
#if defined(__x86_64__)
#define SD_OPAQUE(v) __asm__("" : "+x"(v))
#elif defined(__aarch64__)
#define SD_OPAQUE(v) __asm__("" : "+w"(v))
#else
#define SD_OPAQUE(v) __asm__("" : "+m"(v))
#endif
#elif defined(__FAST_MATH__)
#error "serialdyn: -ffast-math would remove the range reduction of sd_sincos with this compiler; compile without it"
#else
#define SD_OPAQUE(v) (void)0
#endif

/* libm for |x| >= 1e6. An x87 compiler may make sin and cos its fsin and fcos instructions
 * (GCC under -funsafe-math-optimizations), which lose bits there and return x beyond 2^63;
 * through a pointer it cannot see, they stay libm's. */
#if SD_EXCESS
static double (*const volatile sd_libm_sin)(double) = sin;
static double (*const volatile sd_libm_cos)(double) = cos;
#define SD_LIBM(f) (*sd_libm_##f)
#else
#define SD_LIBM(f) f
#endif

/* Two angles at once in one vector register where GCC's vector types map onto the machine's
 * (SSE2, NEON) and doubles carry no excess precision: sd_kernel then runs on SD_LANES = 2
 * angles for the instructions of one (elsewhere on one, and sd_sincos2 is two calls). */
#if defined(__GNUC__) && !SD_EXCESS && (defined(__SSE2__) || defined(__ARM_NEON))
#define SD_LANES 2
typedef double sd_vec __attribute__((vector_size(16)));
typedef uint64_t sd_uvec __attribute__((vector_size(16)));
#else
#define SD_LANES 1
typedef double sd_vec;
typedef uint64_t sd_uvec;
#endif
typedef union { sd_vec d; sd_uvec u; } sd_bits;

/* Inlined into each caller. A NAME.c need not call each of them, and clang warns of an
 * unused static function. */
#if defined(__GNUC__)
#define SD_INLINE __attribute__((always_inline)) static inline
#define SD_MAYBE_UNUSED __attribute__((unused))
#else
#define SD_INLINE static inline
#define SD_MAYBE_UNUSED
#endif

/* sin and cos of |x| < 1e6, lane by lane, the same instructions for every angle. */
SD_INLINE void sd_kernel(sd_vec x, sd_vec *s, sd_vec *c)
{
    const double shifter = 6755399441055744.0;   /* 1.5 * 2^52: adding it rounds to an integer */
    sd_bits t, sn, cs, out;
    sd_vec k, r, z, ps, pc, hz, w;
    sd_uvec odd;
    t.d = x * 0.63661977236758134308 + shifter;   /* the low bits of t hold k mod 4 */
    SD_OPAQUE(t.d);
    k = t.d - shifter;
    r = x - k * 1.57079632673412561417e+00;
    SD_OPAQUE(r);
    r = (r - k * 6.07710050630396597660e-11) - k * 2.02226624871116645580e-21;
    z = r * r;
    ps = -1.66666666666666324348e-01 + z * (8.33333333332248946124e-03 + z * (-1.98412698298579493134e-04
         + z * (2.75573137070700676789e-06 + z * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10))));
    sn.d = r + r * z * ps;
    pc = z * (4.16666666666666019037e-02 + z * (-1.38888888888741095749e-03 + z * (2.48015872894767294178e-05
         + z * (-2.75573143513906633035e-07 + z * (2.08757232129817482790e-09 + z * -1.13596475577881948265e-11)))));
    hz = 0.5 * z;
    w = 1.0 - hz;
    cs.d = w + (((1.0 - w) - hz) + z * pc);
    odd = -(t.u & 1u);                             /* all ones in quadrants 1 and 3: swap */
    out.u = ((sn.u & ~odd) | (cs.u & odd)) ^ ((t.u & 2u) << 62);
    *s = out.d;
    out.u = ((cs.u & ~odd) | (sn.u & odd)) ^ (((t.u + 1u) & 2u) << 62);
    *c = out.d;
}

/* libm's where the kernel does not reach. */
SD_INLINE void sd_beyond(double x, double *s, double *c)
{
    if (!(fabs(x) < 1e6)) {
        *s = SD_LIBM(sin)(x);
        *c = SD_LIBM(cos)(x);
    }
}

SD_INLINE SD_MAYBE_UNUSED void sd_sincos(double x, double *s, double *c)
{
#if SD_LANES == 2
    sd_vec vs, vc;
    sd_kernel((sd_vec){x, x}, &vs, &vc);
    *s = vs[0];
    *c = vc[0];
#else
    sd_kernel(x, s, c);
#endif
    sd_beyond(x, s, c);
}

/* Two joints' sines and cosines in one pass of the kernel. */
SD_INLINE SD_MAYBE_UNUSED void sd_sincos2(double x0, double x1, double *s0, double *c0, double *s1, double *c1)
{
#if SD_LANES == 2
    sd_vec vs, vc;
    sd_kernel((sd_vec){x0, x1}, &vs, &vc);
    *s0 = vs[0];
    *c0 = vc[0];
    *s1 = vs[1];
    *c1 = vc[1];
#else
    sd_kernel(x0, s0, c0);
    sd_kernel(x1, s1, c1);
#endif
    sd_beyond(x0, s0, c0);
    sd_beyond(x1, s1, c1);
}

/* For a function that reads only one of an angle's sine and cosine. */
static inline SD_MAYBE_UNUSED double sd_sin(double x) { double s, c; sd_sincos(x, &s, &c); return s; }
static inline SD_MAYBE_UNUSED double sd_cos(double x) { double s, c; sd_sincos(x, &s, &c); return c; }
"""

# Marks the functions that GCC's SLP vectorizer slows down when AVX is on: it packs the
# straight-line I and C into vectors, and they ran 15-30 % slower than as scalars at
# -O3 -march=native (docs/performance.md); without AVX it made no difference.
SCALAR_SOURCE = r"""/* GCC with AVX: I and C run faster as scalar code (see serialdyn's c_statements.py). */
#if defined(__GNUC__) && !defined(__clang__) && defined(__AVX__)
#define SD_SCALAR __attribute__((optimize("no-tree-slp-vectorize")))
#else
#define SD_SCALAR
#endif

/* GCC without AVX: the forward derivatives' I, bias and primal pass as compact code, which
 * leaves more of the instruction cache to the derivatives of tau (see serialdyn's c/codegen.py). */
#if defined(__GNUC__) && !defined(__clang__) && !defined(__AVX__)
#define SD_COMPACT __attribute__((optimize("Os")))
#else
#define SD_COMPACT
#endif
"""
