"""The derivatives of the dynamics: formulations by size, the generated C by time, and
eom.compile() in batches against a Python loop over Pinocchio's derivatives.

    python benchmarks/derivatives.py [--robots panda ur5 ...] [--states 100000] [--loop 20000]
                                     [--repeats 7] [--flags=-O2] [--flags "-O3 -march=native"]
                                     [--pinocchio-cpp]

Robots: the five arms of benchmarks/c_vs_pinocchio.py (the Panda with its fingers locked,
UR5, Kinova JACO2, xArm7, Z1), read with ``friction=False``: Pinocchio's derivatives have
no joint friction. Before any time is taken, serialdyn's values must equal Pinocchio's at
random states (relative 1e-9).

1. Size: casadi.Function.n_instructions() of each formulation of [∂τ/∂θ, ∂τ/∂θ̇] and of
   [∂θ̈/∂θ, ∂θ̈/∂θ̇] (see mechanics/derivatives.py and c/codegen.py), and the C operations
   that generate_c reports for its two functions.
2. C: ns per state of NAME_inverse_dynamics_derivatives and NAME_forward_dynamics_derivatives
   compiled with each --flags, and the compile time of the two functions alone: one state a
   call as Pinocchio computes them, by c_harness/derivatives.c (the harness of
   c_vs_pinocchio.py: 1000 states, each state's matrices written over the last one's, five
   batches a round, checked against eom's values first), and in batches (", batch"), their
   _stacked_batch functions on the same 1000 states in one ctypes call (five calls a round), two states at a time
   where the C pairs them (c/lanes.py).
3. Python: eom.compile()'s two methods on --states states in one call, into new arrays and
   into out= ones, as compiled by default (-O2 -march=native where the compiler takes it) and
   with native=False (-O2 for any CPU of the architecture),
   against a Python loop over pin.computeRNEADerivatives / pin.computeABADerivatives on
   --loop states; the ratio is of the per-state medians.

With --pinocchio-cpp, Pinocchio 4.1's C++ computeRNEADerivatives and computeABADerivatives
(benchmarks/pinocchio_cpp, compiled from its headers with the same flags: minutes the first
time) are timed too, in rounds alternating with ours, on the same 1000 states (its seed 1),
and the ratios ours / Pinocchio's printed, of the medians and of the minima (this shared VM
slows down by up to 1.6 times for seconds at a time, and code near the instruction cache's
size more than Pinocchio's: the minima are each side's own speed). Every entry is timed in
turn within each repeat, with the thread's CPU time; the tables give medians.
"""

import argparse
import ctypes
import platform
import subprocess
import sys
import tempfile
import time
from functools import partial
from pathlib import Path

import casadi as ca
import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

import serialdyn as sd  # noqa: E402
from serialdyn.c import codegen  # noqa: E402
from serialdyn.mechanics import derivatives, newton_euler  # noqa: E402
from instruction_counts import ARMS  # noqa: E402  (the five benchmark arms, beside this script)
from pin_oracle import EXAMPLE_ROBOTS, Oracle  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import c_vs_pinocchio as cvp  # noqa: E402  (Pinocchio's C++ side, its states, running a harness)

FUNCTIONS = ["inverse_dynamics_derivatives", "forward_dynamics_derivatives"]
HARNESS = Path(__file__).resolve().parent / "c_harness" / "derivatives.c"
PEERS = {"inverse_dynamics_derivatives": "computeRNEADerivatives",
         "forward_dynamics_derivatives": "computeABADerivatives"}


def sizes(eom):
    """{formulation: n_instructions} of the inverse dynamics' and the forward dynamics' derivatives."""
    th, dth, ddth, tau_in = eom.theta, eom.dtheta, eom.ddtheta, eom.tau_in
    E = ca.SX.eye(eom.n)

    def count(inputs, *outputs):
        return ca.Function("f", inputs + [eom.params], [ca.densify(o) for o in outputs]).n_instructions()

    state = [th, dth, ddth]
    ne = newton_euler.tau(eom.chain, th, dth, ddth)
    C = codegen.RECURSIVE["C"](eom, None)
    fd = eom.forward_dynamics_expr
    lagrange = [derivatives.tau_wrt_theta(eom.tau, th), derivatives.tau_wrt_dtheta(eom.tau, dth)]
    at_fd = derivatives.at_acceleration(lagrange[0], ddth, fd)
    return {
        "tau: forward mode, Newton-Euler (eom.tau_wrt_*)": count(state, eom.tau_wrt_theta, eom.tau_wrt_dtheta),
        "tau: forward mode, Newton-Euler; 2C + diag(b)": count(
            state, ca.jacobian(ne, th), derivatives.tau_wrt_dtheta_by_coriolis_matrix(C, eom.friction, dth)),
        "tau: reverse mode, Newton-Euler": count(state, ca.jtimes(ne, th, E, True).T, ca.jtimes(ne, dth, E, True).T),
        "tau: forward mode, Lagrange (eom.tau)": count(state, *lagrange),
        "tau: analytical recursions, world frame": count(state, codegen.analytical_tau_derivatives(eom)),
        "tau: forward mode for generate_c, after ca.cse": count(
            state, ca.cse(codegen.RECURSIVE["tau_derivatives"](eom, None))),
        "tau: analytical recursions, after ca.cse": count(state, ca.cse(codegen.analytical_tau_derivatives(eom))),
        "ddtheta: jacobian of FD (Lagrange)": count([th, dth, tau_in], ca.jacobian(fd, th), ca.jacobian(fd, dth)),
        "ddtheta: -I^-1 dtau/dx at FD, dtau/dx of Lagrange": count(
            [th, dth, tau_in], derivatives.ddtheta_wrt(eom.cholesky, at_fd),
            derivatives.ddtheta_wrt(eom.cholesky, lagrange[1])),
        "ddtheta: -I^-1 dtau/dx at FD, of Newton-Euler (eom.ddtheta_wrt_*)": count(
            [th, dth, tau_in], eom.ddtheta_wrt_theta, eom.ddtheta_wrt_dtheta),
    }


def c_operations(eom, name):
    with tempfile.TemporaryDirectory() as tmp:
        source = Path(sd.generate_c(eom, tmp, name, functions=FUNCTIONS)[1]).read_text()
    listing = source.split("operations per call", 1)[1].split("*/", 1)[0]
    return {f: int(listing.split(f"{name}_{f} ")[1].split()[0]) for f in FUNCTIONS}


def build(eom, name, flags, directory):
    """(the loaded library, compile seconds) of the two derivative functions, with batch=True."""
    _, source = sd.generate_c(eom, directory, name, functions=FUNCTIONS, batch=True)
    library = Path(directory) / f"{name}{abs(hash(tuple(flags)))}.so"
    start = time.perf_counter()
    subprocess.run(["gcc", *flags, "-fPIC", "-shared", "-o", str(library), source, "-lm"], check=True)
    return ctypes.CDLL(str(library)), time.perf_counter() - start


def harness(eom, name, flags, directory):
    """(c_harness/derivatives.c built on the robot's two functions, compile seconds of NAME.c)."""
    sd.generate_c(eom, directory, name, functions=FUNCTIONS)
    header, source = (Path(directory) / f"{name}.{ext}" for ext in ("h", "c"))
    binary, _, seconds = cvp.harness_binary(name, header.read_text(), source.read_text(), HARNESS, flags,
                                            "derivatives")
    return binary, seconds


def check_harness(eom, binary, x, directory):
    """The harness's matrices at the first three states of ``x`` against eom's (CasADi's) to 1e-9."""
    few = Path(directory) / "few"
    np.ascontiguousarray(x[:3]).tofile(few)
    values = np.array(cvp._run([str(binary), "check", str(few)]).split(), dtype=float)
    ours = values.reshape(3, 5, eom.n, eom.n).transpose(1, 0, 3, 2)   # column-major in C
    theta, dtheta, ddtheta, tau = x[:3].transpose(1, 0, 2)
    theirs = (eom.inverse_dynamics_derivatives(theta, dtheta, ddtheta)
              + eom.forward_dynamics_derivatives(theta, dtheta, tau))
    for a, b in zip(ours, theirs):
        assert np.max(np.abs(a - b)) <= 1e-9 * np.max(np.abs(b)), "the harness and eom disagree"


def harness_round(binary, path, label):
    """One round of the harness: {"<function> <label>": (median, minimum ns a call)} over 5 batches."""
    result = cvp.time_ours(binary, path, 5)
    return {f"{f} {label}": (result[f]["median_ns"], result[f]["min_ns"]) for f in FUNCTIONS}


def c_timer(dll, name, function, n, states, outputs):
    batch = getattr(dll, f"{name}_{function}_stacked_batch")
    batch.restype = ctypes.c_int
    out = np.empty((len(states[0]), outputs * n * n))
    args = [ctypes.c_int(len(states[0]))] + [ctypes.c_void_p(x.ctypes.data) for x in states]
    args += [None, ctypes.c_void_p(out.ctypes.data)]

    def run():
        """(median, minimum) ns a state over five batches, as harness_round gives the harness's."""
        samples = []
        for _ in range(5):
            start = time.thread_time()
            assert batch(*args) == 0
            samples.append((time.thread_time() - start) / len(out) * 1e9)   # out referenced: kept alive
        return median(samples), min(samples)
    return run


def python_timers(compiled, oracle, states, loop):
    """Per-state timers of each Compiled in ``compiled`` (label -> object) on all of
    ``states``, into new arrays and into out= ones, and of the loops over Pinocchio's."""
    theta, dtheta, ddtheta, tau = states
    model, data = oracle.model, oracle.data
    qs = [oracle.q(t) for t in theta[:loop]]
    N, n = theta.shape
    out = tuple(np.empty((N, n, n)) for _ in range(3))

    def per_state(f, count):
        def run():
            start = time.thread_time()
            f()
            return (time.thread_time() - start) / count * 1e6
        return run

    def rnea_loop():
        for k in range(loop):
            pin.computeRNEADerivatives(model, data, qs[k], dtheta[k], ddtheta[k])

    def aba_loop():
        for k in range(loop):
            pin.computeABADerivatives(model, data, qs[k], dtheta[k], tau[k])

    timers = {}
    for label, fast in compiled.items():
        timers[f"inverse: serialdyn {label}"] = per_state(
            lambda fast=fast: fast.inverse_dynamics_derivatives(theta, dtheta, ddtheta), N)
        timers[f"inverse: serialdyn {label}, out="] = per_state(
            lambda fast=fast: fast.inverse_dynamics_derivatives(theta, dtheta, ddtheta, out=out[:2]), N)
        timers[f"forward: serialdyn {label}"] = per_state(
            lambda fast=fast: fast.forward_dynamics_derivatives(theta, dtheta, tau), N)
        timers[f"forward: serialdyn {label}, out="] = per_state(
            lambda fast=fast: fast.forward_dynamics_derivatives(theta, dtheta, tau, out=out), N)
    timers["inverse: loop over pin.computeRNEADerivatives"] = per_state(rnea_loop, loop)
    timers["forward: loop over pin.computeABADerivatives"] = per_state(aba_loop, loop)
    return timers


def check(eom, oracle, rng):
    for _ in range(3):
        theta, dtheta, ddtheta, tau = (rng.uniform(-2, 2, eom.n) for _ in range(4))
        q = oracle.q(theta)
        ours = eom.inverse_dynamics_derivatives(theta, dtheta, ddtheta)
        # copies: the bindings return views of data, which the next call overwrites
        theirs = tuple(x.copy() for x in pin.computeRNEADerivatives(oracle.model, oracle.data, q, dtheta, ddtheta)[:2])
        ours += eom.forward_dynamics_derivatives(theta, dtheta, tau)[:2]
        theirs += pin.computeABADerivatives(oracle.model, oracle.data, q, dtheta, tau)[:2]
        for a, b in zip(ours, theirs):
            assert np.max(np.abs(a - b)) <= 1e-9 * np.max(np.abs(b)), "serialdyn and Pinocchio disagree"


def median(values):
    return float(np.median(values))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--robots", nargs="+", default=list(ARMS), choices=list(ARMS))
    parser.add_argument("--states", type=int, default=100_000)
    parser.add_argument("--loop", type=int, default=20_000)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--flags", action="append", default=None)
    parser.add_argument("--cache", default=None, help="eom.compile()'s cache directory")
    parser.add_argument("--pinocchio-cpp", action="store_true", help="also time Pinocchio's C++ derivatives")
    args = parser.parse_args()
    flag_sets = [f.split() for f in (args.flags or ["-O2", "-O3 -march=native"])]
    print(f"python {platform.python_version()}, casadi {ca.__version__}, pinocchio {pin.__version__}, "
          f"{subprocess.run(['gcc', '--version'], capture_output=True, text=True).stdout.splitlines()[0]}")
    rng = np.random.default_rng(1)
    pin_run = cvp.pin_run if args.pinocchio_cpp else None
    with tempfile.TemporaryDirectory() as tmp:
        for robot in args.robots:
            path, tip = ARMS[robot]
            eom = sd.derive(sd.from_urdf(EXAMPLE_ROBOTS / path, tip=tip, friction=False))
            oracle = Oracle.from_urdf(EXAMPLE_ROBOTS / path, tip, friction=False)
            check(eom, oracle, rng)
            print(f"\n## {robot} (n = {eom.n})\n\nn_instructions:")
            for label, count in sizes(eom).items():
                print(f"  {label:<66} {count:>7}")
            print("C operations (generate_c):", c_operations(eom, robot))

            # (1000, 4, n): θ, θ̇, θ̈, τ; with Pinocchio's C++, the very states it is timed on
            x = (cvp.states(robot, " ".join(flag_sets[0]), 1000, 1)[1] if pin_run
                 else rng.uniform(-2, 2, (1000, 4, eom.n)))
            path = Path(tmp) / f"{robot}.states"
            np.ascontiguousarray(x).tofile(path)
            theta, dtheta, ddtheta, tau = (np.ascontiguousarray(x[:, k]) for k in range(4))
            rounds, compile_seconds = [], {}
            for flags in flag_sets:
                label = " ".join(flags)
                # one state a call into the same matrices, as Pinocchio's (c_harness/derivatives.c)
                binary, compile_seconds[label] = harness(eom, robot, flags, tmp)
                check_harness(eom, binary, x, tmp)
                rounds.append(partial(harness_round, binary, path, label))
                # and the batches, two states at a time where they pair (c/lanes.py)
                dll, compile_seconds[label + ", batch"] = build(eom, robot, flags, tmp)
                for function, outputs, third in zip(FUNCTIONS, (2, 3), (ddtheta, tau)):
                    timer = c_timer(dll, robot, function, eom.n, [theta, dtheta, third], outputs)
                    rounds.append(lambda key=f"{function} {label}, batch", timer=timer: {key: timer()})
            samples, fastest = {}, {}
            peer = {f"{PEERS[f]} {' '.join(flags)}": [] for flags in flag_sets for f in FUNCTIONS}
            peer_min = {key: [] for key in peer}
            for _ in range(args.repeats):
                for run in rounds:
                    for key, (middle, least) in run().items():
                        samples.setdefault(key, []).append(middle)
                        fastest.setdefault(key, []).append(least)
                for flags in flag_sets if args.pinocchio_cpp else ():
                    theirs = pin_run.measure([robot], " ".join(flags), n=1000, reps=5)[robot]
                    for f in FUNCTIONS:
                        peer[f"{PEERS[f]} {' '.join(flags)}"].append(theirs[PEERS[f]]["median_ns"])
                        peer_min[f"{PEERS[f]} {' '.join(flags)}"].append(theirs[PEERS[f]]["min_ns"])
            print("C, ns per state (median):")
            for key, values in samples.items():
                print(f"  {key:<50} {median(values):>9.0f}")
            for key, values in peer.items() if args.pinocchio_cpp else ():
                function, flags = [f for f in FUNCTIONS if PEERS[f] == key.split()[0]][0], key.split(" ", 1)[1]
                ratio, batch = (median(samples[f"{function} {flags}{kind}"]) / median(values) for kind in ("", ", batch"))
                least, least_batch = (min(fastest[f"{function} {flags}{kind}"]) / min(peer_min[key])
                                      for kind in ("", ", batch"))
                print(f"  Pinocchio C++ {key:<36} {median(values):>9.0f}   ours / Pinocchio {ratio:.2f} one state "
                      f"a call, {batch:.2f} in batches; minima {least:.2f}, {least_batch:.2f}")
            print("compile seconds of the two functions:", {k: round(v, 1) for k, v in compile_seconds.items()})

            if robot != args.robots[0]:
                continue
            compiled = {}
            for options in ({}, {"native": False}):
                fast = eom.compile(cache=args.cache, **options)
                compiled[f"eom.compile({', '.join(f'{k}={v}' for k, v in options.items())}) {' '.join(fast.flags)}"] = fast
            big = [rng.uniform(-2, 2, (args.states, eom.n)) for _ in range(4)]
            timers = python_timers(compiled, oracle, big, args.loop)
            samples = {k: [] for k in timers}
            for _ in range(max(3, args.repeats // 2)):
                for key, run in timers.items():
                    samples[key].append(run())
            medians = {k: median(v) for k, v in samples.items()}
            print(f"Python, us per state (median), batch of {args.states} against a loop over {args.loop}:")
            for key, value in medians.items():
                print(f"  {key:<66} {value:>9.3f}")
            for what in ("inverse", "forward"):
                theirs = medians[f"{what}: loop over pin.{PEERS[what + '_dynamics_derivatives']}"]
                for label in compiled:
                    for kind in ("", ", out="):
                        mine = medians[f"{what}: serialdyn {label}{kind}"]
                        print(f"  {what}, {label}{kind}: Pinocchio loop / serialdyn batch = {theirs / mine:.1f}x")

if __name__ == "__main__":
    main()
