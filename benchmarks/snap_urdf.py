"""What `snap` buys on real arms: CasADi instruction counts with and without rounding near right angles.

    python benchmarks/snap_urdf.py

For each arm of example-robot-data, the chain is read twice: with the default (only
float noise within 1e-12 made exact) and with snap=1e-5 (rpy angles within 1e-5 rad of a
multiple of pi/2, and axis components within 1e-5 of 0, rounded). Printed: the number of
instructions of each term's casadi.Function, both ways, and how much the rounding changes
the model (largest relative change of I and tau over random states).
"""

import importlib.metadata
import sys

import numpy as np

import serialdyn as sd

ROBOTS = importlib.metadata.distribution("example-robot-data").locate_file(
    "cmeel.prefix/share/example-robot-data/robots")
ARMS = [
    ("panda", "panda_description/urdf/panda.urdf", "panda_hand"),
    ("ur5", "ur_description/urdf/ur5_robot.urdf", None),
    ("ur10", "ur_description/urdf/ur10_robot.urdf", None),
    ("kinova", "kinova_description/robots/kinova.urdf", None),
    ("xarm7", "xarm_description/urdf/xarm7.urdf", None),
    ("z1", "z1_description/urdf/z1.urdf", None),
    ("so100", "so_arm_description/urdf/so100.urdf", None),
    ("so101", "so_arm_description/urdf/so101.urdf", None),
    ("talos arm", "talos_data/robots/talos_left_arm.urdf", None),
    ("baxter arm", "baxter_description/urdf/baxter.urdf", "left_gripper"),
]
TERMS = ("I", "tau", "gravity", "coriolis", "forward_dynamics")


def instructions(eom):
    return {term: eom.function(term).n_instructions() for term in TERMS}


def model_change(default, snapped, rng, states=20):
    """max over states of |snapped - default| / max |default|, for I and tau."""
    worst = 0.0
    for _ in range(states):
        theta, dtheta, ddtheta = (rng.uniform(-np.pi, np.pi, default.n) for _ in range(3))
        for a, b in ((snapped.mass_matrix(theta), default.mass_matrix(theta)),
                     (snapped.inverse_dynamics(theta, dtheta, ddtheta), default.inverse_dynamics(theta, dtheta, ddtheta))):
            worst = max(worst, np.abs(a - b).max() / np.abs(b).max())
    return worst


def main():
    rng = np.random.default_rng(0)
    print("| arm | n | " + " | ".join(f"{t} default → snap" for t in TERMS) + " | total change | model change |")
    print("|---|---|" + "---|" * (len(TERMS) + 2))
    for label, path, tip in ARMS:
        default = sd.derive(sd.from_urdf(ROBOTS / path, tip=tip))
        snapped = sd.derive(sd.from_urdf(ROBOTS / path, tip=tip, snap=1e-5))
        before, after = instructions(default), instructions(snapped)
        cells = [f"{before[t]} → {after[t]}" for t in TERMS]
        total = sum(after.values()) / sum(before.values()) - 1
        print(f"| {label} | {default.n} | " + " | ".join(cells)
              + f" | {total:+.0%} | {model_change(default, snapped, rng):.1e} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
