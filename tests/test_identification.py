"""The regressor and the base parameters (serialdyn.identification).

Y π = τ against serialdyn's own τ (Euler–Lagrange by differentiation, independent of the
Newton–Euler recursion that builds Y), Y against Pinocchio's computeJointTorqueRegressor
column by column, y_T π = T and y_V π = V, the count of base parameters against the rank of
Pinocchio's regressor, and the planar 3R's grouped parameters worked out by hand.
"""

import runpy
from pathlib import Path

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest
from pin_oracle import EXAMPLE_ROBOTS, Oracle
from random_chains import random_chain
from test_urdf_robots import CASES as URDF_ROBOTS

import serialdyn as sd

ODD_ARM = Path(__file__).parent / "urdf" / "odd_arm.urdf"
EXAMPLE = Path(__file__).parents[1] / "examples" / "identify_panda.py"
# (URDF, tip or None for serialdyn's own choice)
ARMS = [(ODD_ARM, "fingertip")] + [(EXAMPLE_ROBOTS / path, tip) for path, tip in [
    ("panda_description/urdf/panda.urdf", "panda_hand"),
    ("ur_description/urdf/ur5_robot.urdf", None),
    ("kinova_description/robots/kinova.urdf", None),
    ("xarm_description/urdf/xarm7.urdf", None),
    ("tiago_description/robots/tiago.urdf", "arm_7_link"),      # a prismatic torso first
    ("double_pendulum_description/urdf/double_pendulum.urdf", None),
]]
DH_ROWS = [dict(a=0.0, alpha=np.pi / 2, d=0.3, theta=0.0), dict(a=0.4, alpha=0.0, d=0.0, theta=0.2),
           dict(a=0.0, alpha=-np.pi / 2, d=0.1, theta=0.0, joint="prismatic"), dict(a=0.1, alpha=0.3, d=0.2, theta=0.0)]


def dh_bodies(rng):
    return [sd.Body(rng.uniform(1, 3), rng.uniform(-0.1, 0.1, 3).tolist(), np.diag(rng.uniform(0.03, 0.05, 3)).tolist())
            for _ in DH_ROWS]


def states(rng, n, count=4):
    return tuple(rng.uniform(-s, s, (count, n)) for s in (np.pi, 2.0, 3.0))


def relative(ours, theirs):
    return np.abs(ours - theirs).max() / max(np.abs(theirs).max(), 1e-300)


def builders():
    """name -> a function building that numeric chain."""
    planar = lambda: sd.planar(lengths=[0.5, 0.4, 0.3], masses=[2.0, 1.5, 1.0], inertias=[0.1, 0.05, 0.02],
                               viscous=[0.1, 0.2, 0.3], coulomb=[0.5, 0.4, 0.3], armature=[0.01, 0.02, 0.03])
    out = {"planar": planar, "random": lambda: random_chain(5, np.random.default_rng(3), friction=True, armature=True)}
    for convention in ("standard", "modified"):
        out[f"dh-{convention}"] = lambda c=convention: sd.dh(DH_ROWS, c, dh_bodies(np.random.default_rng(3)))
    for path, tip in ARMS:
        out[path.name] = lambda path=path, tip=tip: sd.from_urdf(path, tip=tip)
    return out


BUILDERS = builders()


@pytest.fixture(scope="module", params=list(BUILDERS))
def regressed(request):
    eom = sd.derive(BUILDERS[request.param]())
    return eom, sd.regressor(eom, friction=True, armature=True)


def test_y_pi_is_tau(regressed):
    eom, reg = regressed
    theta, dtheta, ddtheta = states(np.random.default_rng(eom.n), eom.n)
    W = reg.evaluate(theta, dtheta, ddtheta)
    assert W.shape == (4 * eom.n, reg.p)
    assert relative(W @ reg.values, eom.inverse_dynamics(theta, dtheta, ddtheta).reshape(-1)) < 1e-12
    assert relative(reg.evaluate(theta[1], dtheta[1], ddtheta[1]), W[eom.n:2 * eom.n]) == 0


def test_energy_regressors_give_t_and_v(regressed):
    eom, reg = regressed
    theta, dtheta, _ = states(np.random.default_rng(1), eom.n)
    assert relative(reg.kinetic(theta, dtheta) @ reg.values, eom.evaluate("T", theta=theta, dtheta=dtheta)) < 1e-12
    offsets = reg.potential(theta) @ reg.values - eom.evaluate("V", theta=theta)
    assert np.ptp(offsets) < 1e-12 * np.abs(eom.evaluate("V", theta=theta)).max()


def assert_groups_exactly(reg, base, rng, params=None):
    """W = W_B K at states other than base's own, to 1e-12 of W's largest entry (base.VERIFIED)."""
    W = reg.evaluate(*states(rng, reg.n, 30), params=params)
    assert relative(W[:, list(base.indices)] @ base.K, W) < 1e-12


def test_base_regressor_times_beta_is_tau(regressed):
    eom, reg = regressed
    base = reg.base
    assert_groups_exactly(reg, base, np.random.default_rng(8))
    theta, dtheta, ddtheta = states(np.random.default_rng(7), eom.n)
    tau = eom.inverse_dynamics(theta, dtheta, ddtheta).reshape(-1)
    assert relative(base.evaluate(theta, dtheta, ddtheta) @ base.values, tau) < 1e-12
    assert np.allclose(base.K[:, base.indices], np.eye(base.b))


def pinocchio_regressor(oracle, theta, dtheta, ddtheta):
    Y = pin.computeJointTorqueRegressor(oracle.model, oracle.data, oracle.q(theta), dtheta, ddtheta)
    return np.array(Y).reshape(oracle.model.nv, -1)    # one joint: the wheel gives a 1-D array


def pinocchio_parameters(model):
    return np.concatenate([model.inertias[k].toDynamicParameters() for k in range(1, model.njoints)])


# Every arm of tests/test_urdf_robots.py, and the odd arm at each kind of tip.
PIN_ARMS = ([(EXAMPLE_ROBOTS / path, tip) for path, tip, _ in URDF_ROBOTS]
            + [(ODD_ARM, tip) for tip in ("l4", "tool", "l3c", "l1b", "finger", "fingertip")])


@pytest.mark.parametrize("path, tip", PIN_ARMS, ids=[f"{p.name}:{t}" for p, t in PIN_ARMS])
def test_y_is_pinocchio_s_regressor_column_by_column(path, tip):
    """Same order, same parameters: serialdyn's body frame i is Pinocchio's joint frame i
    (the file's digits kept, snap=0: right angles snapped differ by ~1e-11)."""
    eom = sd.derive(sd.from_urdf(path, tip=tip, snap=0))
    oracle = Oracle.from_urdf(path, tip or eom.chain.link_names[-1], friction=False)
    reg = sd.regressor(eom)
    assert relative(reg.values, pinocchio_parameters(oracle.model)) < 1e-12
    rng = np.random.default_rng(2)
    for theta, dtheta, ddtheta in zip(*states(rng, eom.n, 3)):
        ours, theirs = reg.evaluate(theta, dtheta, ddtheta), pinocchio_regressor(oracle, theta, dtheta, ddtheta)
        for column in range(reg.p):
            assert np.abs(ours[:, column] - theirs[:, column]).max() <= 1e-12 * np.abs(theirs).max(), reg.names[column]


def test_y_is_pinocchio_s_regressor_on_random_chains():
    for seed in range(4):
        chain = random_chain(4, np.random.default_rng(seed))
        reg, oracle = sd.regressor(sd.derive(chain)), Oracle.from_chain(chain)
        assert relative(reg.values, pinocchio_parameters(oracle.model)) < 1e-12
        theta, dtheta, ddtheta = (x[0] for x in states(np.random.default_rng(seed), 4, 1))
        assert relative(reg.evaluate(theta, dtheta, ddtheta), pinocchio_regressor(oracle, theta, dtheta, ddtheta)) < 1e-12


@pytest.mark.parametrize("path, tip", PIN_ARMS, ids=[f"{p.name}:{t}" for p, t in PIN_ARMS])
def test_base_count_is_the_rank_of_pinocchio_s_stacked_regressor(path, tip):
    eom = sd.derive(sd.from_urdf(path, tip=tip))
    oracle = Oracle.from_urdf(path, tip or eom.chain.link_names[-1], friction=False)
    rng = np.random.default_rng(11)
    W = np.vstack([pinocchio_regressor(oracle, *s) for s in zip(*states(rng, eom.n, 60))])
    W = W[:, np.linalg.norm(W, axis=0) > 1e-10 * np.linalg.norm(W, axis=0).max()]
    singular = np.linalg.svd(W / np.linalg.norm(W, axis=0), compute_uv=False)
    reg = sd.regressor(eom)
    assert reg.base.b == np.sum(singular > 1e-8 * singular[0])
    assert_groups_exactly(reg, reg.base, rng)


def test_the_base_is_refused_when_its_grouping_is_off_by_5e_12(monkeypatch):
    """The fresh-state check's bound is 1e-12 of W's largest entry: K off by 5e-12 in the
    coefficient of a dependent column on the largest column (an error of ~5e-12 of W in
    that column of W_B K, which the former bound 1e-11 let through) is caught."""
    from serialdyn.identification import base as base_module

    exact = base_module.combinations_matrix

    def off(scaled, norms, kept, dependent, p):
        K = exact(scaled, norms, kept, dependent, p)
        K[kept[int(np.argmax(norms[kept]))], dependent[0]] += 5e-12
        return K

    monkeypatch.setattr(base_module, "combinations_matrix", off)
    with pytest.raises(sd.SerialdynError, match=r"W - W_B K is .* of W at fresh states; expected at most 1e-12"):
        sd.regressor(sd.derive(sd.from_urdf(EXAMPLE_ROBOTS / "ur_description/urdf/ur5_robot.urdf"))).base


def test_planar_3r_base_parameters_are_the_classic_grouped_ones():
    """Frames at the joints, links along x, rotation about z, gravity in the plane: only ZZ,
    MX, MY and M of each body act, and the masses beyond joint i act on it as point masses
    at frame i+1's origin, a_i along x:

        ZZ1R = ZZ1 + a1² (M2 + M3),  MX1R = MX1 + a1 (M2 + M3),  ZZ2R = ZZ2 + a2² M3,
        MX2R = MX2 + a2 M3,  MY1, MY2, ZZ3, MX3, MY3.
    """
    a1, a2, a3 = 0.5, 0.4, 0.3
    eom = sd.derive(sd.planar(lengths=[a1, a2, a3]))          # masses m_i and inertias I_i symbolic
    base = sd.regressor(eom).base
    hand = {"MX1R": {"MX1": 1, "M2": a1, "M3": a1}, "MY1": {"MY1": 1},
            "ZZ1R": {"ZZ1": 1, "M2": a1 ** 2, "M3": a1 ** 2},
            "MX2R": {"MX2": 1, "M3": a2}, "MY2": {"MY2": 1}, "ZZ2R": {"ZZ2": 1, "M3": a2 ** 2},
            "MX3": {"MX3": 1}, "MY3": {"MY3": 1}, "ZZ3": {"ZZ3": 1}}
    assert base.names == tuple(hand)
    names = sd.regressor(eom).names
    K = np.array([[hand[b].get(name, 0.0) for name in names] for b in hand])
    assert np.abs(base.K - K).max() < 1e-12
    assert base.combinations[2] == "ZZ1R = ZZ1 + 0.25 M2 + 0.25 M3"
    # In the chain's symbols, with MX_i = m_i a_i / 2 and ZZ_i = I_i + m_i a_i² / 4:
    values = dict(m1=2.0, m2=1.5, m3=1.0, I1=0.1, I2=0.05, I3=0.02)
    m1, m2, m3, I1, I2, I3 = values.values()
    expected = [m1 * a1 / 2 + a1 * (m2 + m3), 0, I1 + m1 * a1 ** 2 / 4 + a1 ** 2 * (m2 + m3),
                m2 * a2 / 2 + a2 * m3, 0, I2 + m2 * a2 ** 2 / 4 + a2 ** 2 * m3, m3 * a3 / 2, 0, I3 + m3 * a3 ** 2 / 4]
    assert np.abs(base.parameter_values(values) - expected).max() < 1e-12


def test_symbolic_geometry_regresses_and_needs_numbers_for_the_base():
    """sd.planar(3): Y in a_i and g, π in m_i, I_i, a_i; Y π = τ at any values. The base
    parameters need the geometry's numbers (base_at), the inertial symbols may stay."""
    eom = sd.derive(sd.planar(3))
    reg = sd.regressor(eom)
    rng = np.random.default_rng(5)
    params = dict(zip(eom.param_names, rng.uniform(0.2, 2.0, len(eom.param_names))))
    theta, dtheta, ddtheta = states(rng, 3)
    W = reg.evaluate(theta, dtheta, ddtheta, params=params)
    assert relative(W @ reg.parameter_values(params),
                    eom.inverse_dynamics(theta, dtheta, ddtheta, params=params).reshape(-1)) < 1e-12
    with pytest.raises(sd.SerialdynError, match=r"depends on the chain's symbols \['a1', 'a2', 'g'\]"):
        reg.base
    geometry = {k: params[k] for k in ("a1", "a2", "g")}
    base = reg.base_at(geometry)
    assert base.b == 9
    for value, message in (("0.5", "is not numeric"), (None, "is not numeric"), (np.nan, "holds NaN"),
                           (1e60, "a1 = 1e\\+60 is beyond")):
        with pytest.raises(sd.SerialdynError, match=f"params: .*{message}"):
            reg.base_at({**geometry, "a1": value})
    assert relative(base.evaluate(theta, dtheta, ddtheta) @ base.parameter_values(params),
                    W @ reg.parameter_values(params)) < 1e-12


def test_planar_3r_symbolic_base_parameters_are_the_classic_grouped_ones_exactly():
    """sd.planar(3), a_i symbolic: K's entries are a1, a1², a2, a2² exactly (SX), printed so,
    and Y_B β = τ at random states and random values of every symbol."""
    eom = sd.derive(sd.planar(3))
    exact = sd.regressor(eom).base_symbolic
    assert exact.symbols == ("a1", "a2", "g") and exact.degree == 2
    assert exact.combinations == ("MX1R = MX1 + a1 M2 + a1 M3", "MY1", "ZZ1R = ZZ1 + a1² M2 + a1² M3",
                                  "MX2R = MX2 + a2 M3", "MY2", "ZZ2R = ZZ2 + a2² M3", "MX3", "MY3", "ZZ3")
    a1, a2 = (eom.chain.params[eom.param_names.index(k)] for k in ("a1", "a2"))
    names = sd.regressor(eom).names
    hand = {"MX1R": {"MX1": 1, "M2": a1, "M3": a1}, "MY1": {"MY1": 1}, "ZZ1R": {"ZZ1": 1, "M2": a1 ** 2, "M3": a1 ** 2},
            "MX2R": {"MX2": 1, "M3": a2}, "MY2": {"MY2": 1}, "ZZ2R": {"ZZ2": 1, "M3": a2 ** 2},
            "MX3": {"MX3": 1}, "MY3": {"MY3": 1}, "ZZ3": {"ZZ3": 1}}
    K = ca.vertcat(*(ca.horzcat(*(ca.SX(row.get(name, 0)) for name in names)) for row in hand.values()))
    assert exact.names == tuple(hand)
    assert ca.sparsify(ca.simplify(exact.K - K)).nnz() == 0
    rng = np.random.default_rng(8)
    params = dict(zip(eom.param_names, rng.uniform(-2.0, 2.0, len(eom.param_names))))
    theta, dtheta, ddtheta = states(rng, 3)
    at = exact.at({k: params[k] for k in exact.symbols})
    beta = np.array(ca.Function("beta", [eom.params], [exact.beta])([params[k] for k in eom.param_names]))
    assert relative(at.evaluate(theta, dtheta, ddtheta) @ beta.reshape(-1),
                    eom.inverse_dynamics(theta, dtheta, ddtheta, params=params).reshape(-1)) < 1e-12


def test_dh_symbolic_base_parameters_agree_with_the_numeric_ones_at_any_geometry():
    """Modified and standard DH with symbolic d and a: K at random geometry is base_at's K."""
    rows = [dict(a=0.0, alpha=np.pi / 2, d="d1", theta=0.0), dict(a="a2", alpha=0.0, d=0.0, theta=0.3),
            dict(a="a3", alpha=-np.pi / 2, d="d3", theta=0.0, joint="prismatic"),
            dict(a=0.1, alpha=np.pi / 2, d="d4", theta=0.0)]
    rng = np.random.default_rng(4)
    for convention in ("modified", "standard"):
        reg = sd.regressor(sd.derive(sd.dh(rows, convention, dh_bodies(rng))))
        exact = reg.base_symbolic
        geometry = dict(zip(exact.symbols, rng.uniform(-1.0, 1.0, len(exact.symbols))))
        assert np.abs(exact.at(geometry).K - reg.base_at(geometry).K).max() < 1e-12


def test_a_symbolic_twist_groups_through_its_cosine_and_sine():
    """alpha2 symbolic: found to be an angle, K polynomial in cos alpha2 and sin alpha2 (and
    the lengths), equal to base_at's K at random geometry."""
    rows = [dict(a=0.0, alpha=0.5, d=0.2, theta=0.0), dict(a="a2", alpha="alpha2", d=0.0, theta=0.0),
            dict(a="a3", alpha=0.3, d=0.1, theta=0.0)]
    reg = sd.regressor(sd.derive(sd.dh(rows, "modified", dh_bodies(np.random.default_rng(1))[:3])))
    exact = reg.base_symbolic
    assert exact.symbols == ("a2", "alpha2", "a3")
    assert any("sin alpha2" in text for text in exact.combinations)
    assert not any("cos a2" in text or "sin a3" in text for text in exact.combinations)
    rng = np.random.default_rng(6)
    for _ in range(2):
        geometry = dict(zip(exact.symbols, rng.uniform(-2.0, 2.0, 3)))
        assert np.abs(exact.at(geometry).K - reg.base_at(geometry).K).max() < 1e-12


def test_the_exact_base_refuses_what_no_polynomial_fits(monkeypatch):
    """With polynomials of degree 1 only, the planar 3R's a1² fits neither as a length nor
    through cos a1 and sin a1."""
    from serialdyn.identification import symbolic

    monkeypatch.setattr(symbolic, "DEGREES", (1,))
    with pytest.raises(sd.SerialdynError, match=r"not polynomials of degree at most 1 in the chain's symbols "
                                                r"\['a1', 'a2', 'g'\] \(of degree 2 in the cosine and sine of "
                                                r"\['a1', 'a2'\]\)"):
        sd.regressor(sd.derive(sd.planar(3))).base_symbolic


def test_names_are_pinocchio_s_order_in_textbook_form():
    reg = sd.regressor(sd.derive(sd.planar(lengths=[1.0, 1.0])), friction=True, armature=True)
    assert reg.names[:10] == ("M1", "MX1", "MY1", "MZ1", "XX1", "XY1", "YY1", "XZ1", "YZ1", "ZZ1")
    assert reg.names[20:] == ("FV1", "FC1", "IA1", "FV2", "FC2", "IA2")
    assert isinstance(reg.Y, ca.SX) and reg.Y.shape == (2, 26)


def test_bad_arguments_are_errors():
    eom = sd.derive(sd.planar(lengths=[1.0]))
    with pytest.raises(sd.SerialdynError, match="friction: 'yes' is not a flag"):
        sd.regressor(eom, friction="yes")
    with pytest.raises(sd.SerialdynError, match="eom: .* is not an sd.EquationsOfMotion"):
        sd.regressor("robot")
    with pytest.raises(sd.SerialdynError, match=r"theta: shape \(2,\); expected \(1,\) or \(N, 1\)"):
        sd.regressor(eom).evaluate([0.0, 1.0], [0.0], [0.0])
    with pytest.raises(sd.SerialdynError, match="params: missing"):
        sd.regressor(sd.derive(sd.planar(2))).values


# Identification from sampled data

def excited(rng, n, count):
    """Samples of a rich motion: θ, θ̇, θ̈ at random (nonzero θ̇, for the Coulomb columns)."""
    return tuple(rng.uniform(-s, s, (count, n)) for s in (np.pi, 2.0, 3.0))


@pytest.fixture(scope="module")
def random_arm():
    eom = sd.derive(random_chain(4, np.random.default_rng(21), friction=True, armature=True))
    return eom, sd.regressor(eom, friction=True, armature=True).base


def test_noise_free_data_give_beta(random_arm):
    eom, base = random_arm
    theta, dtheta, ddtheta = excited(np.random.default_rng(1), eom.n, 200)
    estimate = sd.identify(base, theta, dtheta, ddtheta, eom.inverse_dynamics(theta, dtheta, ddtheta))
    assert estimate.names == base.names
    assert np.abs(estimate.values - base.values).max() <= 1e-8 * np.abs(base.values).max()
    assert estimate.condition > 1 and np.isfinite(estimate.condition)


def test_forward_simulated_noise_free_data_give_beta(random_arm):
    """Data of a simulation, not of the inverse dynamics: the random arm (friction and
    armature) driven along a Fourier trajectory by computed torque, integrated by RK4 at
    1 ms by examples/identify_panda.py's simulate without noise. θ and θ̇ are the
    integration's, θ̈ the forward dynamics' (M⁻¹ of the Euler–Lagrange terms, not the
    regressor's recursion) at them and τ the controller's, held over each step. β̂ = β to
    1e-8 of β's largest entry (8e-14 seen), and the motion is the trajectory's, to the
    zero-order hold's error (2.5e-4 rad, 9.5e-3 rad/s seen)."""
    eom, base = random_arm
    example = runpy.run_path(str(EXAMPLE))
    trajectory, seconds = fourier_trajectory(eom.n, seed=1), 4.0
    theta, dtheta, ddtheta, tau = example["simulate"](eom, trajectory, seconds, np.random.default_rng(0),
                                                      noise=np.zeros(eom.n))
    assert theta.shape == (400, eom.n)
    planned = trajectory.sample(np.arange(400) * 1e-2)
    assert np.abs(theta - planned[0]).max() < 1e-3 and np.abs(dtheta - planned[1]).max() < 3e-2
    estimate = sd.identify(base, theta, dtheta, ddtheta, tau)
    assert np.abs(estimate.values - base.values).max() <= 1e-8 * np.abs(base.values).max()


@pytest.mark.parametrize("noise", [None, "joints", "known"])
def test_noisy_data_give_beta_within_the_reported_deviations(random_arm, noise):
    eom, base = random_arm
    rng = np.random.default_rng(2)
    theta, dtheta, ddtheta = excited(rng, eom.n, 2000)
    sigma = np.array([0.05, 0.2, 0.1, 0.02])
    tau = eom.inverse_dynamics(theta, dtheta, ddtheta) + rng.normal(size=theta.shape) * sigma
    estimate = sd.identify(base, theta, dtheta, ddtheta, tau, noise=sigma if noise == "known" else noise)
    z = (estimate.values - base.values) / estimate.std
    assert np.abs(z).max() < 4.5
    assert 0.6 < np.sqrt(np.mean(z ** 2)) < 1.4     # the deviations are the errors' size, not bounds
    if noise is not None:
        assert np.abs(estimate.noise / sigma - 1).max() < 0.1


def test_joint_noise_of_data_fitted_exactly_is_round_off(random_arm):
    """noise="joints" on zero torques (every residual exactly 0) and on noise-free ones:
    β̂ is the exact one, no overflow of the weights 1/σ_j."""
    eom, base = random_arm
    theta, dtheta, ddtheta = excited(np.random.default_rng(5), eom.n, 100)
    zero = sd.identify(base, theta, dtheta, ddtheta, np.zeros_like(theta), noise="joints")
    assert np.all(zero.values == 0) and np.all(np.isfinite(zero.std))
    exact = sd.identify(base, theta, dtheta, ddtheta, eom.inverse_dynamics(theta, dtheta, ddtheta), noise="joints")
    assert np.abs(exact.values - base.values).max() <= 1e-8 * np.abs(base.values).max()


def test_weighting_by_joint_noise_beats_ordinary_least_squares(random_arm):
    eom, base = random_arm
    rng = np.random.default_rng(3)
    theta, dtheta, ddtheta = excited(rng, eom.n, 1000)
    sigma = np.array([0.01, 1.0, 0.01, 0.01])
    tau = eom.inverse_dynamics(theta, dtheta, ddtheta) + rng.normal(size=theta.shape) * sigma
    plain, weighted = (sd.identify(base, theta, dtheta, ddtheta, tau, noise=x) for x in (None, "joints"))
    assert np.median(weighted.std / plain.std) < 0.5


def test_identify_refuses_what_it_cannot_use(random_arm):
    eom, base = random_arm
    theta, dtheta, ddtheta = excited(np.random.default_rng(4), eom.n, 30)
    tau = eom.inverse_dynamics(theta, dtheta, ddtheta)
    with pytest.raises(sd.SerialdynError, match="tau: 29 samples where theta has 30"):
        sd.identify(base, theta, dtheta, ddtheta, tau[:29])
    with pytest.raises(sd.SerialdynError, match="noise: .* expected None, \"joints\" or 4 positive"):
        sd.identify(base, theta, dtheta, ddtheta, tau, noise=[1.0, 0.0, 1.0, 1.0])
    for noise in ([1e300] * 4, [1e-300, 1.0, 1.0, 1.0]):   # weights or covariance would overflow
        with pytest.raises(sd.SerialdynError, match="noise: .* 4 positive standard deviations from 1e-50 to 1e\\+50"):
            sd.identify(base, theta, dtheta, ddtheta, tau, noise=noise)
    with pytest.raises(sd.SerialdynError, match="3 samples of 4 joints"):
        sd.identify(base, theta[:3], dtheta[:3], ddtheta[:3], tau[:3])
    still = np.zeros_like(theta)
    with pytest.raises(sd.SerialdynError, match="do not excite every base parameter"):
        sd.identify(base, still, still, still, eom.inverse_dynamics(still, still, still))


# Identification without accelerations: the energy theorem

def fourier_trajectory(n, seed=0):
    """A Fourier trajectory of random coefficients, period 10 s."""
    rng = np.random.default_rng(seed)
    return sd.FourierTrajectory(0.6 * rng.normal(size=(n, 5)), 0.6 * rng.normal(size=(n, 5)),
                                0.3 * rng.normal(size=n), 10.0)


def fourier_motion(n, step, duration, seed=0):
    """(t, θ, θ̇, θ̈) of an analytic Fourier trajectory sampled every ``step``."""
    t = np.arange(0.0, duration + step / 2, step)
    return (t, *fourier_trajectory(n, seed).sample(t))


def test_energy_regressors_of_the_base_give_energy_differences_and_dissipation(random_arm):
    """Δy_H,B β = ΔH of the Euler–Lagrange T + V and y_D,B β = θ̇ᵀ friction: the energy model
    groups by the same K (its constant columns aside), geometry numeric or fixed by base_at."""
    eom, base = random_arm
    _, theta, dtheta, _ = fourier_motion(eom.n, 0.3, 3.0)
    stored, dissipated = base.energy(theta, dtheta)
    H = eom.evaluate("T", theta=theta, dtheta=dtheta) + eom.evaluate("V", theta=theta)
    assert relative(np.diff(stored @ base.values), np.diff(H.reshape(-1))) < 1e-12
    friction = np.sum(dtheta * eom.evaluate("friction", dtheta=dtheta), axis=1)
    assert relative(dissipated @ base.values, friction) < 1e-12
    planar = sd.derive(sd.planar(3))                 # a3 and the inertial symbols left free by base_at
    geometry = dict(a1=0.5, a2=0.4, g=9.81)
    symbolic = sd.regressor(planar).base_at(geometry)
    params = dict(geometry, a3=0.3, m1=2.0, m2=1.5, m3=1.0, I1=0.1, I2=0.05, I3=0.02)
    _, theta, dtheta, _ = fourier_motion(3, 0.3, 3.0)
    H = planar.evaluate("T", theta=theta, dtheta=dtheta, params=params) + planar.evaluate("V", theta=theta,
                                                                                            params=params)
    stored = symbolic.energy(theta, dtheta)[0] @ symbolic.parameter_values(params)
    assert relative(np.diff(stored), np.diff(H.reshape(-1))) < 1e-12


@pytest.fixture(scope="module")
def energy_motion(random_arm):
    """Noise-free samples of the random arm along a Fourier trajectory, at 2 ms and 1 ms."""
    eom, _ = random_arm
    out = {}
    for step in (2e-3, 1e-3):
        t, theta, dtheta, ddtheta = fourier_motion(eom.n, step, 20.0)
        out[step] = t, theta, dtheta, eom.inverse_dynamics(theta, dtheta, ddtheta)
    return out


def test_energy_identification_is_limited_by_its_quadrature(random_arm, energy_motion):
    """Noise-free data: β̂'s error is the quadrature's, falling as h² (trapezoid) and h⁴
    (Simpson) with the step h; Simpson at 1 ms recovers β to 1e-9."""
    eom, base = random_arm
    error = {}
    for rule in ("trapezoid", "simpson"):
        for step, (t, theta, dtheta, tau) in energy_motion.items():
            estimate = sd.identify_energy(base, t, theta, dtheta, tau, window=int(round(0.02 / step)), rule=rule)
            error[rule, step] = relative(estimate.values, base.values)
    assert estimate.names == base.names and 1 < estimate.condition < 1e5
    assert 3.5 < error["trapezoid", 2e-3] / error["trapezoid", 1e-3] < 4.5
    assert error["trapezoid", 1e-3] < 1e-4
    assert error["simpson", 2e-3] / error["simpson", 1e-3] > 10
    assert error["simpson", 1e-3] < 1e-9


@pytest.mark.parametrize("known", [False, True])
def test_energy_identification_from_noisy_torques_is_within_the_reported_deviations(random_arm, energy_motion, known):
    eom, base = random_arm
    t, theta, dtheta, tau = energy_motion[2e-3]
    sigma = np.array([0.05, 0.2, 0.1, 0.02]) if known else np.full(eom.n, 0.1)
    rng = np.random.default_rng(12)
    tau = tau + rng.normal(size=tau.shape) * sigma
    estimate = sd.identify_energy(base, t, theta, dtheta, tau, window=10, noise=sigma if known else None,
                                  rule="simpson")
    z = (estimate.values - base.values) / estimate.std
    assert np.abs(z).max() < 4.5
    assert 0.6 < np.sqrt(np.mean(z ** 2)) < 1.5
    assert np.abs(estimate.noise / sigma - 1).max() < 0.1


def test_identify_energy_refuses_what_it_cannot_use(random_arm, energy_motion):
    eom, base = random_arm
    t, theta, dtheta, tau = (x[:400] for x in energy_motion[2e-3])
    with pytest.raises(sd.SerialdynError, match="t: .* is not a time line; expected 400 strictly increasing"):
        sd.identify_energy(base, t[::-1], theta, dtheta, tau)
    with pytest.raises(sd.SerialdynError, match="t: .* expected 400"):
        sd.identify_energy(base, t[:-1], theta, dtheta, tau)
    with pytest.raises(sd.SerialdynError, match="t: .* is not a time line"):
        sd.identify_energy(base, np.where(t > 0.5, np.nan, t), theta, dtheta, tau)
    with pytest.raises(sd.SerialdynError, match="tau: 399 samples where theta has 400"):
        sd.identify_energy(base, t, theta, dtheta, tau[:-1])
    with pytest.raises(sd.SerialdynError, match="window: 0 is not a count"):
        sd.identify_energy(base, t, theta, dtheta, tau, window=0)
    with pytest.raises(sd.SerialdynError, match="window: 5 is odd; expected an even count of sample intervals for Simpson's rule"):
        sd.identify_energy(base, t, theta, dtheta, tau, window=5, rule="simpson")
    with pytest.raises(sd.SerialdynError, match="rule: 'midpoint' is not a quadrature rule"):
        sd.identify_energy(base, t, theta, dtheta, tau, rule="midpoint")
    with pytest.raises(sd.SerialdynError, match="theta: 400 samples make 13 windows of 30 intervals for 17 base"):
        sd.identify_energy(base, t, theta, dtheta, tau, window=30)
    with pytest.raises(sd.SerialdynError, match="noise: 'joints' is not a noise model of energies"):
        sd.identify_energy(base, t, theta, dtheta, tau, noise="joints")
    with pytest.raises(sd.SerialdynError, match="name: 'y_T' is not a base regressor"):
        base.function("y_T")


# The regressor in C: NAME_regressor (strict compilation of it is in test_codegen's build)

GEOMETRY = {"a1": 0.5, "a2": 0.4, "a3": 0.3, "g": 9.81}


@pytest.fixture(scope="module")
def compiled_planar(tmp_path_factory):
    eom = sd.derive(sd.planar(3, viscous=["b1", "b2", "b3"]))       # symbols in Y and in π
    base = sd.regressor(eom, friction=True).base_at(GEOMETRY)
    return eom, eom.compile(cache=tmp_path_factory.mktemp("serialdyn-cache"), base=base)


def test_compiled_regressor_is_y_with_friction_and_armature(compiled_planar):
    eom, fast = compiled_planar
    reg = sd.regressor(eom, friction=True, armature=True)
    rng = np.random.default_rng(9)
    params = dict(zip(eom.param_names, rng.uniform(0.2, 2.0, len(eom.param_names))))
    theta, dtheta, ddtheta = states(rng, 3, 5)
    ours = fast.regressor(theta, dtheta, ddtheta, params=params)
    assert ours.shape == (15, 39)
    assert relative(ours, reg.evaluate(theta, dtheta, ddtheta, params=params)) < 1e-13
    assert relative(fast.regressor(theta[2], dtheta[2], ddtheta[2], params=params), ours[6:9]) == 0
    vector = np.array([params[name] for name in eom.param_names])     # taken as given, by the caller
    assert np.array_equal(fast.regressor(theta, dtheta, ddtheta, params=vector), ours)
    assert np.array_equal(fast.regressor(theta[2], dtheta[2], ddtheta[2], params=vector), ours[6:9])
    assert relative(ours @ reg.parameter_values(params),
                    eom.inverse_dynamics(theta, dtheta, ddtheta, params=params).reshape(-1)) < 1e-12
    with pytest.raises(sd.SerialdynError, match="params: missing"):
        fast.regressor(theta, dtheta, ddtheta)


def test_compiled_base_regressor_is_y_b(compiled_planar):
    eom, fast = compiled_planar
    base = fast.base
    rng = np.random.default_rng(10)
    params = dict(zip(eom.param_names, rng.uniform(0.2, 2.0, len(eom.param_names))), **GEOMETRY)
    theta, dtheta, ddtheta = states(rng, 3, 4)
    ours = fast.base_regressor(theta, dtheta, ddtheta, params=params)
    assert ours.shape == (12, base.b) and base.b == 15            # 9 inertial, FV and FC of each joint
    assert relative(ours, base.evaluate(theta, dtheta, ddtheta)) < 1e-13
    vector = np.array([params[name] for name in eom.param_names])
    assert np.array_equal(fast.base_regressor(theta, dtheta, ddtheta, params=vector), ours)
    assert relative(ours @ base.parameter_values(params),
                    eom.inverse_dynamics(theta, dtheta, ddtheta, params=params).reshape(-1)) < 1e-12


def test_the_header_names_the_regressor_s_columns(tmp_path):
    eom = sd.derive(sd.planar(lengths=[1.0, 0.5]))
    header = open(sd.generate_c(eom, tmp_path, "arm")[0]).read()
    assert "#define arm_NREG 26" in header
    assert "#define arm_REG_M1 0" in header and "#define arm_REG_ZZ2 19" in header and "#define arm_REG_IA2 25" in header
    assert "int arm_regressor(const double *theta, const double *dtheta, const double *ddtheta," in header
    assert "base_regressor" not in header
    base = sd.regressor(eom).base
    header = open(sd.generate_c(eom, tmp_path, "arm", base=base)[0]).read()
    assert "#define arm_NBASE 6" in header
    assert "#define arm_BASE_ZZ1R 2   /* ZZ1R = ZZ1 + M2 */" in header
    with pytest.raises(sd.SerialdynError, match="base: .* is not base parameters of these equations"):
        sd.generate_c(sd.derive(sd.planar(lengths=[1.0, 0.5])), tmp_path, "arm", base=base)
    with pytest.raises(sd.SerialdynError, match="'base_regressor' asked for without base="):
        sd.generate_c(eom, tmp_path, "arm", functions=["base_regressor"])


# Excitation trajectories and the worked example

def test_fourier_trajectory_is_periodic_and_its_derivatives_are_analytic():
    rng = np.random.default_rng(0)
    trajectory = sd.FourierTrajectory(rng.normal(size=(2, 3)), rng.normal(size=(2, 3)), np.array([0.1, -0.2]), 4.0)
    theta, dtheta, ddtheta = trajectory.sample([0.7])
    h = 1e-6
    ahead, behind = trajectory.sample([0.7 + h]), trajectory.sample([0.7 - h])
    assert np.abs((ahead[0] - behind[0]) / (2 * h) - dtheta).max() < 1e-8
    assert np.abs((ahead[1] - behind[1]) / (2 * h) - ddtheta).max() < 1e-8
    assert np.abs(trajectory.sample([4.7])[0] - theta).max() < 1e-12


def test_excitation_improves_the_condition_number_within_the_limits():
    eom = sd.derive(sd.planar(lengths=[0.5, 0.4, 0.3], masses=[2.0, 1.5, 1.0], inertias=[0.1, 0.05, 0.02]))
    base = sd.regressor(eom).base
    trajectory, before, after = sd.excitation(base, -2.5, 2.5, 3.0, harmonics=4, samples=60)
    assert after < 0.5 * before
    theta, dtheta, ddtheta = trajectory.sample(np.arange(60) * 10.0 / 60)
    assert theta.min() >= -2.5 - 1e-6 and theta.max() <= 2.5 + 1e-6 and np.abs(dtheta).max() <= 3.0 + 1e-6
    assert np.linalg.cond(base.evaluate(theta, dtheta, ddtheta)) == pytest.approx(after, rel=1e-6)
    with pytest.raises(sd.SerialdynError, match="upper: .* is not above lower"):
        sd.excitation(base, 1.0, 0.0, 1.0)
    with pytest.raises(sd.SerialdynError, match="velocity: .* expected positive numbers"):
        sd.excitation(base, -1.0, 1.0, [1.0, 0.0, 1.0])
    with pytest.raises(sd.SerialdynError, match="harmonics: 0 is not a count"):
        sd.excitation(base, -1.0, 1.0, 1.0, harmonics=0)
    for t in ([], "x", None, [0.0, np.nan], np.inf):   # no NaN samples, no numpy error
        with pytest.raises(sd.SerialdynError, match="t: .* is not times; expected a finite number"):
            trajectory.sample(t)
    with pytest.raises(sd.SerialdynError, match=r"criterion: 'cond' is not an excitation criterion; expected one "
                                                r"of \['condition', 'log_det'\]"):
        sd.excitation(base, -1.0, 1.0, 1.0, criterion="cond")
    with pytest.raises(sd.SerialdynError, match=r"samples: 1000000000 is not a count; expected an integer from 2 to 2000"):
        sd.excitation(base, -1.0, 1.0, 1.0, samples=10**9)


def test_each_excitation_criterion_wins_on_its_own_measure():
    """The planar 3R from the same start: criterion "condition" reaches a lower condition
    number than "log_det" (3.6 against 13), "log_det" a larger log det WᵀW (43 against 35)."""
    eom = sd.derive(sd.planar(lengths=[0.5, 0.4, 0.3], masses=[2.0, 1.5, 1.0], inertias=[0.1, 0.05, 0.02]))
    base = sd.regressor(eom).base
    reached = {}
    for criterion in ("condition", "log_det"):
        trajectory, before, after = sd.excitation(base, -2.5, 2.5, 3.0, harmonics=4, samples=60, criterion=criterion)
        W = base.evaluate(*trajectory.sample(np.arange(60) * 10.0 / 60))
        reached[criterion] = after, np.linalg.slogdet(W.T @ W)[1]
    assert reached["condition"][0] < 0.5 * reached["log_det"][0]
    assert reached["log_det"][1] > reached["condition"][1] + 5


def test_the_condition_criterion_bounds_the_condition_number():
    """exp of the smooth criterion lies between cond W and b^(1/k) cond W, on random W of
    condition numbers from 1 to 1e6."""
    from serialdyn.identification.excitation import SHARPNESS, _log_condition

    A = ca.MX.sym("A", 6, 6)
    criterion = ca.Function("criterion", [A], [_log_condition(A)])
    rng = np.random.default_rng(0)
    for spread in (0.0, 1.0, 3.0, 6.0):
        U, _ = np.linalg.qr(rng.normal(size=(40, 6)))
        V, _ = np.linalg.qr(rng.normal(size=(6, 6)))
        W = U * np.logspace(0, -spread, 6) @ V.T * 7.0
        bound, condition = np.exp(float(criterion(W.T @ W / 40))), np.linalg.cond(W)
        assert condition * (1 - 1e-9) <= bound <= 6 ** (1 / SHARPNESS) * condition * (1 + 1e-9)


def test_the_worked_example_identifies_the_panda(tmp_path):
    """examples/identify_panda.py: simulated, noisy data; β̂ within its deviations, and the
    validation run's torques predicted to the noise level."""
    example = runpy.run_path(str(EXAMPLE))
    result = example["main"](["--out", str(tmp_path)])
    assert np.abs(result["scaled"]).max() < 5
    assert np.all(np.abs(result["rms"] / example["NOISE"] - 1) < 0.15)
    assert (tmp_path / "identification.png").stat().st_size > 10_000


def test_physical_parameters_are_rigid_bodies_that_reproduce_the_estimate(random_arm):
    """From noisy data and a prior 30 % off (some of its bodies impossible): every body's
    pseudo-inertia ends positive semidefinite, K π within the estimate's uncertainty of β̂
    (Mahalanobis distance below √b), and the true β within its deviations."""
    from serialdyn.identification.physical import pseudo_inertia

    eom, base = random_arm
    rng = np.random.default_rng(2)
    theta, dtheta, ddtheta = excited(rng, eom.n, 2000)
    sigma = np.array([0.05, 0.2, 0.1, 0.02])
    tau = eom.inverse_dynamics(theta, dtheta, ddtheta) + rng.normal(size=theta.shape) * sigma
    estimate = sd.identify(base, theta, dtheta, ddtheta, tau, noise=sigma)
    prior = base.regressor.values * rng.uniform(0.7, 1.3, base.regressor.p)
    assert min(np.linalg.eigvalsh(pseudo_inertia(prior[10 * i:10 * i + 10])).min() for i in range(eom.n)) < -0.01
    physical = sd.physical_parameters(estimate, base, prior=prior)
    for i in range(eom.n):
        P = pseudo_inertia(physical.values[10 * i:10 * i + 10])
        assert np.linalg.eigvalsh(P).min() >= -1e-12 * np.abs(P).max()
    assert physical.distance < np.sqrt(base.b)
    assert np.abs((physical.beta - base.values) / estimate.std).max() < 4.5
    with pytest.raises(sd.SerialdynError, match="prior: .* expected 52 finite numbers"):
        sd.physical_parameters(estimate, base, prior=[1.0])
    with pytest.raises(sd.SerialdynError, match="prior: .* expected 52 finite numbers"):
        sd.physical_parameters(estimate, base, prior=["x"] * 52)
    with pytest.raises(sd.SerialdynError, match="prior: .* expected 52 finite numbers of magnitude at most 1e\\+50"):
        sd.physical_parameters(estimate, base, prior=[1e300] * 52)   # its distance overflowed
    for iterations in (-1, "x", 2.5):   # CasADi's RuntimeError
        with pytest.raises(sd.SerialdynError, match="iterations: .* is not a count; expected an integer >= 1"):
            sd.physical_parameters(estimate, base, iterations=iterations)
    with pytest.raises(sd.SerialdynError, match="estimate: 3 is not an estimate of these base parameters"):
        sd.physical_parameters(3, base)
    with pytest.raises(sd.SerialdynError, match="base: 'base' is not base parameters"):
        sd.physical_parameters(estimate, "base")
