"""Straight-line code against the L1 instruction cache: k copies of one generated function,
called in turn on each state, ns per call.

    python benchmarks/instruction_cache.py [--robot ur5] [--copies 4] [--flags=-O2] [--flags "-O3 -march=native"]

The UR5's NAME_inverse_dynamics_derivatives (about 31 KB of code at -O2) is generated once and
copied under other names (ur5_1_..., ur5_2_...); a C program calls copies 1..k on each of 1000
random states, 15 rounds, and prints the minimum thread CPU time per call. While the copies
fit the instruction cache, k copies cost k times one; past it, each call runs at the rate its
instructions come from L2 (docs/derivatives.md, "Tangent sweeps").
"""

import argparse
import re
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import serialdyn as sd  # noqa: E402
from instruction_counts import chain  # noqa: E402

DRIVER = r"""
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
%(declarations)s
static double now(void) { struct timespec t; clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t); return t.tv_sec * 1e9 + t.tv_nsec; }
int main(int argc, char **argv)
{
    enum { S = 1000, N = %(n)d };
    static double th[S][N], dth[S][N], ddth[S][N], A[N * N], B[N * N];
    double acc = 0.0, best = 1e99;
    int copies = atoi(argv[1]), s, i, r;
    for (s = 0; s < S; ++s)
        for (i = 0; i < N; ++i) {
            th[s][i] = rand() / (double)RAND_MAX * 4 - 2;
            dth[s][i] = rand() / (double)RAND_MAX * 4 - 2;
            ddth[s][i] = rand() / (double)RAND_MAX * 4 - 2;
        }
    for (r = 0; r < 15; ++r) {
        double t0 = now(), t;
        for (s = 0; s < S; ++s) {
%(calls)s
        }
        t = (now() - t0) / S / copies;
        if (t < best) best = t;
    }
    printf("%%.0f %%g\n", best, acc);
    return 0;
}
"""


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="ur5")
    parser.add_argument("--copies", type=int, default=4)
    parser.add_argument("--flags", action="append", default=None)
    args = parser.parse_args()
    eom = sd.EquationsOfMotion(chain(args.robot))
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        _, source = sd.generate_c(eom, tmp, args.robot, functions=["inverse_dynamics_derivatives"])
        text = Path(source).read_text()
        sources, declarations, calls = [], [], []
        for k in range(1, args.copies + 1):
            name = f"{args.robot}_{k}"
            copy = tmp / f"{name}.c"
            copy.write_text(re.sub(rf"\b{args.robot}_", f"{name}_", text).replace(f'"{args.robot}.h"', '"none.h"'))
            sources.append(str(copy))
            declarations.append(f"int {name}_inverse_dynamics_derivatives(const double *, const double *, "
                                "const double *, const double *, double *, double *);")
            calls.append(f"            if (copies >= {k}) {{ {name}_inverse_dynamics_derivatives(th[s], dth[s], "
                         "ddth[s], 0, A, B); acc += A[3] + B[5]; }")
        (tmp / "none.h").write_text("")
        (tmp / "driver.c").write_text(DRIVER % {"declarations": "\n".join(declarations), "n": eom.n,
                                                "calls": "\n".join(calls)})
        for flags in args.flags or ["-O2", "-O3 -march=native"]:
            program = tmp / "driver"
            subprocess.run(["gcc", *flags.split(), f"-I{tmp}", "-o", str(program), str(tmp / "driver.c"),
                            *sources, "-lm"], check=True)
            subprocess.run(["gcc", *flags.split(), f"-I{tmp}", "-c", "-o", str(tmp / "one.o"), sources[0]], check=True)
            symbols = subprocess.run(["nm", "-S", str(tmp / "one.o")], capture_output=True, text=True).stdout
            size = sum(int(line.split()[1], 16) for line in symbols.splitlines() if "tau_derivatives" in line)
            times = [subprocess.run([str(program), str(k)], capture_output=True, text=True, check=True).stdout.split()[0]
                     for k in range(1, args.copies + 1)]
            print(f"{flags}: [dtau/dtheta, dtau/d(dtheta)] {size / 1024:.0f} KB of code a copy; ns per call "
                  f"with 1..{args.copies} copies in turn: {', '.join(times)}")


if __name__ == "__main__":
    main()
