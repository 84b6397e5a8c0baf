"""CasADi instruction counts of tau, I and gravity for random chains of n = 2..64 links,
with the fitted growth exponent (log-log least squares over n = 8..64).

    python benchmarks/expression_size.py [--max-n 64]

Instruction counts are deterministic: they do not depend on the machine's load.
"""

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

import serialdyn as sd  # noqa: E402
from random_chains import random_chain  # noqa: E402

TERMS = ("tau", "I", "gravity")


def measure(n):
    chain = random_chain(n, np.random.default_rng(n), prismatic=0.2)
    start = time.process_time()
    eom = sd.derive(chain)
    counts = {}
    for term in TERMS:
        counts[term] = eom.function(term).n_instructions()
    return counts, time.process_time() - start


def exponent(ns, values):
    ns, values = np.asarray(ns, float), np.asarray(values, float)
    keep = ns >= 8
    return np.polyfit(np.log(ns[keep]), np.log(values[keep]), 1)[0]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--max-n", type=int, default=64)
    args = parser.parse_args()
    ns = [n for n in (2, 4, 8, 16, 32, 64) if n <= args.max_n]
    rows = []
    print(f"{'n':>4} " + " ".join(f"{t:>10}" for t in TERMS) + f" {'derive s':>9}")
    for n in ns:
        counts, seconds = measure(n)
        rows.append(counts)
        print(f"{n:>4} " + " ".join(f"{counts[t]:>10}" for t in TERMS) + f" {seconds:>9.2f}")
    if len(ns) >= 3:
        print("growth exponent (n = 8..64): " + ", ".join(
            f"{t} n^{exponent(ns, [r[t] for r in rows]):.2f}" for t in TERMS))


if __name__ == "__main__":
    main()
