"""Derivation time and expression size: serialdyn against sympy.physics.mechanics and adam.

    python benchmarks/derivation.py [--parts sympy adam chains] [--repeats 7]
                                    [--sympy-repeats 3] [--max-n 7] [--cap 120]

1. sympy: the fully symbolic planar n-link arm, n = 2..max-n. serialdyn (sd.planar, derive,
   the tau, I and gravity Functions) against LagrangesMethod and KanesMethod on the same arm
   (mass centres at midpoints, centroidal inertia I_i about z, gravity g along -Y), each
   giving its mass matrix M and forcing f (M ddtheta = f). Both are evaluated at a random
   state and must agree (I = M, coriolis + gravity = -f) before any number is printed.
2. adam: the Panda URDF (fingers locked), adam-robotics' CasADi backend (mass matrix, bias
   force, gravity Functions) against serialdyn's I, coriolis + gravity and gravity.
3. chains: serialdyn alone, tau and gravity of random chains up to 64 links, and every term
   of the Panda.

Each measurement runs in a freshly forked process (SymPy's cache starts cold for every
repeat, as it would for a user; neither side inherits the other's work), ours and the peer's
interleaved, timed with the thread's CPU time (time.thread_time). A SymPy step that uses more
than --cap CPU seconds is killed (RLIMIT_CPU) and reported as "> cap".
"""

import argparse
import importlib.metadata
import math
import multiprocessing
import platform
import resource
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import casadi as ca
import numpy as np
import sympy as sp
from sympy.physics import mechanics as me

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

import serialdyn as sd  # noqa: E402
from random_chains import random_chain  # noqa: E402

PANDA = Path(importlib.metadata.distribution("example-robot-data").locate_file(
    "cmeel.prefix/share/example-robot-data/robots/panda_description/urdf/panda.urdf"))
PANDA_JOINTS = [f"panda_joint{i}" for i in range(1, 8)]
PANDA_TERMS = ("I", "h", "gamma", "gravity", "C", "tau", "forward_dynamics", "T", "V")
CHAIN_SIZES = (2, 3, 4, 6, 8, 12, 16, 24, 32, 48, 64)
NOT_OPERATIONS = (ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST)


# Running one measurement in isolation

def isolated(task, *args, cap=None):
    """Merge the dicts that the generator task(*args) yields, run in a forked process.

    Each step may use ``cap`` CPU seconds; a step killed by the cap leaves "capped" set.
    """
    receive, send = multiprocessing.get_context("fork").Pipe(duplex=False)
    process = multiprocessing.get_context("fork").Process(target=_child, args=(send, task, args, cap))
    process.start()
    send.close()
    result = {}
    while True:
        try:
            result.update(receive.recv())
        except EOFError:
            break
    process.join()
    if process.exitcode == -signal.SIGXCPU:
        result["capped"] = True
    elif process.exitcode != 0:
        raise RuntimeError(f"{task.__name__}{args} failed with exit code {process.exitcode}")
    return result


def _child(send, task, args, cap):
    steps = task(*args)
    while True:
        if cap is not None:
            used = resource.getrusage(resource.RUSAGE_SELF)
            soft = math.ceil(used.ru_utime + used.ru_stime + cap)
            resource.setrlimit(resource.RLIMIT_CPU, (soft, resource.getrlimit(resource.RLIMIT_CPU)[1]))
        try:
            send.send(next(steps))
        except StopIteration:
            break
    send.close()


def timed(build):
    """(build(), thread CPU seconds it took)."""
    start = time.thread_time()
    value = build()
    return value, time.thread_time() - start


# Expression sizes

def operations(function):
    """Arithmetic instructions of a casadi.Function: n_instructions() less inputs, outputs, constants."""
    return sum(function.instruction_id(k) not in NOT_OPERATIONS for k in range(function.n_instructions()))


def with_cse(function):
    return ca.Function(function.name(), function.sx_in(), function.call(function.sx_in()), {"cse": True})


def sympy_sizes(expressions):
    """count_ops of the expressions, and of their common subexpressions plus what remains after cse."""
    replacements, reduced = sp.cse(expressions)
    return sp.count_ops(expressions), sp.count_ops([r for _, r in replacements]) + sp.count_ops(reduced)


# 1. The planar arm: serialdyn against sympy.physics.mechanics

def sympy_planar(n, prefix=""):
    """The planar nR arm of sd.planar(n) in sympy.physics.mechanics: frames, points, bodies, loads."""
    q = me.dynamicsymbols(f"{prefix}q1:{n + 1}")
    a, m, inertia = (sp.symbols(f"{prefix}{s}1:{n + 1}") for s in ("a", "m", "I"))
    g = sp.Symbol(prefix + "g")
    world = me.ReferenceFrame("N")
    origin = me.Point("O")
    origin.set_vel(world, 0)
    frame, joint, bodies, loads = world, origin, [], []
    for i in range(n):
        link = me.ReferenceFrame(f"A{i + 1}")
        link.orient_axis(frame, frame.z, q[i])
        centre = joint.locatenew(f"G{i + 1}", a[i] / 2 * link.x)
        centre.v2pt_theory(joint, world, link)
        body = me.RigidBody(f"B{i + 1}", centre, link, m[i], (me.inertia(link, 0, 0, inertia[i]), centre))
        body.potential_energy = m[i] * g * centre.pos_from(origin).dot(world.y)
        bodies.append(body)
        loads.append((centre, -m[i] * g * world.y))
        following = joint.locatenew(f"P{i + 1}", a[i] * link.x)
        following.v2pt_theory(joint, world, link)
        frame, joint = link, following
    return q, world, bodies, loads


def lagranges_method(n, prefix=""):
    """M and f of M q'' = f, by LagrangesMethod with L = T - V (gravity as potential energy)."""
    q, world, bodies, _ = sympy_planar(n, prefix)
    method = me.LagrangesMethod(me.Lagrangian(world, *bodies), q, frame=world)
    method.form_lagranges_equations()
    return method.mass_matrix, method.forcing, q, [qi.diff() for qi in q]


def kanes_method(n, prefix=""):
    """M and f of M u' = f, by KanesMethod with u = q' (gravity as applied forces)."""
    q, world, bodies, loads = sympy_planar(n, prefix)
    u = me.dynamicsymbols(f"{prefix}u1:{n + 1}")
    method = me.KanesMethod(world, q_ind=q, u_ind=u, kd_eqs=[qi.diff() - ui for qi, ui in zip(q, u)])
    method.kanes_equations(bodies, loads)
    return method.mass_matrix, method.forcing, q, u


SYMPY_METHODS = {"Lagrange": lagranges_method, "Kane": kanes_method}


def sympy_task(method, n, state=None):
    (mass, forcing, q, speeds), seconds = timed(lambda: SYMPY_METHODS[method](n))
    yield {"seconds": seconds}
    if state is None:
        return
    theta, dtheta, params = state
    # Plain symbols for q(t) and q'(t) or u(t): xreplace swaps whole subtrees, derivatives intact.
    values = dict(zip(q, theta)) | dict(zip(speeds, dtheta)) | {sp.Symbol(k): v for k, v in params.items()}
    plain = {x: sp.Dummy() for x in values}
    evaluate = sp.lambdify(list(plain.values()), [mass.xreplace(plain), forcing.xreplace(plain)], "numpy")
    mass_value, forcing_value = evaluate(*values.values())
    yield {"I_value": np.array(mass_value, float), "bias_value": -np.array(forcing_value, float).reshape(-1)}
    ops, cse_ops = sympy_sizes(list(mass) + list(forcing))
    yield {"ops": ops, "cse_ops": cse_ops}


def planar_functions(n):
    eom = sd.derive(sd.planar(n))
    return eom, {term: eom.function(term) for term in ("tau", "I", "gravity")}


def ours_planar_task(n, state=None):
    (eom, functions), seconds = timed(lambda: planar_functions(n))
    yield {"seconds": seconds}
    if state is None:
        return
    theta, dtheta, params = state
    both = ca.Function("I_bias", [eom.theta, eom.dtheta, eom.params], [eom.I, eom.coriolis + eom.gravity])
    yield {term: f.n_instructions() for term, f in functions.items()} | {
        "ops": operations(both), "cse_ops": operations(with_cse(both)),
        "I_value": eom.mass_matrix(theta, params=params),
        "bias_value": eom.evaluate("coriolis", theta=theta, dtheta=dtheta, params=params)
        + eom.evaluate("gravity", theta=theta, params=params)}


def planar_state(n, rng):
    params = {f"{s}{i + 1}": rng.uniform(*bounds) for s, bounds in
              (("a", (0.5, 1.5)), ("m", (1.0, 5.0)), ("I", (0.05, 0.5))) for i in range(n)}
    return rng.uniform(-np.pi, np.pi, n), rng.uniform(-2, 2, n), params | {"g": 9.81}


def compare_sympy(args):
    rng = np.random.default_rng(5)
    for method, build in SYMPY_METHODS.items():
        build(2, prefix="warm_")  # SymPy's first use pays lazy imports; other names leave the cache cold
    planar_functions(2)
    print(f"\n## 1. Planar n-link arm: serialdyn vs sympy.physics.mechanics "
          f"(thread CPU s, median / min; cap {args.cap:g} s)")
    times, sizes = {}, {}
    for n in range(2, args.max_n + 1):
        state = planar_state(n, rng)
        times[n] = {"ours": [], **{m: [] for m in SYMPY_METHODS}}
        for repeat in range(max(args.repeats, args.sympy_repeats)):
            first = state if repeat == 0 else None
            runs = [("ours", ours_planar_task, (n, first), None)] if repeat < args.repeats else []
            runs += [(m, sympy_task, (m, n, first), args.cap) for m in SYMPY_METHODS
                     if repeat < args.sympy_repeats and not _gave_up(times[n][m])
                     and not _gave_up(times.get(n - 1, {}).get(m, []))]
            for who, task, task_args, cap in runs:
                result = isolated(task, *task_args, cap=cap)
                times[n][who].append(result.get("seconds"))
                if len(result) > 1:
                    sizes.setdefault(n, {})[who] = result
        for m in SYMPY_METHODS:
            if _gave_up(times.get(n - 1, {}).get(m, [])):
                times[n][m] = [None]
        _check_agreement(sizes[n], n)
        print(f"n = {n}: " + ", ".join(f"{k} {_median_min(v, args.cap)}" for k, v in times[n].items()), flush=True)
    _print_planar_tables(times, sizes, args.cap)


def _gave_up(samples):
    return any(s is None for s in samples)


def _check_agreement(results, n):
    ours = results["ours"]
    for method in SYMPY_METHODS:
        if "I_value" not in results.get(method, {}):
            continue
        for key in ("I_value", "bias_value"):
            error = np.max(np.abs(results[method][key] - ours[key]))
            if not error < 1e-9 * max(1.0, np.max(np.abs(ours[key]))):
                raise AssertionError(f"n = {n}: {method}'s {key} differs from serialdyn's by {error:.3g}")
        results[method]["agrees"] = True


def _print_planar_tables(times, sizes, cap):
    print("\n| n | serialdyn ms | LagrangesMethod s | KanesMethod s | Lagrange / ours | Kane / ours |")
    print("| --- | --- | --- | --- | --- | --- |")
    for n, row in times.items():
        ours = np.median(row["ours"])
        cells = [_median_min(row["ours"], cap, scale=1e3)]
        cells += [_median_min(row[m], cap) for m in SYMPY_METHODS]
        cells += [_ratio(row[m], ours, cap) for m in SYMPY_METHODS]
        print(f"| {n} | " + " | ".join(cells) + " |")
    print("\nExpression size. serialdyn: n_instructions() of the tau, I, gravity Functions, and the"
          "\narithmetic operations of one Function giving I and coriolis + gravity (the same quantities"
          "\nas SymPy's M and -f), without / with CasADi cse. SymPy: count_ops of M and f, without / after cse.")
    print("\n| n | tau | I | gravity | ours I, bias ops | ours cse "
          "| Lagrange ops | Lagrange cse | Kane ops | Kane cse |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for n, row in sizes.items():
        ours = row["ours"]
        cells = [ours[k] for k in ("tau", "I", "gravity", "ops", "cse_ops")]
        for method in SYMPY_METHODS:
            cells += [row.get(method, {}).get(k, "not reached") for k in ("ops", "cse_ops")]
        print(f"| {n} | " + " | ".join(str(c) for c in cells) + " |")
    checked = {n: [m for m in SYMPY_METHODS if row.get(m, {}).get("agrees")] for n, row in sizes.items()}
    print("\nagreement with serialdyn at a random state (I = M, coriolis + gravity = -f, rel. 1e-9): "
          + "; ".join(f"n = {n}: {', '.join(m) or 'not reached'}" for n, m in checked.items()))


# 2. The Panda: serialdyn against adam-robotics

def adam_urdf():
    """The Panda URDF with every joint off the 7 arm joints made fixed (the fingers, locked at 0).

    adam 0.5.0 builds a prismatic joint's motion subspace as 12x1 even when the joint is not
    actuated, so its crba fails on the Panda as shipped; fixed joints are what locked means.
    The <dynamics> attributes outside the URDF standard (D, K, mu_*) go too: its parser warns
    about each of them.
    """
    root = ET.parse(PANDA).getroot()
    for joint in root.iter("joint"):
        if joint.get("type") != "fixed" and joint.get("name") not in PANDA_JOINTS:
            joint.set("type", "fixed")
        for dynamics in joint.iter("dynamics"):
            for key in set(dynamics.attrib) - {"damping", "friction"}:
                del dynamics.attrib[key]
    return ET.tostring(root, encoding="unicode")


def adam_functions(urdf, cse):
    from adam.casadi import KinDynComputations

    options = {"jit": False, "cse": cse}
    kindyn = KinDynComputations(urdf, PANDA_JOINTS, gravity=np.array([0, 0, -9.81, 0, 0, 0]), f_opts=options)
    return {"I": kindyn.mass_matrix_fun(), "bias": kindyn.bias_force_fun(), "gravity": kindyn.gravity_term_fun()}


def ours_panda_functions(cse):
    eom = sd.derive(sd.from_urdf(PANDA, tip="panda_hand"))
    options = {"cse": cse}
    # Without friction, as adam's bias force (the URDF's joint damping is a separate term here).
    return {"I": ca.Function("I", [eom.theta], [eom.I], options),
            "bias": ca.Function("bias", [eom.theta, eom.dtheta], [eom.coriolis + eom.gravity], options),
            "gravity": ca.Function("gravity", [eom.theta], [eom.gravity], options)}


def panda_task(who, cse, urdf):
    functions, seconds = timed(lambda: adam_functions(urdf, cse) if who == "adam" else ours_panda_functions(cse))
    yield {"seconds": seconds} | {term: f.n_instructions() for term, f in functions.items()}


def fixed_base(functions):
    """adam's Functions at base pose 1 and base velocity 0, joint rows/columns only, as Functions."""
    q, dq = ca.SX.sym("q", 7), ca.SX.sym("dq", 7)
    base = ca.DM.eye(4)
    return {"I": ca.Function("I", [q], [functions["I"](base, q)[6:, 6:]]),
            "bias": ca.Function("bias", [q, dq], [functions["bias"](base, q, ca.DM.zeros(6), dq)[6:]]),
            "gravity": ca.Function("gravity", [q], [functions["gravity"](base, q)[6:]])}


def compare_adam(args):
    print("\n## 2. Panda: serialdyn vs adam-robotics (CasADi backend)")
    try:
        from adam.casadi import KinDynComputations  # noqa: F401
    except ImportError as error:
        print(f"skipped: adam-robotics is not installed ({error}); `pip install adam-robotics liecasadi`")
        return
    urdf = adam_urdf()
    variants = [(who, cse) for who in ("ours", "adam") for cse in (False, True)]
    runs = {v: [] for v in variants}
    for _ in range(args.repeats):
        for variant in variants:
            runs[variant].append(isolated(panda_task, *variant, urdf))
    reduced = fixed_base(adam_functions(urdf, cse=False))
    _check_panda(reduced, ours_panda_functions(cse=False))
    print("adam's mass matrix, bias force and gravity"
          " agree with serialdyn's I, coriolis + gravity, gravity at a random state (rel. 1e-9)")
    print("\n| variant | derive s (median / min) | I | bias | gravity | adam / ours (median) |")
    print("| --- | --- | --- | --- | --- | --- |")
    for who, cse in variants:
        samples = [r["seconds"] for r in runs[who, cse]]
        ours = np.median([r["seconds"] for r in runs["ours", cse]])
        ratio = f"{np.median(samples) / ours:.2f}" if who == "adam" else "-"
        counts = [runs[who, cse][0][k] for k in ("I", "bias", "gravity")]
        label = ("serialdyn" if who == "ours" else "adam, floating base") + (", cse" if cse else "")
        print(f"| {label} | {_median_min(samples, None)} | " + " | ".join(map(str, counts)) + f" | {ratio} |")
    for label, functions in (("", reduced), (", cse", {k: with_cse(f) for k, f in reduced.items()})):
        print(f"| adam at fixed base{label} | - | "
              + " | ".join(str(functions[k].n_instructions()) for k in ("I", "bias", "gravity")) + " | - |")
    print("I, bias, gravity: n_instructions(). adam's Functions are floating-base: M is 13x13, the bias"
          "\nand gravity 13 rows; 'at fixed base' evaluates them at base pose 1, base velocity 0 and keeps"
          "\nthe joint rows, which CasADi folds.")


def _check_panda(adam, ours):
    rng = np.random.default_rng(7)
    theta, dtheta = rng.uniform(-2, 2, 7), rng.uniform(-2, 2, 7)
    for term in ("I", "bias", "gravity"):
        inputs = [theta, dtheta][:ours[term].n_in()]
        theirs, mine = np.array(adam[term](*inputs)), np.array(ours[term](*inputs))
        error = np.max(np.abs(theirs - mine))
        if not error < 1e-9 * max(1.0, np.max(np.abs(mine))):
            raise AssertionError(f"Panda: adam's {term} differs from serialdyn's by {error:.3g}")


# 3. serialdyn alone: long chains and every term of the Panda

def chain_task(n):
    chain = random_chain(n, np.random.default_rng(n), prismatic=0.2)
    functions, seconds = timed(lambda: _functions(sd.derive(chain), ("tau", "gravity")))
    yield {"seconds": seconds} | {term: f.n_instructions() for term, f in functions.items()}


def _functions(eom, terms):
    return {term: eom.function(term) for term in terms}


def panda_terms_task():
    start = time.thread_time()
    chain = sd.from_urdf(PANDA, tip="panda_hand")
    loaded = time.thread_time()
    eom = sd.derive(chain)
    steps = {"from_urdf": loaded - start, "derive (kinematics)": time.thread_time() - loaded}
    sizes = {}
    for term in PANDA_TERMS:
        before = time.thread_time()
        sizes[term] = eom.function(term).n_instructions()
        steps[term] = time.thread_time() - before
    yield {"seconds": time.thread_time() - start, "steps": steps, "sizes": sizes}


def own_derivation(args):
    print("\n## 3. serialdyn alone: random chains (tau and gravity Functions), thread CPU s")
    print("\n| n | derive s (median / min) | tau instructions | gravity instructions |")
    print("| --- | --- | --- | --- |")
    rows = {}
    for n in CHAIN_SIZES:
        runs = [isolated(chain_task, n) for _ in range(args.chain_repeats)]
        rows[n] = np.median([r["seconds"] for r in runs])
        print(f"| {n} | {_median_min([r['seconds'] for r in runs], None)} | {runs[0]['tau']} | {runs[0]['gravity']} |",
              flush=True)
    ns = np.array([n for n in rows if n >= 8], float)
    slope = np.polyfit(np.log(ns), np.log([rows[n] for n in ns.astype(int)]), 1)[0]
    print(f"time grows as n^{slope:.2f} (n = 8..64); n = 64: {rows[64]:.2f} s (target <= 5 s)")

    runs = [isolated(panda_terms_task) for _ in range(args.repeats)]
    total = [r["seconds"] for r in runs]
    print(f"\nPanda, every term ({', '.join(PANDA_TERMS)}), from the URDF: {_median_min(total, None)} s"
          " (target <= 0.5 s)")
    print("\n| step | ms (median) | instructions |")
    print("| --- | --- | --- |")
    for step in runs[0]["steps"]:
        print(f"| {step} | {1e3 * np.median([r['steps'][step] for r in runs]):.1f} | "
              f"{runs[0]['sizes'].get(step, '-')} |")


# Reporting

def _median_min(samples, cap, scale=1.0):
    if not samples:
        return "-"
    if _gave_up(samples):
        return f"> {cap:g}"
    digits = 1 if scale != 1.0 else 3
    return f"{scale * np.median(samples):.{digits}f} / {scale * np.min(samples):.{digits}f}"


def _ratio(samples, ours, cap):
    if _gave_up(samples):
        return f"> {cap / ours:.0f}"
    return f"{np.median(samples) / ours:.0f}"


def machine():
    lscpu = [line for line in subprocess.run(["lscpu"], capture_output=True, text=True).stdout.splitlines()[:20]
             if not line.startswith("Flags")]
    versions = f"python {platform.python_version()}, casadi {ca.__version__}, sympy {sp.__version__}"
    try:
        versions += f", adam-robotics {importlib.metadata.version('adam-robotics')}"
    except importlib.metadata.PackageNotFoundError:
        pass
    return "\n".join(lscpu + [versions])


PARTS = {"sympy": compare_sympy, "adam": compare_adam, "chains": own_derivation}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--parts", nargs="+", choices=list(PARTS), default=list(PARTS))
    parser.add_argument("--repeats", type=int, default=7, help="repeats of serialdyn and adam runs")
    parser.add_argument("--sympy-repeats", type=int, default=3)
    parser.add_argument("--chain-repeats", type=int, default=3)
    parser.add_argument("--max-n", type=int, default=7, help="largest planar arm")
    parser.add_argument("--cap", type=float, default=120, help="CPU seconds per SymPy step")
    args = parser.parse_args()
    print(machine())
    for part in args.parts:
        PARTS[part](args)


if __name__ == "__main__":
    main()
