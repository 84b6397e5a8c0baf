"""The Franka Panda from its URDF to its equations of motion.

    pip install example-robot-data      # the Panda's URDF (or pass the path of your own)
    python examples/panda.py [path/to/panda.urdf] [--out DIR]

The URDF's tree ends in two fingers; the chain is the 7 arm joints from panda_link0 to
panda_hand. The hand is attached by fixed joints, so it is merged into link 7, and the
finger joints are off the path: locked at zero, the fingers' mass lumped into link 7 too.
"""

import argparse
import importlib.metadata
import tempfile

import numpy as np

import serialdyn as sd


def panda_urdf():
    robots = importlib.metadata.distribution("example-robot-data").locate_file(
        "cmeel.prefix/share/example-robot-data/robots")
    return robots / "panda_description/urdf/panda.urdf"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("urdf", nargs="?", help="the Panda's URDF (default: example-robot-data's)")
    parser.add_argument("--out", help="directory for panda.h and panda.c (default: a temporary one)")
    args = parser.parse_args(argv)
    np.set_printoptions(precision=4, suppress=True)

    # 1. The chain: root link to panda_hand. Without tip= serialdyn would refuse, listing
    #    the two finger links as possible tips.
    chain = sd.from_urdf(args.urdf or panda_urdf(), tip="panda_hand")
    print(chain)
    print("joints:", ", ".join(j.name for j in chain.joints))
    print(f"link 7 with the hand and both fingers: m7 = {float(chain.bodies[6].mass):.4f} kg")

    # 2. The equations of motion I(θ) θ̈ + h - ½γ + ∂V/∂θ + friction = τ, symbolic in θ.
    eom = sd.derive(chain)
    for term in ("I", "tau", "gravity", "coriolis", "forward_dynamics"):
        print(f"{term:>16}: {eom.function(term).n_instructions():5d} CasADi instructions")

    # 3. Numbers at one state. The URDF's <dynamics damping="0.003"> is imported as viscous
    #    friction, so τ includes 0.003 θ̇_i.
    theta = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])   # the Panda's "ready" pose
    dtheta = np.full(7, 0.5)
    ddtheta = np.zeros(7)
    tau = eom.inverse_dynamics(theta, dtheta, ddtheta)
    print("I(θ) diagonal:", np.diag(eom.mass_matrix(theta)))
    print("∂V/∂θ:", eom.evaluate("gravity", theta=theta))
    print("τ for θ̇ = 0.5, θ̈ = 0:", tau)
    print("forward dynamics with τ = 0 (falling):", eom.forward_dynamics(theta, dtheta, np.zeros(7)))

    # 4. People read entries in textbook notation; controllers get C.
    print("I[6,7] =", eom.latex("I[6,7]"))
    out = args.out or tempfile.mkdtemp(prefix="panda-")
    for path in sd.generate_c(eom, out, "panda"):
        print("wrote", path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
