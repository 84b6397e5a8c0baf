"""Identifying the Franka Panda's base parameters from simulated data.

    pip install example-robot-data matplotlib
    python examples/identify_panda.py [--out DIR] [--seconds 10]

1. The Panda of example-robot-data (7 arm joints, with the URDF's viscous friction), its
   regressor with friction columns and its base parameters.
2. An excitation trajectory (sd.excitation: a Fourier series optimised for the condition
   number of the base regressor within joint and speed limits), and a second, random one
   for validation.
3. The robot simulated along each by its forward dynamics (RK4, 1 ms), driven by
   computed-torque control; θ, θ̇, θ̈ and τ recorded every 10 ms, τ with Gaussian noise
   (θ̈ is the simulation's: a real robot's would come from filtered differences of θ).
4. β identified by weighted least squares (sd.identify, noise per joint), compared with
   the URDF's β, and the torques of the validation run predicted from β̂.
5. Measured against predicted torques plotted to DIR/identification.png.
"""

import argparse
import importlib.metadata
import tempfile
from pathlib import Path

import numpy as np

import serialdyn as sd

NOISE = np.array([0.3, 0.3, 0.2, 0.2, 0.1, 0.1, 0.05])   # N m, per joint
GAINS = (400.0, 40.0)                                    # computed torque: ω² and 2 ζ ω


def panda():
    robots = importlib.metadata.distribution("example-robot-data").locate_file(
        "cmeel.prefix/share/example-robot-data/robots")
    return sd.from_urdf(robots / "panda_description/urdf/panda.urdf", tip="panda_link7")


def simulate(eom, trajectory, seconds, rng, noise=NOISE, step=1e-3, every=10):
    """The robot driven along ``trajectory`` by computed torque, integrated by RK4 from the
    desired start; (θ, θ̇, θ̈, τ measured: with Gaussian noise of the σ_j ``noise``) every
    ``every`` steps."""
    forward, inverse = eom.function("forward_dynamics"), eom.function("tau")
    kp, kd = GAINS
    theta, dtheta = (x[0] for x in trajectory.sample([0.0])[:2])
    records = []

    def torque(t, q, dq):
        ref, dref, ddref = (x[0] for x in trajectory.sample([t]))
        command = ddref + kd * (dref - dq) + kp * (ref - q)
        return np.array(inverse(q, dq, command)).reshape(-1)

    def derivative(t, q, dq, tau):
        return dq, np.array(forward(q, dq, tau)).reshape(-1)

    for k in range(int(round(seconds / step))):
        t = k * step
        tau = torque(t, theta, dtheta)        # held over the step, as a controller does
        if k % every == 0:
            ddtheta = np.array(forward(theta, dtheta, tau)).reshape(-1)
            records.append((theta.copy(), dtheta.copy(), ddtheta, tau + rng.normal(size=eom.n) * noise))
        k1 = derivative(t, theta, dtheta, tau)
        k2 = derivative(t, theta + step / 2 * k1[0], dtheta + step / 2 * k1[1], tau)
        k3 = derivative(t, theta + step / 2 * k2[0], dtheta + step / 2 * k2[1], tau)
        k4 = derivative(t, theta + step * k3[0], dtheta + step * k3[1], tau)
        theta = theta + step / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        dtheta = dtheta + step / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
    return tuple(np.array(x) for x in zip(*records))


def random_trajectory(rng, n, period):
    """A validation trajectory: random Fourier coefficients of moderate amplitude."""
    return sd.FourierTrajectory(rng.uniform(-0.15, 0.15, (n, 3)), rng.uniform(-0.15, 0.15, (n, 3)),
                                rng.uniform(-0.5, 0.5, n), period)


def plot(path, t, measured, predicted):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(measured.shape[1], 1, sharex=True, figsize=(8, 11))
    for j, axis in enumerate(axes):
        axis.plot(t, measured[:, j], ".", markersize=2, color="0.6", label="measured")
        axis.plot(t, predicted[:, j], color="C0", label="predicted from β̂")
        axis.set_ylabel(f"τ{j + 1} (N m)")
    axes[0].legend(loc="upper right")
    axes[-1].set_xlabel("t (s)")
    figure.suptitle("Panda, validation trajectory: measured and predicted joint torques")
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", help="directory for identification.png (default: a temporary one)")
    parser.add_argument("--seconds", type=float, default=10.0, help="length of each run (one period)")
    args = parser.parse_args(argv)
    out = Path(args.out or tempfile.mkdtemp())
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(0)

    eom = sd.derive(panda())
    base = sd.regressor(eom, friction=True).base
    print(f"{base.b} base parameters of {base.regressor.p} standard ones; e.g. {base.combinations[2]}")

    excite, before, after = sd.excitation(base, lower=-2.0, upper=2.0, velocity=1.5, harmonics=3,
                                          period=args.seconds, samples=30, iterations=30)
    print(f"excitation: condition number {before:.0f} at the start, {after:.0f} optimised")
    data = simulate(eom, excite, args.seconds, rng)
    estimate = sd.identify(base, *data, noise="joints")
    print(f"{len(data[0])} samples; condition number of the weighted regressor {estimate.condition:.0f}")
    error = np.abs(estimate.values - base.values)
    scaled = error / estimate.std
    print(f"|β̂ - β| / σ: median {np.median(scaled):.2f}, largest {scaled.max():.2f} ({estimate.names[scaled.argmax()]})")
    well = estimate.std < 0.05 * np.abs(base.values)
    print(f"relative error of the {well.sum()} parameters known to 5 %: "
          f"median {np.median(error[well] / np.abs(base.values[well])):.1e}")

    validation = simulate(eom, random_trajectory(rng, eom.n, args.seconds), args.seconds, rng)
    predicted = (base.evaluate(*validation[:3]) @ estimate.values).reshape(-1, eom.n)
    rms = np.sqrt(np.mean((predicted - validation[3]) ** 2, axis=0))
    print("validation: rms torque error per joint (N m)", np.round(rms, 3), "noise", NOISE)
    t = np.arange(len(validation[0])) * args.seconds / len(validation[0])
    plot(out / "identification.png", t, validation[3], predicted)
    print(f"wrote {out / 'identification.png'}")
    return dict(estimate=estimate, base=base, scaled=scaled, rms=rms)


if __name__ == "__main__":
    main()
