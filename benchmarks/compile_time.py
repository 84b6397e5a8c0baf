"""Compile time and speed of the generated C as n grows, straight-line against loops.

    python benchmarks/compile_time.py [--sizes 4 8 16 32 64] [--straight-up-to 32]
                                      [--chain random|dh|panda] [--emitters]

For each n: derive and generate NAME.c (all functions), compile it with ``cc -std=c99 -O2
-c`` and report the compiler's CPU time (getrusage of the child, robust on a shared
machine) next to its wall time, the lines of NAME.c, and the nanoseconds per call of
mass_matrix, inverse_dynamics, forward_dynamics and coriolis_matrix (process CPU time, best
of 5 trials in a C driver compiled at -O2). "straight" is every function as straight-line
code (generate_c(loops=False)); "loops" fills I and C column by column (loops=True).

--chain random: random axes and placements (dense rotations, the worst case; the chains of
tests/random_chains.py); dh: an arm-like modified-DH chain (alternating ±90° twists, sparse
rotations); panda: the Panda from example-robot-data's URDF (--sizes ignored). --emitters: for the Panda, serialdyn's emitter against CasADi's own C generator
(CodeGenerator) on the same SX Functions: compile time and ns per call.
"""

import argparse
import math
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np

import serialdyn as sd
from serialdyn.mechanics import crba, newton_euler

sys.path.insert(0, str(Path(__file__).parent.parent / "tests"))
from pin_oracle import EXAMPLE_ROBOTS  # noqa: E402
from random_chains import random_chain  # noqa: E402

TIMED = ("mass_matrix", "inverse_dynamics", "forward_dynamics", "coriolis_matrix")
# The inputs each timed function takes before params.
ARGS = {"mass_matrix": "theta", "inverse_dynamics": "theta, dtheta, ddtheta",
        "forward_dynamics": "theta, dtheta, ddtheta", "coriolis_matrix": "theta, dtheta"}


def dh_chain(n, rng):
    rows = [dict(a=float(rng.uniform(0, 0.3)), d=float(rng.uniform(0, 0.3)),
                 alpha=(-1) ** k * math.pi / 2 if k else 0.0, theta=0.0) for k in range(n)]
    bodies = []
    for _ in range(n):
        moments = rng.uniform(0.02, 0.035, 3)
        bodies.append(sd.Body(float(rng.uniform(0.5, 2.0)), rng.normal(scale=0.05, size=3).tolist(),
                              np.diag(moments).tolist()))
    return sd.dh(rows, convention="modified", bodies=bodies, name=f"dh{n}")


def compile_object(source, flags=("-O2",)):
    """(CPU seconds, wall seconds) of cc -std=c99 FLAGS -c SOURCE."""
    before, start = resource.getrusage(resource.RUSAGE_CHILDREN), time.perf_counter()
    subprocess.run(["cc", "-std=c99", *flags, "-c", str(source), "-o", str(source) + ".o"], check=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime, time.perf_counter() - start


def timing_driver(name, n, calls, declarations=""):
    """C that prints the best of 5 trials, in ns per call, of each function in ``calls``."""
    lines = [f'#include <stdio.h>\n#include <time.h>\n#include "{name}.h"\n{declarations}',
             "int main(void)\n{",
             f"    double theta[{n}], dtheta[{n}], ddtheta[{n}], out[{n * n}], sink = 0.0;",
             "    int k, trial;\n    long r, reps;",
             f"    for (k = 0; k < {n}; ++k) {{ theta[k] = 0.1 * k; dtheta[k] = 0.3 - 0.01 * k; ddtheta[k] = 0.2; }}"]
    for function, args in calls:
        lines += [f"    reps = 1; do {{ clock_t s = clock(); for (r = 0; r < reps; ++r) {function}({args}, NULL, out);",
                  "        if (clock() - s > CLOCKS_PER_SEC / 50) break; reps *= 2; } while (1);",
                  "    { double best = 1e30; for (trial = 0; trial < 5; ++trial) { clock_t s = clock();",
                  f"        for (r = 0; r < reps; ++r) {{ theta[r % {n}] += 1e-12; {function}({args}, NULL, out); sink += out[0]; }}",
                  "        best = best < (double)(clock() - s) ? best : (double)(clock() - s); }",
                  f'      printf("{function} %.1f\\n", 1e9 * best / CLOCKS_PER_SEC / reps); }}']
    lines += ['    fprintf(stderr, "%g\\n", sink);\n    return 0;\n}\n']
    return "\n".join(lines)


def speed(directory, name, n, sources, calls, declarations=""):
    driver = directory / "time.c"
    driver.write_text(timing_driver(name, n, calls, declarations))
    program = directory / "time"
    subprocess.run(["cc", "-std=c99", "-O2", f"-I{directory}", "-o", str(program), str(driver),
                    *map(str, sources), "-lm"], check=True)
    out = subprocess.run([str(program)], capture_output=True, text=True, check=True).stdout
    return {line.split()[0]: float(line.split()[1]) for line in out.splitlines()}


def measure(eom, n, loops, directory):
    start = time.perf_counter()
    header, source = sd.generate_c(eom, directory, "robot", loops=loops)
    generated = time.perf_counter() - start
    cpu, wall = compile_object(source)
    ns = speed(directory, "robot", n, [source], [(f"robot_{f}", ARGS[f]) for f in TIMED])
    lines = sum(1 for _ in open(source))
    return generated, lines, cpu, wall, [ns[f"robot_{f}"] for f in TIMED]


def sizes_table(args):
    print(f"chain: {args.chain}; cc -std=c99 -O2 -c; ns per call of {', '.join(TIMED)}\n")
    print("| n | code | generate [s] | lines | compile CPU [s] | compile wall [s] | " + " | ".join(TIMED) + " |")
    print("|---|---|---|---|---|---|" + "---|" * len(TIMED))
    for n in [7] if args.chain == "panda" else args.sizes:
        rng = np.random.default_rng(n)
        chain = {"random": random_chain, "dh": dh_chain, "panda": lambda n, rng: panda()}[args.chain](n, rng)
        eom = sd.derive(chain)
        for loops in (False, True):
            if not loops and n > args.straight_up_to:
                continue
            with tempfile.TemporaryDirectory() as tmp:
                generated, lines, cpu, wall, ns = measure(eom, n, loops, Path(tmp))
            print(f"| {n} | {'loops' if loops else 'straight'} | {generated:.1f} | {lines} | {cpu:.1f} | "
                  f"{wall:.1f} | " + " | ".join(f"{x:.0f}" for x in ns) + " |", flush=True)


def panda():
    return sd.from_urdf(EXAMPLE_ROBOTS / "panda_description/urdf/panda.urdf", tip="panda_hand")


def emitters_table():
    """Ours against casadi.CodeGenerator on the Panda's recursive tau and I."""
    chain = panda()
    eom = sd.derive(chain)
    functions = {"inverse_dynamics": ca.Function("tau", [eom.theta, eom.dtheta, eom.ddtheta],
                                                 [newton_euler.tau(chain, eom.theta, eom.dtheta, eom.ddtheta)]),
                 "mass_matrix": ca.Function("M", [eom.theta], [ca.densify(crba.mass_matrix(chain, eom.theta))])}
    with tempfile.TemporaryDirectory() as tmp:
        directory = Path(tmp)
        _, ours = sd.generate_c(eom, directory, "robot", functions=list(functions), loops=False)
        generator = ca.CodeGenerator("theirs.c", {"with_header": False})
        for f in functions.values():
            generator.add(f)
        generator.generate(str(directory) + "/")
        wrappers = directory / "wrap.c"
        wrappers.write_text(
            '#include "theirs.c"\n'
            "int their_inverse_dynamics(const double *q, const double *dq, const double *ddq, const double *p, double *out)\n"
            "{ const double *arg[3]; double *res[1]; casadi_int iw[1]; double w[2048]; (void)p;\n"
            "  arg[0] = q; arg[1] = dq; arg[2] = ddq; res[0] = out; return tau(arg, res, iw, w, 0); }\n"
            "int their_mass_matrix(const double *q, const double *p, double *out)\n"
            "{ const double *arg[1]; double *res[1]; casadi_int iw[1]; double w[2048]; (void)p;\n"
            "  arg[0] = q; res[0] = out; return M(arg, res, iw, w, 0); }\n")
        times = {"serialdyn": compile_object(ours)[0], "casadi": compile_object(wrappers)[0]}
        calls = [(f"{who}_{f}", ARGS[f]) for f in functions for who in ("robot", "their")]
        theirs = ("int their_inverse_dynamics(const double *, const double *, const double *, const double *, "
                  "double *);\nint their_mass_matrix(const double *, const double *, double *);\n")
        ns = speed(directory, "robot", 7, [ours, wrappers], calls, theirs)
    print("\nPanda, cc -O2: serialdyn's emitter against casadi.CodeGenerator on the same SX Functions\n")
    print("| emitter | compile CPU [s] | inverse_dynamics [ns] | mass_matrix [ns] |\n|---|---|---|---|")
    for who, prefix in (("serialdyn", "robot"), ("casadi", "their")):
        print(f"| {who} | {times[who]:.1f} | {ns[f'{prefix}_inverse_dynamics']:.0f} | {ns[f'{prefix}_mass_matrix']:.0f} |")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[4, 8, 16, 32, 64])
    parser.add_argument("--straight-up-to", type=int, default=32)
    parser.add_argument("--chain", choices=("random", "dh", "panda"), default="random")
    parser.add_argument("--emitters", action="store_true", help="only the emitter comparison")
    args = parser.parse_args()
    if args.emitters:
        emitters_table()
    else:
        sizes_table(args)


if __name__ == "__main__":
    main()
