"""A 64-link chain end to end: derive, evaluate, generate C, compile, call — time and peak memory.

    python benchmarks/large_chain.py [--n 64]

Each stage runs in a fresh process, so its peak resident memory (ru_maxrss) is its own:
the figure includes the Python interpreter and CasADi (about 90 MB before any work). The
compiler's peak is that of the largest child process.
"""

import argparse
import json
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent

STAGE = r"""
import json, resource, sys, tempfile, time
import numpy as np
sys.path.insert(0, {tests!r})
import serialdyn as sd
from random_chains import random_chain

n, stage = {n}, {stage!r}
rng = np.random.default_rng(n)
chain = random_chain(n, rng, prismatic=0.2)
start = time.perf_counter()
eom = sd.derive(chain)
state = [rng.uniform(-1, 1, n) for _ in range(3)]
if stage == "derive tau, gravity":
    eom.function("tau"), eom.function("gravity")
elif stage == "derive I (Hessian)":
    eom.function("I")
elif stage == "evaluate tau (CasADi)":
    eom.inverse_dynamics(*state)
elif stage == "generate C":
    sd.generate_c(eom, tempfile.mkdtemp(), "big")
elif stage == "compile and call":
    fast = eom.compile(cache=tempfile.mkdtemp())
    tau = fast.inverse_dynamics(*state)
    assert np.allclose(tau, eom.inverse_dynamics(*state), rtol=1e-10, atol=1e-10)
seconds = time.perf_counter() - start
peak = {{who: resource.getrusage(who).ru_maxrss / 1024 for who in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN)}}
print(json.dumps({{"seconds": seconds, "peak_mb": peak[resource.RUSAGE_SELF],
                  "compiler_mb": peak[resource.RUSAGE_CHILDREN]}}))
"""

STAGES = ("derive tau, gravity", "derive I (Hessian)", "evaluate tau (CasADi)", "generate C", "compile and call")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=64)
    args = parser.parse_args()
    print(f"n = {args.n}: each stage from a fresh process (derivation included)")
    print(f"{'stage':<24} {'wall s':>8} {'peak MB':>8} {'compiler MB':>12}")
    for stage in STAGES:
        code = STAGE.format(tests=str(HERE.parent / "tests"), n=args.n, stage=stage)
        result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
        figures = json.loads(result.stdout.strip().splitlines()[-1])
        print(f"{stage:<24} {figures['seconds']:>8.2f} {figures['peak_mb']:>8.0f} {figures['compiler_mb']:>12.0f}")


if __name__ == "__main__":
    main()
