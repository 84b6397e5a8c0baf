"""serialdyn's generated frame functions and regressors against Pinocchio 4.1's C++.

    python benchmarks/frames_regressor_cpp.py [--robots panda ur5 ...] [--flags "-O3 -march=native"]
        [--flags=-O2] [--rounds 7] [--reps 30] [--json PATH]

Robots and tip frames: those of benchmarks/c_vs_pinocchio.py (the Panda with its fingers
locked and its hand, UR5, Kinova JACO2, xArm7, Z1), read the same way. Our side:
``sd.generate_c(eom, dir, name, functions=["regressor", "base_regressor"], frames=[tip],
base=sd.regressor(eom).base)``, timed by ``c_harness/frames_regressor.c``; Pinocchio's:
``pinocchio_cpp/`` with the tip frame added to the model file (``measure(..., frames=...)``),
compiled from its headers with the same gcc and flags.

Pairs (ours / Pinocchio's):
  pose                  NAME_pose_F        / forwardKinematics(q) + updateFramePlacement
  jacobian              NAME_jacobian_F    / computeFrameJacobian(q, LOCAL_WORLD_ALIGNED)
  pose_jacobian         NAME_pose_jacobian_F / computeFrameJacobian (which leaves both in data)
  jacobian_dot_dtheta   NAME_jacobian_dot_dtheta_F / forwardKinematics(q, v, 0) +
                                             getFrameClassicalAcceleration(LOCAL_WORLD_ALIGNED)
  regressor             NAME_regressor     / computeJointTorqueRegressor
  base_regressor        NAME_base_regressor / computeJointTorqueRegressor
Our regressor has 13 columns a joint (friction and armature after the 10 inertial ones),
Pinocchio's 10; the base regressor has b columns in all (the base parameters).

States: the very states Pinocchio is timed on (``pin_bench check``), as in
c_vs_pinocchio.py. Before any timing, ours must agree with Pinocchio's C++ at every one of
them and with the ``pin`` wheel at the first five (relative 1e-9 of max(1, |Pinocchio's|));
the regressor's first 10 n columns against Pinocchio's, the base regressor through
Y_B β = Y π at the robot's parameters. Rounds alternate our harness and Pinocchio's
``measure()``; each side times 30 batches of 1000 states per function, thread CPU time. A
cell's ratio is the median over rounds of (our median / Pinocchio's median). Also printed:
the CasADi operation counts that generate_c lists for each function.
"""

import argparse
import json
import re
import sys
import tempfile
from pathlib import Path

import numpy as np
import pinocchio as pin

import serialdyn as sd
from serialdyn.c.codegen import frame_identifiers

sys.path.insert(0, str(Path(__file__).resolve().parent))
import c_vs_pinocchio as cvp  # noqa: E402  (robots, states, checks and machine facts shared)

pin_run = cvp.pin_run
HARNESS = cvp.HERE / "c_harness" / "frames_regressor.c"
BUILD = cvp.HERE / "c_harness" / "build"
FUNCTIONS = ["regressor", "base_regressor"]
TARGET = 0.3
# ours -> Pinocchio's
PAIRS = {
    "pose": "framePlacement",
    "jacobian": "computeFrameJacobian",
    "pose_jacobian": "computeFrameJacobian",
    "jacobian_dot_dtheta": "frameClassicalAcceleration",
    "regressor": "computeJointTorqueRegressor",
    "base_regressor": "computeJointTorqueRegressor",
}
SWAP = [3, 4, 5, 0, 1, 2]   # Pinocchio's [linear; angular] rows to our [omega; v]


def generate(robot, eom, base, directory):
    """(header, source, the tip's C identifier) of the robot's regressors and tip frame."""
    tip = cvp.TIPS[robot]
    header, source = sd.generate_c(eom, directory, robot, functions=FUNCTIONS, frames=[tip], base=base)
    return Path(header), Path(source), frame_identifiers(eom, [tip])[tip]


def operations(header, robot):
    """{function: CasADi operations} from the header's listing, the robot's prefix dropped."""
    listing = header.read_text().split("operations per call", 1)[1].split("*/", 1)[0]
    return {line.split()[1].removeprefix(f"{robot}_"): int(line.split()[2])
            for line in listing.splitlines()[1:] if len(line.split()) == 3}


def build(robot, eom, base, flags):
    """(the harness binary, {function: CasADi operations}, the tip's suffix dropped)."""
    with tempfile.TemporaryDirectory() as tmp:
        header, source, frame = generate(robot, eom, base, tmp)
        counts = {function.removesuffix(f"_{frame}"): count for function, count in operations(header, robot).items()}
        binary, _, _ = cvp.harness_binary(robot, header.read_text(), source.read_text(), HARNESS, flags,
                                          "frames-regressor", [f"-DFRAME={frame}"])
    return binary, counts


def states(robot, flags, n, seed):
    """Pinocchio's states and C++ outputs (with the tip frame's), and ours as (n, 4, NDOF)."""
    model_file = pin_run.export_model(robot, cvp.TIPS[robot])
    out = json.loads(cvp._run([str(pin_run.build(flags)), "check", str(model_file), str(n), str(seed)]))
    model = pin_run.wheel_model(robot)
    ours = np.array([[cvp.to_theta(model, s["q"]), s["v"], s["a"], s["tau"]] for s in out["states"]])
    return out["states"], ours


def ours_at(binary, x, n, nreg, nbase):
    """Our outputs at the states x: {Pinocchio's algorithm: array per state} in its layout
    (the regressor's first 10 n columns), and the base regressor, (states, n, b)."""
    with tempfile.NamedTemporaryFile(suffix=".bin") as f:
        np.ascontiguousarray(x, dtype=float).tofile(f.name)
        values = np.array(cvp._run([str(binary), "check", f.name]).split(), dtype=float)
    values = values.reshape(len(x), -1)
    ends = np.cumsum([16, 6 * n, 6, n * nreg, n * nbase])
    T, J, a, Y, Y_B = np.split(values, ends[:-1], axis=1)
    ours = {"framePlacement": T.reshape(-1, 4, 4).transpose(0, 2, 1),
            "computeFrameJacobian": J.reshape(-1, n, 6).transpose(0, 2, 1)[:, SWAP],
            "frameClassicalAcceleration": a[:, SWAP],
            "computeJointTorqueRegressor": Y.reshape(-1, nreg, n).transpose(0, 2, 1)[:, :, :10 * n]}
    return ours, Y_B.reshape(-1, nbase, n).transpose(0, 2, 1)


def wheel_outputs(model, data, fid, state):
    """The wheel's values of the frame algorithms and the regressor at one of pin_bench's states."""
    q, v, a = (np.array(state[key]) for key in ("q", "v", "a"))
    return pin_run.frame_outputs(model, data, fid, q, v) | {
        "computeJointTorqueRegressor": pin.computeJointTorqueRegressor(model, data, q, v, a)}


def check(robot, eom, base, binary, pin_states, x, tol=cvp.CHECK_TOL):
    """Ours against Pinocchio's C++ at every state and the wheel at the first few; the base
    regressor by Y_B β = Pinocchio's rnea τ, β = base.values. Returns the largest relative
    errors; raises past ``tol``."""
    model = pin_run.wheel_model(robot)
    data = model.createData()
    fid = model.getFrameId(cvp.TIPS[robot])
    nreg = int(re.search(rf"#define {robot}_NREG (\d+)", (binary.parent / f"{robot}.h").read_text())[1])
    ours, Y_B = ours_at(binary, x, eom.n, nreg, base.b)
    errors = {}
    for algorithm, mine in ours.items():
        cpp = max(cvp.relative(mine[k], np.array(s[algorithm])) for k, s in enumerate(pin_states))
        wheel = max(cvp.relative(mine[k], wheel_outputs(model, data, fid, s)[algorithm])
                    for k, s in enumerate(pin_states[:cvp.WHEEL_STATES]))
        errors[algorithm] = {"cpp": cpp, "wheel": wheel}
    errors["base_regressor"] = {"cpp": max(cvp.relative(Y_B[k] @ base.values, np.array(s["rnea"]))
                                           for k, s in enumerate(pin_states))}
    for algorithm, error in errors.items():
        if not max(error.values()) <= tol:
            raise AssertionError(f"{robot} {algorithm}: ours and Pinocchio's differ by {max(error.values()):.2e} "
                                 f"(relative to max(1, |Pinocchio's|); tolerance {tol:g})")
    return errors


def summarize(rounds_ours, rounds_pin):
    """Per pair: medians of medians, minima of minima, the median (and range) over rounds of
    the ratio of medians, and whether it meets TARGET."""
    out = {}
    for function, peer in PAIRS.items():
        mine = [r[function] for r in rounds_ours]
        theirs = [r[peer] for r in rounds_pin]
        ratios = [a["median_ns"] / b["median_ns"] for a, b in zip(mine, theirs)]
        out[function] = {
            "peer": peer,
            "ours_median_ns": float(np.median([a["median_ns"] for a in mine])),
            "ours_min_ns": min(a["min_ns"] for a in mine),
            "peer_median_ns": float(np.median([b["median_ns"] for b in theirs])),
            "peer_min_ns": min(b["min_ns"] for b in theirs),
            "ratio": float(np.median(ratios)), "ratio_range": [min(ratios), max(ratios)],
        }
        out[function]["met"] = out[function]["ratio"] <= TARGET
    return out


def markdown(results):
    lines = []
    for flags, per_robot in results["summary"].items():
        lines += [f"\n`{flags}` — ns per call, median (min); ratio = median over rounds of ours / Pinocchio's "
                  f"(range); target ≤ {TARGET}\n",
                  "| robot | ours / Pinocchio's | ops | ours | Pinocchio | ratio | met |",
                  "| --- | --- | ---: | ---: | ---: | ---: | --- |"]
        for robot, summary in per_robot.items():
            ops = results["robots"][robot]["operations"]
            for function, s in summary.items():
                count = ops[function]
                lines.append(f"| {robot} | {function} / {s['peer']} | {count} | {s['ours_median_ns']:.0f} "
                             f"({s['ours_min_ns']:.0f}) | {s['peer_median_ns']:.0f} ({s['peer_min_ns']:.0f}) | "
                             f"{s['ratio']:.2f} ({s['ratio_range'][0]:.2f}–{s['ratio_range'][1]:.2f}) | "
                             f"{'yes' if s['met'] else 'NO'} |")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", nargs="+", default=list(cvp.TIPS), choices=list(cvp.TIPS))
    ap.add_argument("--flags", action="append", help='repeatable; default "-O3 -march=native" and "-O2"')
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--reps", type=int, default=30)
    ap.add_argument("--n", type=int, default=1000, help="states per batch")
    ap.add_argument("--json", type=Path, default=BUILD / "frames_regressor.json")
    args = ap.parse_args(argv)
    flag_sets = args.flags or ["-O3 -march=native", "-O2"]
    frames = {robot: cvp.TIPS[robot] for robot in args.robots}
    results = {"machine": cvp.machine(), "argv": sys.argv[1:], "robots": {}, "rounds": {}, "summary": {}}
    binaries = {}
    for robot in args.robots:
        eom = cvp.derive(robot)
        reg = sd.regressor(eom)
        base = reg.base
        info = results["robots"][robot] = {"n": eom.n, "p": reg.p, "b": base.b}
        for flags in flag_sets:
            binary, counts = build(robot, eom, base, flags.split())
            pin_states, x = states(robot, flags, args.n, 1)
            states_file = binary.parent / f"states-{args.n}.bin"
            np.ascontiguousarray(x, dtype=float).tofile(states_file)
            info["operations"] = counts
            info[flags] = {"build": str(binary.parent),
                           "max_relative_error": check(robot, eom, base, binary, pin_states, x)}
            binaries[robot, flags] = binary, states_file
            print(f"{robot} {flags}: checked {info[flags]['max_relative_error']}", file=sys.stderr)
    results["rounds"] = cvp.interleaved_rounds(binaries, args.robots, flag_sets, args.rounds, args.reps, args.n,
                                               frames=frames)
    cvp.report(results, args.robots, summarize, markdown, args.json)
    print("\n| robot | n | p | b | regressor ops | base regressor ops |\n| --- | ---: | ---: | ---: | ---: | ---: |")
    for robot, info in results["robots"].items():
        ops = info["operations"]
        print(f"| {robot} | {info['n']} | {info['p']} | {info['b']} | {ops['regressor']} | {ops['base_regressor']} |")
    print(f"\nall results: {args.json}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
