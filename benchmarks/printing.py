"""Printing times and sizes: the Panda's entries fully expanded where ``eom.latex`` expands
them, every term of it in customized form, and ``serialdyn show`` on the PUMA 560 and Panda.

    python benchmarks/printing.py [--parts entries customized show]

Targets (issue 16; benchmark figures, not timed tests): any single entry of a 7-joint arm's
I, h, γ, gravity or τ printed fully expanded in ≤ 1 s where it is printed expanded, every
term of it in customized form in ≤ 2 s. Times are wall-clock seconds on a shared machine;
each customized term is timed on equations of motion derived afresh (its derivation included).
"""

import argparse
import subprocess
import sys
import time
import warnings
from pathlib import Path

import serialdyn as sd
from serialdyn.notation import customized as cu
from serialdyn.notation.entries import entry, entry_names
from serialdyn.notation.printing import latex

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from pin_oracle import EXAMPLE_ROBOTS  # noqa: E402

PANDA = EXAMPLE_ROBOTS / "panda_description/urdf/panda.urdf"
PUMA = ROOT / "examples/puma560_standard.toml"
TERMS = ("I", "h", "gamma", "gravity", "tau")


def panda():
    return sd.derive(sd.load(PANDA, tip="panda_hand"))


def entries_part():
    """Each entry: expanded (time, characters) where the guard expands it, else its bound."""
    eom = panda()
    print("Panda, each entry as eom.latex(name) prints it (form='auto'):")
    print(f"{'entry':<10} {'bound (terms)':>13} {'printed':>10} {'seconds':>8} {'characters':>10}")
    slowest = (0.0, None)
    for term in TERMS:
        for name in entry_names(eom, term):
            terms, chars = cu.expansion_bound(entry(eom, name))
            if chars > cu.READABLE and terms > cu.EXPAND_TERMS:
                print(f"{name:<10} {terms:>13,} {'customized':>10}")
                continue
            start = time.perf_counter()
            tex = latex(eom, name)
            seconds = time.perf_counter() - start
            slowest = max(slowest, (seconds, name))
            shown = "expanded" if len(tex) <= cu.READABLE else "customized"
            print(f"{name:<10} {terms:>13,} {shown:>10} {seconds:>8.2f} {len(tex):>10,}")
    print(f"slowest expansion: {slowest[1]} in {slowest[0]:.2f} s (target <= 1 s)")


def customized_part():
    print("\nPanda, every term in customized form (eom.customized, derived afresh):")
    print(f"{'term':<9} {'seconds':>8} {'lines':>6} {'longest':>8} {'characters':>10} {'LaTeX':>8} "
          f"{'operations':>10} {'C ops':>6}")
    total = 0.0
    for term in ("tau", "I", "h", "gamma", "gravity", "C", "coriolis", "bias", "T", "V"):
        eom = panda()
        start = time.perf_counter()
        form = eom.customized(term)
        seconds = time.perf_counter() - start
        total += seconds
        print(f"{term:<9} {seconds:>8.2f} {len(form.lines):>6} {max(len(x.text) for x in form.lines):>8} "
              f"{len(form.text):>10,} {len(form.latex):>8,} {form.operations:>10} {form.c_operations!s:>6}")
    print(f"all terms: {total:.2f} s (target: each <= 2 s)")
    eom = panda()
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        tex = eom.latex("tau")
    print(f"eom.latex('tau') (auto: customized, with the note): {time.perf_counter() - start:.2f} s, "
          f"{len(tex):,} characters")


def show_part():
    print("\nserialdyn show, every term (wall time of the command, longest line):")
    for label, args in (("PUMA 560", [str(PUMA)]), ("Panda", [str(PANDA), "--tip", "panda_hand"])):
        start = time.perf_counter()
        result = subprocess.run([sys.executable, "-m", "serialdyn.cli", "show", *args], capture_output=True, text=True)
        seconds = time.perf_counter() - start
        lines = result.stdout.splitlines()
        print(f"{label:<9} {seconds:>6.2f} s  {len(lines)} lines, longest {max(map(len, lines))} characters, "
              f"exit {result.returncode}")


PARTS = {"entries": entries_part, "customized": customized_part, "show": show_part}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--parts", nargs="+", choices=list(PARTS), default=list(PARTS))
    args = parser.parse_args()
    for part in args.parts:
        PARTS[part]()


if __name__ == "__main__":
    main()
