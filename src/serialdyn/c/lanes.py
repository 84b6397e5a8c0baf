"""Two states at once: straight-line C with every double a pair, for the _batch functions.

A batch runs the same straight-line code for every state. Written on GCC's vector type of
two doubles (clang has it too), each statement works on two states in one SSE2 or NEON
instruction, so that a batch pays one state's instructions for two. Long straight-line code
is bound by fetching and decoding its instructions, not by arithmetic: the Panda's ∂τ/∂θ and
∂τ/∂θ̇, about 84 KB of code at -O2, ran at 1872 ns a state one state at a time and at
1018 ns two at a time (docs/c-code.md). The operations and their order are the scalar
code's, so the values are its own wherever the compiler contracts both alike (tests);
where one state's ∂τ/∂x is computed by tangent sweeps, the batch's straight-line pair agrees
with them to rounding.

Only the arithmetic of CasADi's SX (+, -, *, /, negation, squares) is paired, and sign (Coulomb
friction) lane by lane; a function with anything else (comparisons, calls) keeps its scalar
batch. Where sd_sincos2 has no vectors (SD_LANES 1: doubles with excess precision on x87, no
SSE2 or NEON, a compiler without GCC's extensions), SD_PAIRS is 0 and the batches run one
state at a time.

The tangent sweeps pair two directions of one state instead (mechanics.tangent_sweeps,
paired_sweeps): ``paired_primal`` and ``paired_kernel`` rewrite their primal pass and
kernels for arrays of pairs, under SD_PAIRED_SWEEPS (SD_LANES 2, -DSD_NO_PAIRED_SWEEPS off).
"""

import re

from .statements import CHUNK

LANES_SOURCE = r"""/* Two states at once in the _batch functions (see serialdyn's c/lanes.py), on the
 * vectors of two doubles of sd_sincos2 (SD_LANES 2); -DSD_NO_PAIRS turns them off. */
#if SD_LANES == 2
#define SD_PAIR(a, b) ((sd_vec){(a), (b)})
#endif
#if SD_LANES == 2 && !defined(SD_NO_PAIRS)
#define SD_PAIRS 1
#define SD_SIGN(x) ((double)(((x) > 0) - ((x) < 0)))
#else
#define SD_PAIRS 0
#endif
/* Two directions at once in the tangent sweeps (see serialdyn's mechanics/tangent_sweeps.py);
 * -DSD_NO_PAIRED_SWEEPS turns them off. */
#if SD_LANES == 2 && !defined(SD_NO_PAIRED_SWEEPS)
#define SD_PAIRED_SWEEPS 1
/* Their kernels read each literal as a pair from a table, through a pointer the compiler
 * cannot see through: else GCC builds the pair from a scalar load and an unpack at each use. */
#define SD_UNFOLDED(pointer) __asm__("" : "+r"(pointer))
#else
#define SD_PAIRED_SWEEPS 0
#endif
"""

LANES = "SD_PAIRS"   # the macro that says whether the C pairs states
SWEEP_LANES = "SD_PAIRED_SWEEPS"    # ... and directions in the tangent sweeps
# Shorter code is paired at no gain or a loss: at -O2 the Panda's I (506 operations) took
# 111 ns a state in pairs against 101 alone, τ (810) 125 against 131; its regressor (1789)
# 419 against 586, ∂τ/∂θ and ∂τ/∂θ̇ (6293) 1018 against 1872.
LANES_FROM = 1000
# A computed slot, or a joint's cosine or sine: a pair. Parameters (p_) and literals: one value.
_PAIRED = re.compile(r"\b(?:w\d+|[cs]_\w+)\b")
# Anything but arithmetic on operands: a call, a cast, a comparison, a choice.
_UNPAIRED = re.compile(r"[A-Za-z_]\w*\s*\(|\(double\)|[?<>=!&|]")
_STATEMENT = re.compile(r"^(w\d+) = (.*);$")
# Statements' sines and cosines of one or two joints into locals or w: sd_sincos(theta[i], &s, &c)
# and sd_sincos2(theta[i], theta[j], &s_i, &c_i, &s_j, &c_j).
_SINCOS = re.compile(r"^sd_sincos2?\((?P<angles>\w+\[\d+\](?:, \w+\[\d+\])?), (?P<targets>&[^)]*)\);(?P<comment>.*)$")
# sign(x), Coulomb friction's (Statements' OP_SIGN): taken lane by lane.
_SIGN = re.compile(r"^\(double\)\(\((\S+) > 0\) - \(\1 < 0\)\)$")


def lanes_code(function, n):
    """(static parts, body) of ``function``'s code on two states, or None when it is not
    straight-line arithmetic of LANES_FROM operations or more. Its arguments are
    ``function``'s: each input holds two states one after the other (n values each), and the
    output receives two results one after the other."""
    code = function.code
    if (code is None or len(code.outputs) != 1 or code.operations < LANES_FROM
            or any(_unpaired(text) for text, _, _, _ in code.statements)):
        return None
    pair = _Pairing([x for x in code.inputs if x != "params"], code.outputs[0], n, function.size)
    if len(code.statements) <= CHUNK:
        return "", pair.lines(code.local_body())
    parts, body, _ = code.chunked(lanes_name(function), function.args)
    parts = "".join(pair.line(line) for line in parts.splitlines(keepends=True)).replace("double *w)", "sd_vec *w)")
    return parts, pair.lines(body)


def lanes_name(function):
    return f"{function.cname}_lanes"


def _unpaired(text):
    """Whether a statement does more than arithmetic (its output's copy aside)."""
    match = _STATEMENT.match(text)
    return match is not None and not _SIGN.match(match.group(2)) and _UNPAIRED.search(match.group(2)) is not None


class _Pairing:
    """Rewrites the lines of a Statements body for two states: inputs read as pairs, pairs
    declared where doubles were, each output written twice."""

    def __init__(self, arrays, output, n, size):
        self.output, self.n, self.size = output, n, size
        self.input = re.compile(rf"\b({'|'.join(arrays)})\[(\d+)\]") if arrays else None

    def lines(self, body):
        """The body lines of a function, rewritten (one line may become several)."""
        return [x for line in body for x in self.line(line).split("\n")]

    def line(self, line):
        stripped, indent = line.strip(), line[:len(line) - len(line.lstrip())]
        end = "\n" if line.endswith("\n") else ""
        return indent + self.rewrite(stripped).strip().replace("\n", "\n" + indent) + end if stripped else line

    def rewrite(self, text):
        if text.startswith(("double w", "double c_", "double s_")):   # slots, the parts' w, sd_sincos2's locals
            return "sd_vec" + text[len("double"):]
        sincos = _SINCOS.match(text)
        if sincos:
            angles, targets = sincos["angles"].split(", "), sincos["targets"].split(", ")
            return sincos["comment"].strip() + "".join(
                "\n" + self.sincos(angle, *(x.lstrip("&") for x in targets[2 * k:2 * k + 2]))
                for k, angle in enumerate(angles))
        if text.startswith(("const double c_", "const double s_")):
            name, value = text[len("const double "):-1].split(" = ")
            return f"const sd_vec {name} = {self.trig(value)};"
        if text.startswith("w[") and " = sd_" in text:        # a part table's cosine or sine
            statement, comment = text.split(";", 1)
            slot, value = statement.split(" = ")
            return f"{slot} = {self.trig(value)};{comment}"
        if text.startswith(f"{self.output}["):
            target, value = text[:-1].split(" = ")
            index = target[len(self.output) + 1:-1]
            lanes = f"{self.output}[{self.size} + {index}]"
            if _PAIRED.search(value) or (self.input and self.input.search(value)):
                return f"{{ const sd_vec o = {self.paired(value)}; {target} = o[0]; {lanes} = o[1]; }}"
            return f"{target} = {value}; {lanes} = {value};"
        match = _STATEMENT.match(text)
        if match and not match.group(2).startswith("w["):     # not a part's load from w
            slot, value = match.groups()
            sign = _SIGN.match(value)
            if sign:
                return f"{slot} = SD_PAIR({', '.join(f'SD_SIGN({x})' for x in self.lanes(sign.group(1)))});"
            if _PAIRED.search(value) or (self.input and self.input.search(value)):
                return f"{slot} = {self.paired(value)};"
            return f"{slot} = SD_PAIR({value}, {value});"    # parameters and literals alone
        return text

    def lanes(self, operand):
        """The two states' values of one operand: entries of an input, the halves of a pair, or
        a parameter or literal twice."""
        if self.input and self.input.fullmatch(operand):
            return operand, self.second(operand)
        if _PAIRED.fullmatch(operand):
            return f"{operand}[0]", f"{operand}[1]"
        return operand, operand

    def paired(self, value):
        """``value`` with each input entry read for both states."""
        if self.input is None:
            return value
        return self.input.sub(lambda m: f"SD_PAIR({m[1]}[{m[2]}], {m[1]}[{self.n} + {m[2]}])", value)

    def sincos(self, angle, sine, cosine):
        """A joint's sine and cosine at both states, from one sd_sincos2 of its two angles."""
        return (f"{{ double s0, c0, s1, c1; sd_sincos2({angle}, {self.second(angle)}, &s0, &c0, &s1, &c1); "
                f"{sine} = SD_PAIR(s0, s1); {cosine} = SD_PAIR(c0, c1); }}")

    def trig(self, value):
        """sd_cos(theta[j]) of both states, or a part's pair from w, as it is."""
        return value if value.startswith("w[") else f"SD_PAIR({value}, {self.second(value)})"

    def second(self, text):
        """``text`` with its input entries the second state's."""
        return self.input.sub(lambda m: f"{m[1]}[{self.n} + {m[2]}]", text)


# A literal of a kernel (statements.literal's, finite), not a digit of a name or an index.
_LITERAL = re.compile(r"(?<![\w.\[])(\(-\d[\d.]*(?:e[-+]?\d+)?\)|\d[\d.]*(?:e[-+]?\d+)?)(?![\w.\]])")
_PRIMAL_ROW = re.compile(r"^P\[(\d+)\] = ([^;]+);$")


def paired_kernel(lines):
    """The body lines of a kernel of the paired tangent sweeps (Unit.whole on P and T, both
    arrays of pairs): its locals and its output's pointer pairs, its literals pairs of a
    static table read through SD_UNFOLDED (one memory operand each: the Panda's kernels took
    6329 instructions a call with a scalar load and an unpack per literal, 5950 so)."""
    out, table = [], {}
    for line in lines:
        if line.startswith(("double w", "double *const out")):
            line = "sd_vec" + line[len("double"):]
        elif line.startswith(("w", "out[")):
            target, value = line.split(" = ", 1)
            line = f"{target} = {_LITERAL.sub(lambda m: f'K[{table.setdefault(m[1], len(table))}]', value)}"
        out.append(line)
    if not table:
        return out
    pairs = ", ".join(f"{{{x}, {x}}}" for x in table)
    declared = sum(1 for line in out if line.startswith("sd_vec"))     # the declarations come first
    return ([f"static const sd_vec constants[{len(table)}] = {{{pairs}}};", "const sd_vec *K = constants;"]
            + out[:declared] + ["SD_UNFOLDED(K);"] + out[declared:])


def paired_primal(lines, size, seconds):
    """The body lines of the paired sweeps' primal pass, whose output P (``size`` values,
    then the lane 1 of each entry ``seconds``, then anything after) becomes pairs: each
    entry the same value twice, but those of ``seconds``, written lane by lane."""
    second, out = set(seconds), []
    for line in lines:
        row = _PRIMAL_ROW.match(line)
        if row is None:
            out.append(line)
            continue
        k, value = int(row[1]), row[2]
        if k in second:
            out.append(f"P[{k}][0] = {value};")
        elif size <= k < size + len(seconds):
            out.append(f"P[{seconds[k - size]}][1] = {value};")
        else:
            at = k - len(seconds) if k >= size else k
            out.append(f"P[{at}] = SD_PAIR({value}, {value});")
    return out
