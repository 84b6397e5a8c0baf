"""The hand's pose, Jacobian and J̇θ̇ from Python: eom.compile(frames=...) against Pinocchio's
bindings, on the Panda.

    python benchmarks/frames.py [--repeats 11] [--states 20000] [--cache DIR]

serialdyn: ``fast.frame_pose``, ``fast.frame_jacobian`` and ``fast.frame_jacobian_dot_dtheta``
of ``panda_hand`` for a batch of --states states in one call (the generated C, -O2).
Pinocchio: a Python loop over ``framesForwardKinematics`` + ``oMf``,
``computeFrameJacobian(LOCAL_WORLD_ALIGNED)`` and ``forwardKinematics(q, v, 0)`` +
``getFrameClassicalAcceleration``. The two must agree first (1e-10). Thread CPU time, the
entries interleaved within each repeat; medians, minima and the ratio of medians per state.
Also the operations of each generated frame function (CasADi instructions).
"""

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

import serialdyn as sd  # noqa: E402
from pin_oracle import EXAMPLE_ROBOTS, Oracle  # noqa: E402

PANDA = EXAMPLE_ROBOTS / "panda_description/urdf/panda.urdf"
FRAME = "panda_hand"
SWAP = [3, 4, 5, 0, 1, 2]


def pinocchio_calls(oracle, fid):
    model, data = oracle.model, oracle.data
    zero = np.zeros(model.nv)

    def pose(q, v):
        pin.framesForwardKinematics(model, data, q)
        return data.oMf[fid].homogeneous

    def jacobian(q, v):
        return pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)[SWAP]

    def bias(q, v):
        pin.forwardKinematics(model, data, q, v, zero)
        a = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        return np.concatenate([a.angular, a.linear])

    return {"pose": pose, "jacobian": jacobian, "jacobian_dot_dtheta": bias}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=11)
    parser.add_argument("--states", type=int, default=20000)
    parser.add_argument("--cache")
    args = parser.parse_args()

    eom = sd.derive(sd.from_urdf(PANDA, tip=FRAME, friction=False))
    fast = eom.compile(cache=args.cache, frames=[FRAME])
    oracle = Oracle.from_urdf(PANDA, FRAME, friction=False)
    fid = oracle.model.getFrameId(FRAME)
    rng = np.random.default_rng(0)
    theta, dtheta = rng.uniform(-2, 2, (args.states, 7)), rng.uniform(-2, 2, (args.states, 7))
    qs = [oracle.q(t) for t in theta]
    ours = {"pose": lambda: fast.frame_pose(FRAME, theta),
            "jacobian": lambda: fast.frame_jacobian(FRAME, theta),
            "jacobian_dot_dtheta": lambda: fast.frame_jacobian_dot_dtheta(FRAME, theta, dtheta)}
    theirs = pinocchio_calls(oracle, fid)
    for kind in ours:
        got = ours[kind]()
        for k in range(0, args.states, max(1, args.states // 20)):
            error = np.max(np.abs(got[k] - theirs[kind](qs[k], dtheta[k])))
            assert error < 1e-10, f"{kind} differs from Pinocchio by {error:.2e}"

    samples = {f"{side} {kind}": [] for kind in ours for side in ("serialdyn", "pinocchio")}
    for _ in range(args.repeats):
        for kind in ours:
            start = time.thread_time()
            ours[kind]()
            samples[f"serialdyn {kind}"].append((time.thread_time() - start) / args.states)
            start = time.thread_time()
            for q, v in zip(qs, dtheta):
                theirs[kind](q, v)
            samples[f"pinocchio {kind}"].append((time.thread_time() - start) / args.states)
    print(f"Panda, frame {FRAME}, {args.states} states a batch, {args.repeats} repeats, ns per state")
    print(f"{'':32} {'median':>9} {'min':>9}")
    for label, values in samples.items():
        print(f"{label:32} {1e9 * np.median(values):9.0f} {1e9 * np.min(values):9.0f}")
    for kind in ours:
        ratio = np.median(samples[f"serialdyn {kind}"]) / np.median(samples[f"pinocchio {kind}"])
        operations = eom.frame_function(kind, FRAME).n_instructions()
        print(f"{kind:24} serialdyn / pinocchio = {ratio:.3f}   ({operations} CasADi instructions)")


if __name__ == "__main__":
    main()
