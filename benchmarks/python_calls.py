"""Calling the dynamics from Python: eom.compile() against Pinocchio's bindings, on the Panda.

    python benchmarks/python_calls.py [--repeats 15] [--number 20000] [--states 100000]
                                      [--cache DIR]

The Panda of example-robot-data (fingers locked), without the URDF's joint damping on either
side (pin.rnea ignores friction): serialdyn's ``sd.from_urdf(panda.urdf, tip="panda_hand",
friction=False)`` and Pinocchio's model reduced as in tests/pin_oracle.py. Before any time
is taken the two must agree at random states (relative 1e-9).

1. One call: inverse dynamics against pin.rnea, the mass matrix against pin.crba, the
   forward dynamics against pin.aba. serialdyn compiled with native=False (-O2) and as
   by default (-O2 -march=native, where the compiler takes it); the same C through ctypes (the path without Python's
   headers); lists instead of arrays (the validating path); CasADi (eom's own methods).
2. A batch of --states states in one call, against a Python loop over the Pinocchio call.
3. One call of the hand frame's pose and Jacobian and of the regressor (its inertial columns),
   against forwardKinematics + updateFramePlacement, computeFrameJacobian and
   computeJointTorqueRegressor.

Every entry is timed in turn within each repeat (interleaved), with the thread's CPU time
(time.thread_time); the tables give medians and minima over the repeats, and the ratios
are of medians.
"""

import argparse
import platform
import subprocess
import sys
import time
import timeit
from pathlib import Path

import casadi as ca
import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

import serialdyn as sd  # noqa: E402
from serialdyn.evaluation import cache, compiled  # noqa: E402
from pin_oracle import EXAMPLE_ROBOTS, Oracle  # noqa: E402

PANDA = EXAMPLE_ROBOTS / "panda_description/urdf/panda.urdf"
# (our method, Pinocchio's function, the inputs after theta)
PAIRS = (("inverse_dynamics", "rnea", ("dtheta", "ddtheta")),
         ("mass_matrix", "crba", ()),
         ("forward_dynamics", "aba", ("dtheta", "tau")))


def interleaved(entries, repeats):
    """{label: per-call seconds over the repeats} for (label, function, calls) entries, timed in turn."""
    samples = {label: [] for label, _, _ in entries}
    for _ in range(repeats):
        for label, function, calls in entries:
            samples[label].append(timeit.Timer(function, timer=time.thread_time).timeit(1) / calls)
    return samples


def loop(call, number):
    """A function running ``call`` ``number`` times (the per-call Python cost included)."""
    def run():
        for _ in range(number):
            call()
    return run


def load(args):
    """(eom, {variant: Compiled}, Pinocchio model and data), with the time each compile took."""
    eom = sd.derive(sd.from_urdf(PANDA, tip="panda_hand", friction=False))
    oracle = Oracle.from_urdf(PANDA, "panda_hand", friction=False)
    variants = {}
    for label, options in (("-O2", {"native": False}), ("-O2 -march=native", {"native": True})):
        start = time.perf_counter()
        variants[label] = eom.compile(cache=args.cache, **options)
        first = time.perf_counter() - start
        start = time.perf_counter()
        eom.compile(cache=args.cache, **options)
        print(f"compile {label}: {first:.2f} s (generation, and compilation unless cached); "
              f"again: {time.perf_counter() - start:.2f} s (generation, cache hit)")
    fast = variants["-O2"]
    # The same library called through ctypes, as when Python's headers are missing.
    variants["ctypes"] = compiled.Compiled(eom, fast.path, fast._functions, "ctypes")
    return eom, variants, oracle.model, oracle.data


def states(rng, n, count=None):
    shape = (n,) if count is None else (count, n)
    theta, dtheta, ddtheta = (rng.uniform(-2, 2, shape) for _ in range(3))
    return {"theta": theta, "dtheta": dtheta, "ddtheta": ddtheta, "tau": rng.uniform(-20, 20, shape)}


def check(eom, fast, model, data, rng):
    for _ in range(5):
        x = states(rng, eom.n)
        for ours, theirs, rest in PAIRS:
            a = getattr(fast, ours)(x["theta"], *(x[k] for k in rest))
            b = getattr(pin, theirs)(model, data, x["theta"], *(x[k] for k in rest))
            assert np.abs(a - b).max() <= 1e-9 * max(1.0, np.abs(b).max()), (ours, a, b)
    print("agreement with Pinocchio: relative 1e-9 at 5 random states, all three functions")


def table_rows(function, entries, repeats, per_state):
    """Time the entries interleaved, print a table row each (the first is Pinocchio's), and
    return {(function, label): median}. The last column is this / pin for one call and
    pin / this (how many times faster) for batches."""
    samples = interleaved(entries, repeats)
    reference = np.median(samples[entries[0][0]])
    for label, s in samples.items():
        ratio = reference / np.median(s) if per_state else np.median(s) / reference
        print(f"| {function} | {label} | {np.median(s) * 1e9:.0f} / {np.min(s) * 1e9:.0f} | {ratio:.2f} |")
    return {(function, label): np.median(s) for label, s in samples.items()}


def single_calls(eom, variants, model, data, args, rng):
    """{(function, label): median seconds per call}, after printing the table."""
    x = states(rng, eom.n)
    listed = {k: v.tolist() for k, v in x.items()}
    few = args.number // 10     # for the entries that take tens of microseconds
    medians = {}
    print("\nOne call, ns (thread CPU), median / min, and the ratio to Pinocchio's call (medians):\n")
    print("| function | call | ns | / pin |\n| --- | --- | --- | --- |")
    for ours, theirs, rest in PAIRS:
        inputs = [x["theta"], *(x[k] for k in rest)]
        out = np.empty((eom.n, eom.n) if ours == "mass_matrix" else eom.n)
        peer, method = getattr(pin, theirs), getattr(variants["-O2"], ours)
        entries = [(f"pin.{theirs}", loop(lambda: peer(model, data, *inputs), args.number), args.number)]
        entries += [(label, loop(lambda m=getattr(variants[label], ours): m(*inputs), args.number), args.number)
                    for label in ("-O2", "-O2 -march=native")]
        entries += [("-O2, out=", loop(lambda: method(*inputs, out=out), args.number), args.number),
                    ("-O2, lists (validating path)",
                     loop(lambda: method(listed["theta"], *(listed[k] for k in rest)), few), few),
                    ("ctypes (no Python headers)", loop(lambda: getattr(variants["ctypes"], ours)(*inputs), few), few),
                    (f"eom.{ours} (CasADi)", loop(lambda: getattr(eom, ours)(*inputs), few), few)]
        medians.update(table_rows(ours, entries, args.repeats, per_state=False))
    return medians


def batches(eom, variants, model, data, args, rng):
    count = args.states
    x = states(rng, eom.n, count)
    print(f"\nA batch of {count} states, ns per state (thread CPU), median / min, and how many times "
          "faster than the Python loop over Pinocchio (medians):\n")
    print("| function | call | ns per state | pin loop / this |\n| --- | --- | --- | --- |")
    medians = {}
    for ours, theirs, rest in PAIRS:
        inputs = [x["theta"], *(x[k] for k in rest)]
        rows = list(zip(*inputs))
        peer = getattr(pin, theirs)
        out = np.empty((count, eom.n, eom.n) if ours == "mass_matrix" else (count, eom.n))

        def pin_loop():
            for state in rows:
                peer(model, data, *state)

        getattr(eom, ours)(*(a[:1000] for a in inputs))    # CasADi's map built before timing
        entries = [(f"Python loop over pin.{theirs}", pin_loop, count)]
        for label in ("-O2", "-O2 -march=native"):
            method = getattr(variants[label], ours)
            entries += [(label, lambda m=method: m(*inputs), count),
                        (f"{label}, out=", lambda m=method: m(*inputs, out=out), count)]
        entries.append(("CasADi map (first 1000 states)", lambda: getattr(eom, ours)(*(a[:1000] for a in inputs)), 1000))
        medians.update(table_rows(ours, entries, args.repeats // 2 + 1, per_state=True))
    return medians


def task_space_calls(eom, variants, model, data, args, rng):
    """One call of the hand's pose and Jacobian and of the regressor (eom.compile(frames=...)),
    against Pinocchio's bindings computing the same: after checking that they agree, the
    table and {(function, label): median}."""
    frame, fid = "panda_hand", model.getFrameId("panda_hand")
    fast = eom.compile(cache=args.cache, frames=[frame])
    x = states(rng, eom.n)
    q, v, a = x["theta"], x["dtheta"], x["ddtheta"]
    reorder = np.r_[3:6, 0:3]       # Pinocchio's rows [v; ω], ours [ω; v]

    def placement():
        pin.forwardKinematics(model, data, q)
        return pin.updateFramePlacement(model, data, fid).homogeneous

    pairs = (("frame_pose", lambda: fast.frame_pose(frame, q), "forwardKinematics + updateFramePlacement",
              placement, lambda ours: ours),
             ("frame_jacobian", lambda: fast.frame_jacobian(frame, q), "computeFrameJacobian (LOCAL_WORLD_ALIGNED)",
              lambda: pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED),
              lambda ours: ours[reorder]),
             ("regressor", lambda: fast.regressor(q, v, a), "computeJointTorqueRegressor",
              lambda: pin.computeJointTorqueRegressor(model, data, q, v, a),
              lambda ours: ours[:, :10 * eom.n]))   # the inertial columns: no friction, armature
    print("\nOne call, the hand frame and the regressor, ns (thread CPU), median / min, and the ratio to "
          "Pinocchio's (medians):\n")
    print("| function | call | ns | / pin |\n| --- | --- | --- | --- |")
    medians = {}
    for ours, method, theirs, peer, comparable in pairs:
        mine, reference = comparable(method()), np.array(peer())
        assert np.abs(mine - reference).max() <= 1e-9 * max(1.0, np.abs(reference).max()), (ours, mine, reference)
        entries = [(f"pin.{theirs}", loop(peer, args.number), args.number),
                   ("-O2", loop(method, args.number), args.number)]
        medians.update(table_rows(ours, entries, args.repeats, per_state=False))
    return medians


def summary(single, batch):
    """The issue's targets, from the medians."""
    print("\nTargets (medians; -O2 -march=native is the default, -O2 native=False):\n")
    for ours, theirs, _ in PAIRS:
        print(f"- {ours}: one call {single[ours, '-O2'] / single[ours, f'pin.{theirs}']:.2f} x pin.{theirs} "
              f"(target <= 1.5); batch {batch[ours, '-O2'] * 1e9:.0f} ns per state at -O2, "
              f"{batch[ours, '-O2 -march=native'] * 1e9:.0f} native (target <= 300), "
              f"{batch[ours, f'Python loop over pin.{theirs}'] / batch[ours, '-O2']:.1f} x faster than the loop "
              f"at -O2 (target >= 4); Python's share of one call about "
              f"{(single[ours, '-O2'] - batch[ours, '-O2, out=']) * 1e9:.0f} ns")


def machine():
    lscpu = [line for line in subprocess.run(["lscpu"], capture_output=True, text=True).stdout.splitlines()[:20]
             if not line.startswith("Flags")]
    compiler = subprocess.run([cache.compiler_command()[0], "--version"], capture_output=True,
                              text=True).stdout.splitlines()[0]
    versions = (f"python {platform.python_version()}, numpy {np.__version__}, casadi {ca.__version__}, "
                f"pin {pin.__version__}, {compiler}")
    return "\n".join(lscpu + [versions, f"load average {Path('/proc/loadavg').read_text().split()[:3]}"])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15)
    parser.add_argument("--number", type=int, default=20000, help="calls per sample of one call")
    parser.add_argument("--states", type=int, default=100000, help="states in a batch")
    parser.add_argument("--cache", default=None, help="cache directory (default: the user's)")
    args = parser.parse_args()
    print(machine())
    rng = np.random.default_rng(0)
    eom, variants, model, data = load(args)
    check(eom, variants["-O2"], model, data, rng)
    summary(single_calls(eom, variants, model, data, args, rng), batches(eom, variants, model, data, args, rng))
    task_space_calls(eom, variants, model, data, args, rng)
    print(f"\nload average at the end {Path('/proc/loadavg').read_text().split()[:3]}")


if __name__ == "__main__":
    main()
