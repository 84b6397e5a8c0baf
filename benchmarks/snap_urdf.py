"""What `snap` buys on real arms: CasADi instruction counts with and without rounding near right angles.

    python benchmarks/snap_urdf.py

For each arm of example-robot-data, the chain is read three times: with snap=0 (the file's
digits; only float noise within 1e-12 made exact), with the default (snap=1e-10: pi/2 written
to eleven or more digits made exact) and with snap=1e-5 (rpy angles within 1e-5 rad of a
multiple of pi/2, and axis components within 1e-5 of 0, rounded). Printed: the number of
instructions of each term's casadi.Function, the three ways, and how much the rounding
changes the model against the file's digits (largest relative change of I and tau over
random states).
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


SNAPS = (("file's digits", 0), ("default", None), ("snap=1e-5", 1e-5))


def main():
    rng = np.random.default_rng(0)
    print("| arm | n | " + " | ".join(f"{t}: " + " → ".join(label for label, _ in SNAPS) for t in TERMS)
          + " | all terms, default / 1e-5 | model change, default / 1e-5 |")
    print("|---|---|" + "---|" * (len(TERMS) + 2))
    for label, path, tip in ARMS:
        eoms = [sd.derive(sd.from_urdf(ROBOTS / path, tip=tip, snap=snap)) for _, snap in SNAPS]
        counts = [instructions(eom) for eom in eoms]
        cells = [" → ".join(str(c[t]) for c in counts) for t in TERMS]
        totals = [sum(c.values()) / sum(counts[0].values()) - 1 for c in counts[1:]]
        changes = [model_change(eoms[0], eom, rng) for eom in eoms[1:]]
        print(f"| {label} | {eoms[0].n} | " + " | ".join(cells)
              + " | " + " / ".join(f"{x:+.0%}" for x in totals)
              + " | " + " / ".join(f"{x:.1e}" for x in changes) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
