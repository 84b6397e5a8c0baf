"""serialdyn's generated C against Pinocchio 4.1's C++, side by side on the same robots.

    python benchmarks/c_vs_pinocchio.py [--robots panda ur5 ...] [--flags "-O3 -march=native"]
        [--flags=-O2] [--rounds 11] [--reps 30] [--formulation recursive] [--loops]
        [--ours-extra -ffast-math] [--std c99] [--snap 1e-10] [--trig libm] [--json PATH]

Robots: the Panda (fingers locked), UR5, Kinova JACO2, xArm7 and Z1 (7 joints, as Pinocchio's
``z1``) of example-robot-data, read by ``sd.from_urdf(..., friction=False)``: Pinocchio's
algorithms have no joint friction. Each robot's C (``sd.generate_c``) and the timing harness
``c_harness/bench.c`` are compiled with gcc and the flags under test, the same compiler and
flags as the Pinocchio side (``pinocchio_cpp/``, cached builds), in GCC's default C dialect:
like the C++ side, it contracts a * b + c into fused multiply-adds under -march=native, which
ISO C (``--std c99``) forbids.

Variants, each reported as such: ``--std c99``; ``--ours-extra`` flags for our side only;
``--snap`` (``sd.from_urdf(snap=...)``: rotations near right angles made exact, a slightly
different robot from Pinocchio's, so ``--check-tol`` may need loosening); ``--trig libm``:
the generated sd_sin(theta[k]) and sd_cos(theta[k]) (branch-free, the generator's default)
rewritten to call libm's sin and cos, as the generator did before.

States: the very states Pinocchio is timed on (``pin_bench check MODEL 1000 1`` prints the
ones ``measure(..., n=1000, seed=1)`` uses), Pinocchio's q turned into joint angles (a
continuous joint's (cos, sin) by atan2). Before any timing, our compiled functions must agree
with Pinocchio's C++ at every one of those states and with the ``pin`` wheel at the first five.

Pairs: inverse_dynamics / rnea, mass_matrix / crba, gravity / computeGeneralizedGravity,
coriolis + gravity (two calls and the sum) / nonLinearEffects, forward_dynamics / aba,
coriolis_matrix / computeCoriolisMatrix; also "bias" (``NAME_bias``, the same C dtheta + g
in one call, as nonLinearEffects is one call) / nonLinearEffects and joint_trig (the n
sine-cosine pairs alone). Rounds alternate our harness and Pinocchio's ``measure()`` (which goes first
alternates too); each side times 30 batches of 1000 states per function, thread CPU time.
The ratio of a cell is the median over rounds of (our median / Pinocchio's median).
"""

import argparse
import hashlib
import importlib.util
import json
import platform
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import serialdyn as sd

HERE = Path(__file__).resolve().parent
HARNESS = HERE / "c_harness" / "bench.c"
BUILD = HERE / "c_harness" / "build"
CC = "gcc"

_spec = importlib.util.spec_from_file_location("pin_run", HERE / "pinocchio_cpp" / "run.py")
pin_run = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(pin_run)

TIPS = {"panda": "panda_hand", "ur5": "wrist_3_link", "kinova": "j2s6s200_link_6",
        "xarm7": "link7", "z1": "gripperMover"}
# ours -> (Pinocchio's, target ratio ours / Pinocchio's)
PAIRS = {
    "inverse_dynamics": ("rnea", 0.25),
    "mass_matrix": ("crba", 0.35),
    "gravity": ("computeGeneralizedGravity", 0.2),
    "coriolis_gravity": ("nonLinearEffects", 0.3),
    "bias": ("nonLinearEffects", 0.3),
    "forward_dynamics": ("aba", 0.35),
    "coriolis_matrix": ("computeCoriolisMatrix", 0.5),
}
# the harness's check output, per state, in order: (name, Pinocchio's, matrix?)
CHECKED = (("inverse_dynamics", "rnea", False), ("mass_matrix", "crba", True),
           ("gravity", "computeGeneralizedGravity", False), ("coriolis_gravity", "nonLinearEffects", False),
           ("bias", "nonLinearEffects", False), ("forward_dynamics", "aba", False),
           ("coriolis_matrix", "computeCoriolisMatrix", True))
CHECK_TOL = 1e-9   # relative to max(1, |Pinocchio's|)
WHEEL_STATES = 5


# ----------------------------------------------------------------- our code

def derive(robot, snap=None):
    path = pin_run.robots_dir() / pin_run.ROBOTS[robot][0]
    return sd.derive(sd.from_urdf(path, tip=TIPS[robot], friction=False, snap=snap))


def _run(command, **kw):
    result = subprocess.run(command, capture_output=True, text=True, **kw)
    if result.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, command))} failed:\n{result.stderr[-3000:]}")
    return result.stdout


def libm_trig(source):
    """The generated C with each joint's sin and cos from libm instead of its branch-free sd_sincos."""
    source = re.sub(r"\bsd_sincos2\((theta\[\d+\]), (theta\[\d+\]), &([^,]+), &([^,]+), &([^,]+), &([^)]+)\);",
                    r"\3 = sin(\1); \4 = cos(\1); \5 = sin(\2); \6 = cos(\2);", source)
    source = re.sub(r"\bsd_sincos\((theta\[\d+\]), &([^,]+), &([^)]+)\);", r"\2 = sin(\1); \3 = cos(\1);", source)
    return re.sub(r"\bsd_(sin|cos)\(theta\[", r"\1(theta[", source)


def build(robot, eom, flags, formulation, loops, trig):
    """(the harness binary, NAME.o, compile seconds of NAME.c) for one robot and flags."""
    with tempfile.TemporaryDirectory() as tmp:
        sd.generate_c(eom, tmp, robot, formulation=formulation, loops=loops)
        header, source = (Path(tmp) / f"{robot}.{ext}" for ext in ("h", "c"))
        code = source.read_text() if trig == "branchless" else libm_trig(source.read_text())
        return harness_binary(robot, header.read_text(), code, HARNESS, flags, formulation)


def harness_binary(robot, header, code, harness, flags, kind, defines=()):
    """(the binary of ``harness`` built on NAME.h and NAME.c given as texts, NAME.o, compile
    seconds of NAME.c), cached under BUILD by the code, the harness, the flags and the
    compiler's version."""
    texts = [header, code, harness.read_text(), (HERE / "c_harness" / "harness.h").read_text(),
             json.dumps([*flags, *defines]), _run([CC, "--version"])]
    key = hashlib.sha256("\0".join(texts).encode()).hexdigest()[:10]
    out = BUILD / f"{robot}-{kind}-{re.sub(r'[^A-Za-z0-9]+', '', ''.join(flags))}-{key}"
    binary, obj = out / harness.stem, out / f"{robot}.o"
    if not binary.exists():
        out.mkdir(parents=True, exist_ok=True)
        (out / f"{robot}.h").write_text(header)
        (out / f"{robot}.c").write_text(code)
        start = time.perf_counter()
        _run([CC, *flags, "-c", f"{robot}.c", "-o", obj.name], cwd=out)
        (out / "compile_seconds").write_text(f"{time.perf_counter() - start:.2f}\n")
        _run([CC, *flags, f"-DROBOT={robot}", *defines, "-include", f"{robot}.h", str(harness),
              obj.name, "-lm", "-o", f"{binary.name}.tmp"], cwd=out)
        (out / f"{binary.name}.tmp").rename(binary)
    return binary, obj, float((out / "compile_seconds").read_text())


def code_size(obj, robot):
    """Bytes of machine code: the whole object (``size``) and per exported function, its
    static parts included (``nm -S``)."""
    text = int(_run(["size", str(obj)]).splitlines()[1].split()[0])
    per_function = {}
    for line in _run(["nm", "-S", str(obj)]).splitlines():
        fields = line.split()
        if len(fields) == 4 and fields[2] in "Tt":
            function = re.sub(r"_part\d+(\..*)?$", "", fields[3]).removeprefix(f"{robot}_")
            per_function[function] = per_function.get(function, 0) + int(fields[1], 16)
    return text, per_function


def trig_angles(source, robot):
    """{function: how many joint angles it takes the sine or cosine of}, static parts included."""
    out = {}
    for name, body in re.findall(rf"^(?:static )?\w+ {robot}_(\w+)(\(.*?^}})", source, re.M | re.S):
        function = re.sub(r"_part\d+$", "", name)
        out.setdefault(function, set()).update(re.findall(r"\b(?:sd_)?(?:sin|cos)\(theta\[(\d+)\]", body))
    return {function: len(angles) for function, angles in out.items()}


# ----------------------------------------------------------------- states and checks

def states(robot, flags, n, seed):
    """Pinocchio's states and its C++ results for ``measure(n=n, seed=seed)``, plus our
    (theta, dtheta, ddtheta, tau) as an array of shape (n, 4, NDOF)."""
    binary = pin_run.build(flags)
    out = json.loads(_run([str(binary), "check", str(pin_run.export_model(robot)), str(n), str(seed)]))
    model = pin_run.wheel_model(robot)
    ours = np.array([[to_theta(model, s["q"]), s["v"], s["a"], s["tau"]] for s in out["states"]])
    return out["states"], ours


def to_theta(model, q):
    """Joint angles from Pinocchio's q: θ_i, or atan2(sin, cos) for a continuous joint."""
    theta = []
    for joint in model.joints[1:]:
        piece = q[joint.idx_q:joint.idx_q + joint.nq]
        theta.append(float(np.arctan2(piece[1], piece[0])) if joint.nq == 2 else piece[0])
    return theta


def ours_at(binary, x, n):
    """Our outputs at the states x (shape (count, 4, n)): {name: array per state}, matrices
    row-major like Pinocchio's."""
    with tempfile.NamedTemporaryFile(suffix=".bin") as f:
        np.ascontiguousarray(x, dtype=float).tofile(f.name)
        values = np.array(_run([str(binary), "check", f.name]).split(), dtype=float)
    values = values.reshape(len(x), -1)
    out, at = {}, 0
    for name, _, matrix in CHECKED:
        size = n * n if matrix else n
        block = values[:, at:at + size]
        out[name] = block.reshape(-1, n, n).transpose(0, 2, 1) if matrix else block
        at += size
    return out


def relative(ours, theirs):
    return float(np.max(np.abs(ours - theirs)) / max(1.0, np.max(np.abs(theirs))))


def check(robot, eom, binary, pin_states, x, tol=CHECK_TOL):
    """Our compiled functions against Pinocchio's C++ at every state and against the wheel
    at the first WHEEL_STATES; returns the largest relative errors, raises past ``tol``."""
    import pinocchio as pin

    model = pin_run.wheel_model(robot)
    assert [j.name for j in eom.chain.joints] == list(model.names)[1:], (robot, list(model.names))
    ours = ours_at(binary, x, eom.n)
    data = model.createData()
    wheel = {"rnea": lambda q, v, a, t: pin.rnea(model, data, q, v, a),
             "crba": lambda q, v, a, t: pin.crba(model, data, q),
             "computeGeneralizedGravity": lambda q, v, a, t: pin.computeGeneralizedGravity(model, data, q),
             "nonLinearEffects": lambda q, v, a, t: pin.nonLinearEffects(model, data, q, v),
             "aba": lambda q, v, a, t: pin.aba(model, data, q, v, t),
             "computeCoriolisMatrix": lambda q, v, a, t: pin.computeCoriolisMatrix(model, data, q, v)}
    errors = {}
    for name, theirs, matrix in CHECKED:
        cpp = worst = 0.0
        for k, state in enumerate(pin_states):
            mine, want = ours[name][k], np.array(state[theirs])
            if theirs == "crba":   # the C++ fills the upper triangle
                mine, want = np.triu(mine), np.triu(want)
            cpp = max(cpp, relative(mine, want))
            if k < WHEEL_STATES:
                q, v, a, t = (np.array(state[key]) for key in ("q", "v", "a", "tau"))
                worst = max(worst, relative(ours[name][k], np.array(wheel[theirs](q, v, a, t))))
        errors[name] = {"cpp": cpp, "wheel": worst}
        if not (cpp <= tol and worst <= tol):
            raise AssertionError(f"{robot} {name}: ours and Pinocchio's {theirs} differ by {max(cpp, worst):.2e} "
                                 f"(relative to max(1, |Pinocchio's|); tolerance {tol:g})")
    return errors


# ----------------------------------------------------------------- timing

def time_ours(binary, states_file, reps):
    return json.loads(_run([str(binary), "bench", str(states_file), str(reps)]))


def interleaved_rounds(binaries, robots, flag_sets, rounds, reps, n, **peer):
    """{flags: {"ours": [...], "pinocchio": [...]}}: our binaries' and Pinocchio's timings, one of
    each per round and flag set, which goes first alternating from round to round (``peer``:
    more arguments of pin_run.measure)."""
    out = {flags: {"ours": [], "pinocchio": []} for flags in flag_sets}
    for r in range(rounds):
        for flags in flag_sets:
            for side in (["ours", "pinocchio"] if r % 2 == 0 else ["pinocchio", "ours"]):
                got = ({robot: time_ours(*binaries[robot, flags], reps) for robot in robots} if side == "ours"
                       else pin_run.measure(robots, flags, n=n, reps=reps, seed=1, **peer))
                out[flags][side].append(got)
        print(f"round {r + 1}/{rounds} done", file=sys.stderr)
    return out


def report(results, robots, summarize, markdown, path):
    """Each robot's summary per flag set into ``results`` (by ``summarize`` of our rounds and
    Pinocchio's), the load after the run, the JSON written to ``path``, the tables printed."""
    for flags, rounds in results["rounds"].items():
        results["summary"][flags] = {robot: summarize([x[robot] for x in rounds["ours"]],
                                                      [x[robot] for x in rounds["pinocchio"]]) for robot in robots}
    results["machine"]["load_average_after"] = open("/proc/loadavg").read().split()[:3]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(results, indent=1))
    print(markdown(results))


def summarize(rounds_ours, rounds_pin):
    """Per function: our and Pinocchio's median of medians and min of minima over rounds,
    and the median over rounds of the ratio of medians."""
    out = {}
    for function, (peer, target) in PAIRS.items():
        mine = [r[function] for r in rounds_ours]
        theirs = [r[peer] for r in rounds_pin]
        ratios = [a["median_ns"] / b["median_ns"] for a, b in zip(mine, theirs)]
        out[function] = {
            "peer": peer, "target": target,
            "ours_median_ns": float(np.median([a["median_ns"] for a in mine])),
            "ours_min_ns": min(a["min_ns"] for a in mine),
            "peer_median_ns": float(np.median([b["median_ns"] for b in theirs])),
            "peer_min_ns": min(b["min_ns"] for b in theirs),
            "ratio": float(np.median(ratios)), "ratio_range": [min(ratios), max(ratios)],
            "ratio_of_minima": min(a["min_ns"] for a in mine) / min(b["min_ns"] for b in theirs),
        }
        out[function]["met"] = out[function]["ratio"] <= target
    trig = [r["joint_trig"]["median_ns"] for r in rounds_ours]
    out["joint_trig"] = {"ours_median_ns": float(np.median(trig)),
                         "ours_min_ns": min(r["joint_trig"]["min_ns"] for r in rounds_ours)}
    return out


def machine():
    lscpu = _run(["lscpu"]).splitlines()
    keep = ("Architecture", "CPU(s):", "Model name", "Thread(s)", "Core(s)", "Socket(s)", "CPU family",
            "Model:", "Stepping", "Hypervisor", "L1d", "L1i", "L2", "L3")
    return {"lscpu": [line for line in lscpu if line.startswith(keep)],
            "gcc": _run([CC, "--version"]).splitlines()[0], "python": platform.python_version(),
            "load_average": open("/proc/loadavg").read().split()[:3]}


def markdown(results):
    lines = []
    for flags, per_robot in results["summary"].items():
        lines += [f"\n`{flags}` — ns per call, ours / Pinocchio's, median (min); ratio = median over rounds "
                  "of the ratio of medians\n",
                  "| robot | function | ours | Pinocchio | ratio | target | met |", "| --- | --- | ---: | ---: | ---: | ---: | --- |"]
        for robot, summary in per_robot.items():
            for function, (peer, target) in PAIRS.items():
                s = summary[function]
                lines.append(f"| {robot} | {function} / {peer} | {s['ours_median_ns']:.0f} ({s['ours_min_ns']:.0f}) | "
                             f"{s['peer_median_ns']:.0f} ({s['peer_min_ns']:.0f}) | {s['ratio']:.3f} | "
                             f"{target} | {'yes' if s['met'] else 'NO'} |")
            t = summary["joint_trig"]
            lines.append(f"| {robot} | joint_trig (n sincos) | {t['ours_median_ns']:.0f} ({t['ours_min_ns']:.0f}) | | | | |")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", nargs="+", default=list(TIPS), choices=list(TIPS))
    ap.add_argument("--flags", action="append", help='repeatable; default "-O3 -march=native" and "-O2"')
    ap.add_argument("--rounds", type=int, default=11)
    ap.add_argument("--reps", type=int, default=30)
    ap.add_argument("--n", type=int, default=1000, help="states per batch")
    ap.add_argument("--formulation", default="recursive", choices=("recursive", "lagrange"))
    ap.add_argument("--loops", action="store_true", help="I and C as loops (generate_c(loops=True))")
    ap.add_argument("--ours-extra", default="", help="flags added to our compile only, e.g. -ffast-math")
    ap.add_argument("--std", help="a C dialect for our side, e.g. c99 (default: GCC's)")
    ap.add_argument("--snap", type=float, help="sd.from_urdf(snap=...): a slightly different robot")
    ap.add_argument("--trig", default="branchless", choices=("libm", "branchless"))
    ap.add_argument("--check-tol", type=float, default=CHECK_TOL)
    ap.add_argument("--json", type=Path, default=BUILD / "results.json")
    args = ap.parse_args(argv)
    flag_sets = args.flags or ["-O3 -march=native", "-O2"]
    extra = args.ours_extra.split() + ([f"-std={args.std}"] if args.std else [])
    results = {"machine": machine(), "argv": sys.argv[1:], "formulation": args.formulation,
               "loops": args.loops, "ours_extra": extra, "snap": args.snap, "trig": args.trig,
               "robots": {}, "rounds": {}, "summary": {}}
    BUILD.mkdir(parents=True, exist_ok=True)
    binaries = {}
    for robot in args.robots:
        eom = derive(robot, args.snap)
        info = results["robots"][robot] = {"n": eom.n}
        for flags in flag_sets:
            binary, obj, seconds = build(robot, eom, flags.split() + extra, args.formulation, args.loops,
                                         args.trig)
            pin_states, x = states(robot, flags, args.n, 1)
            states_file = binary.parent / f"states-{args.n}.bin"
            np.ascontiguousarray(x, dtype=float).tofile(states_file)
            errors = check(robot, eom, binary, pin_states, x, args.check_tol)
            text, per_function = code_size(obj, robot)
            info[flags] = {"build": str(binary.parent), "compile_seconds": seconds, "text_bytes": text, "function_bytes": per_function,
                           "trig_angles": trig_angles((binary.parent / f"{robot}.c").read_text(), robot),
                           "max_relative_error": errors}
            binaries[robot, flags] = binary, states_file
            print(f"{robot} {flags}: checked, largest relative error "
                  f"{max(max(e.values()) for e in errors.values()):.1e}; text {text} bytes", file=sys.stderr)
    results["rounds"] = interleaved_rounds(binaries, args.robots, flag_sets, args.rounds, args.reps, args.n)
    report(results, args.robots, summarize, markdown, args.json)
    print(f"\nall results: {args.json}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
