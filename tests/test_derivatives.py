"""Partial derivatives of the dynamics: eom.tau_wrt_theta, ..., their CasADi Functions, the
numeric and compiled methods and the generated C.

Checked against Pinocchio's computeRNEADerivatives and computeABADerivatives on arms of
example-robot-data and the odd arm, with the joints' friction added to Pinocchio's side by
hand (its algorithms have none: ∂τ/∂θ̇ += diag(b), and the ABA taken at τ - friction, so
∂θ̈/∂θ̇ -= I⁻¹ diag(b)); against fourth-order central differences of serialdyn's own τ and
θ̈; the C against CasADi, under the sanitizers, and from several threads.
"""

import ctypes
import math
import re
import threading
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

import serialdyn as sd
from serialdyn.c import codegen
from serialdyn.mechanics import analytical_derivatives
from cbuild import CC, SANITIZE, compile_c, symbols
from pin_oracle import EXAMPLE_ROBOTS, Oracle, relative_error
from random_chains import random_chain

ODD_ARM = Path(__file__).parent / "urdf" / "odd_arm.urdf"
# name -> (URDF, tip): a continuous joint (kinova), damping and friction (xarm), a
# prismatic joint and unaligned axes (odd), damping in another package's file (pybullet's iiwa)
ARMS = {
    "panda": (EXAMPLE_ROBOTS / "panda_description/urdf/panda.urdf", "panda_hand"),
    "ur5": (EXAMPLE_ROBOTS / "ur_description/urdf/ur5_robot.urdf", "wrist_3_link"),
    "kinova": (EXAMPLE_ROBOTS / "kinova_description/robots/kinova.urdf", "j2s6s200_link_6"),
    "xarm": (EXAMPLE_ROBOTS / "xarm_description/urdf/xarm7.urdf", "link7"),
    "odd": (ODD_ARM, "l4"),
    "iiwa": (Path(__file__).parent / "urdf" / "pybullet_data" / "kuka_iiwa" / "model.urdf", "lbr_iiwa_link_7"),
}
INVERSE = "inverse_dynamics_derivatives"
FORWARD = "forward_dynamics_derivatives"
RTOL = 1e-9
POINTER = ctypes.POINTER(ctypes.c_double)


@pytest.fixture(scope="module")
def arms():
    return {name: sd.derive(sd.from_urdf(path, tip=tip)) for name, (path, tip) in ARMS.items()}


@pytest.fixture(scope="module")
def library(arms, tmp_path_factory):
    """The two derivative functions of every arm (by tangent sweeps, but the odd arm's also
    straight-line, odd_straight), of the odd arm also with loops (the Cholesky factor,
    I⁻¹ and the products of the forward ones too, as beyond codegen.UNROLLED_UP_TO joints) and
    by tangent sweeps, and of the symbolic planar 3R, also by tangent sweeps, in one shared
    object (-O0: the test is of correctness). Sweeps run in pairs (SD_PAIRED_SWEEPS) but in
    the units *_one, whose C starts with #define SD_NO_PAIRED_SWEEPS: one direction at a time."""
    directory = tmp_path_factory.mktemp("derivatives")
    planar = sd.derive(sd.planar(3))
    units = dict(arms, odd_loops=arms["odd"], odd_straight=arms["odd"], planar=planar, odd_sweeps=arms["odd"],
                 planar_sweeps=planar,
                 panda_one=arms["panda"], odd_sweeps_one=arms["odd"], planar_sweeps_one=planar)
    sources = [generated(eom, directory, name, loops=name == "odd_loops") for name, eom in units.items()]
    for source in [x for x in sources if x.endswith("_one.c")]:
        Path(source).write_text("#define SD_NO_PAIRED_SWEEPS 1\n" + Path(source).read_text())
    return ctypes.CDLL(str(compile_c(sources, directory / "derivatives.so", ["-O0", "-fPIC", "-shared"]))), units


def generated(eom, directory, name, loops=False):
    """NAME.c of the two derivative functions; by tangent sweeps whatever their size and the
    compiler's AVX when the name ends in _sweeps (or _sweeps_one), straight-line whatever their
    size when it ends in _straight; with the forward ones' factor, inverse and products as C
    loops when it ends in _loops."""
    with pytest.MonkeyPatch.context() as patch:
        if name.endswith("_straight"):
            patch.setattr(codegen, "SWEEPS_FROM", math.inf)
        if name.endswith(("_sweeps", "_sweeps_one")):
            patch.setattr(codegen, "SWEEPS_FROM", 0)
            patch.setattr(codegen, "SWEEPS_FROM_AVX", 0)
        if name.endswith("_loops"):
            patch.setattr(codegen, "UNROLLED_UP_TO", 0)
            patch.setattr(codegen, "PAIRED_ROWS_UP_TO", 0)
        return sd.generate_c(eom, directory, name, functions=[INVERSE, FORWARD], loops=loops, batch=True)[1]


def test_batches_agree_with_single_states(arms, library):
    """Batches of the tangent sweeps' units (the Panda here, without AVX; every function of
    *_sweeps) run the sweeps in pairs state by state; with the sweeps one direction at a time
    (SD_NO_PAIRED_SWEEPS, *_one), and the Kinova's (whose straight-line code is under
    codegen.STATES_PAIRED_UP_TO operations) beside the sweeps in pairs, they pair the
    straight-line code two states at a time (c/lanes.py): the same derivatives to rounding,
    for an odd number of states."""
    dll, units = library
    rng = np.random.default_rng(12)
    for name in ("panda", "kinova", "odd_sweeps", "planar_sweeps", "panda_one", "odd_sweeps_one",
                 "planar_sweeps_one"):
        eom = units[name]
        n, params = eom.n, (rng.uniform(0.5, 1.5, len(eom.param_names)) if eom.param_names else None)
        states = [np.ascontiguousarray(rng.uniform(-1, 1, (3, n))) for _ in range(3)]
        for function, count in ((INVERSE, 2), (FORWARD, 3)):
            single = np.concatenate([np.concatenate([o.T.reshape(-1) for o in c_call(
                dll, name, function, n, *(x[k] for x in states), params=params, outputs=count)[1]]) for k in range(3)])
            batch = np.empty(3 * count * n * n)
            status = getattr(dll, f"{name}_{function}_stacked_batch")(
                3, *(x.ctypes.data_as(POINTER) for x in states),
                None if params is None else params.ctypes.data_as(POINTER), batch.ctypes.data_as(POINTER))
            assert status == 0
            assert np.abs(batch - single).max() <= 1e-12 * np.abs(single).max(), (name, function)


def c_call(dll, name, function, n, *inputs, params=None, outputs=2, fill=0.0):
    """NAME_<function>(inputs..., params, outputs...): (status, the n x n outputs)."""
    arrays = [np.ascontiguousarray(x, dtype=float) for x in inputs]
    outs = [np.full(n * n, fill) for _ in range(outputs)]
    p = None if params is None else np.ascontiguousarray(params, dtype=float)
    status = getattr(dll, f"{name}_{function}")(*(a.ctypes.data_as(POINTER) for a in arrays),
                                                None if p is None else p.ctypes.data_as(POINTER),
                                                *(o.ctypes.data_as(POINTER) for o in outs))
    return status, [o.reshape(n, n).T for o in outs]   # column-major


def states(n, seed, count=3):
    """(θ, θ̇, θ̈, τ), θ̇ kept away from 0 so that Coulomb friction is smooth around it."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        theta, ddtheta, tau = (rng.uniform(-s, s, n) for s in (np.pi, 3.0, 5.0))
        dtheta = rng.choice([-1.0, 1.0], n) * rng.uniform(0.2, 2.0, n)
        out.append((theta, dtheta, ddtheta, tau))
    return out


def pinocchio_derivatives(oracle, theta, dtheta, ddtheta, tau):
    """(∂τ/∂θ, ∂τ/∂θ̇), (∂θ̈/∂θ, ∂θ̈/∂θ̇, ∂θ̈/∂τ) from Pinocchio, the joints' viscous friction
    b θ̇ added (Coulomb's derivative is 0 away from θ̇ = 0)."""
    model, data, q = oracle.model, oracle.data, oracle.q(theta)
    b = np.diag(model.damping)
    wrt_q, wrt_v, _ = pin.computeRNEADerivatives(model, data, q, dtheta, ddtheta)
    inverse = (wrt_q.copy(), wrt_v + b)
    pin.computeABADerivatives(model, data, q, dtheta, tau - oracle.friction(dtheta))
    minv = np.triu(data.Minv) + np.triu(data.Minv, 1).T
    forward = (data.ddq_dq.copy(), data.ddq_dv - minv @ b, minv)
    return inverse, forward


def assert_close(ours, theirs, what, rtol=RTOL):
    for k, (a, b) in enumerate(zip(ours, theirs)):
        error = relative_error(a, b)
        assert error <= rtol, f"{what}, output {k}: relative error {error:.2e} > {rtol:.0e}"


@pytest.mark.parametrize("name", list(ARMS))
def test_against_pinocchio(arms, library, name):
    """CasADi's evaluation of the Euler-Lagrange derivatives and the generated C (Newton-Euler)
    against Pinocchio's analytical derivatives."""
    eom, (dll, _) = arms[name], library
    oracle = Oracle.from_urdf(*ARMS[name])
    assert [j.name for j in eom.chain.joints] == oracle.joint_names
    for theta, dtheta, ddtheta, tau in states(eom.n, seed=eom.n):
        inverse, forward = pinocchio_derivatives(oracle, theta, dtheta, ddtheta, tau)
        assert_close(eom.inverse_dynamics_derivatives(theta, dtheta, ddtheta), inverse, f"{name} inverse")
        assert_close(eom.forward_dynamics_derivatives(theta, dtheta, tau), forward, f"{name} forward")
        status, c_inverse = c_call(dll, name, INVERSE, eom.n, theta, dtheta, ddtheta)
        assert status == 0
        assert_close(c_inverse, inverse, f"{name} inverse, C")
        status, c_forward = c_call(dll, name, FORWARD, eom.n, theta, dtheta, tau, outputs=3)
        assert status == 0
        assert_close(c_forward, forward, f"{name} forward, C")


@pytest.mark.parametrize("name", list(ARMS) + ["planar"])
def test_the_analytical_recursions_against_pinocchio_and_forward_mode(arms, name):
    """mechanics.analytical_derivatives (world frame) against Pinocchio's derivatives and the
    forward-mode Jacobians of Newton–Euler (eom.tau_wrt_*): every arm (a prismatic joint and
    unaligned axes on the odd one, friction on the xArm) and the symbolic planar 3R."""
    eom = sd.derive(sd.planar(3)) if name == "planar" else arms[name]
    terms = analytical_derivatives.tau_derivatives(eom.chain, eom.theta, eom.dtheta, eom.ddtheta, eom.friction)
    symbols = [eom.theta, eom.dtheta, eom.ddtheta, eom.params]
    analytical = ca.Function("analytical", symbols, list(terms))
    forward_mode = ca.Function("forward_mode", symbols, [eom.tau_wrt_theta, eom.tau_wrt_dtheta])
    oracle = None if name == "planar" else Oracle.from_urdf(*ARMS[name])
    params = np.random.default_rng(3).uniform(0.5, 1.5, len(eom.param_names))
    for theta, dtheta, ddtheta, tau in states(eom.n, seed=21):
        ours = [np.array(x) for x in analytical(theta, dtheta, ddtheta, params)]
        assert_close(ours, [np.array(x) for x in forward_mode(theta, dtheta, ddtheta, params)], name, 1e-12)
        if oracle is not None:
            assert_close(ours, pinocchio_derivatives(oracle, theta, dtheta, ddtheta, tau)[0], name)


@pytest.mark.parametrize("seed", range(4))
def test_the_analytical_recursions_on_random_chains(seed):
    """Random placements and axes, a third of the joints prismatic, friction and rotors: the
    analytical recursions equal forward mode to 1e-12."""
    rng = np.random.default_rng(seed)
    eom = sd.derive(random_chain(int(rng.integers(2, 8)), rng, friction=True, armature=True))
    terms = analytical_derivatives.tau_derivatives(eom.chain, eom.theta, eom.dtheta, eom.ddtheta, eom.friction)
    symbols = [eom.theta, eom.dtheta, eom.ddtheta]
    analytical = ca.Function("analytical", symbols, list(terms))
    forward_mode = ca.Function("forward_mode", symbols, [eom.tau_wrt_theta, eom.tau_wrt_dtheta])
    for theta, dtheta, ddtheta, _ in states(eom.n, seed=seed):
        assert_close([np.array(x) for x in analytical(theta, dtheta, ddtheta)],
                     [np.array(x) for x in forward_mode(theta, dtheta, ddtheta)], f"seed {seed}", 1e-12)


def central_difference(f, x, h):
    """df/dx by the fourth-order central difference [f(x-2h) - 8 f(x-h) + 8 f(x+h) - f(x+2h)] / 12h,
    one column per coordinate of x; f maps (N, n) states to (N, n) values."""
    n = x.shape[0]
    steps = np.array([-2, -1, 1, 2])[:, None, None] * h * np.eye(n)[None]   # (4, n, n)
    values = f((x[None, None, :] + steps).reshape(-1, n)).reshape(4, n, n)
    return (values[0] - 8 * values[1] + 8 * values[2] - values[3]).T / (12 * h)


# The step: the truncation error is h⁴/30 |f⁽⁵⁾|, the rounding error about 1.5 ε |f| / h
# (ε = 2.2e-16), so h = 2e-4 keeps rounding near 2e-12 relative. θ̈ of the xArm, whose I⁻¹
# reaches 7e3 at the wrist, has large fifth derivatives in θ: measured on it, h = 1e-3 errs by
# 3e-9 (truncation), 3e-4 and 1e-4 by 1e-11 to 3e-11, 3e-5 by 1e-10 (rounding). 2e-4 is two
# orders below the tolerance on every arm here, and a wrong entry shows (see the next test).
STEP = 2e-4


@pytest.mark.parametrize("name", ["panda", "xarm", "odd"])
def test_against_central_differences(arms, library, name):
    """Both functions against differences of serialdyn's own τ and θ̈ (friction included)."""
    eom, (dll, _) = arms[name], library
    for theta, dtheta, ddtheta, tau in states(eom.n, seed=11, count=2):
        inverse = (central_difference(lambda x: eom.inverse_dynamics(x, dtheta, ddtheta), theta, STEP),
                   central_difference(lambda x: eom.inverse_dynamics(theta, x, ddtheta), dtheta, STEP))
        forward = (central_difference(lambda x: eom.forward_dynamics(x, dtheta, tau), theta, STEP),
                   central_difference(lambda x: eom.forward_dynamics(theta, x, tau), dtheta, STEP),
                   central_difference(lambda x: eom.forward_dynamics(theta, dtheta, x), tau, STEP))
        assert_close(eom.inverse_dynamics_derivatives(theta, dtheta, ddtheta), inverse, f"{name} inverse")
        assert_close(eom.forward_dynamics_derivatives(theta, dtheta, tau), forward, f"{name} forward")
        assert_close(c_call(dll, name, INVERSE, eom.n, theta, dtheta, ddtheta)[1], inverse, f"{name} inverse, C")
        assert_close(c_call(dll, name, FORWARD, eom.n, theta, dtheta, tau, outputs=3)[1], forward,
                     f"{name} forward, C")


def test_the_differences_can_fail(arms):
    """The check above sees an error of 1e-8 relative in one entry."""
    eom = arms["odd"]
    theta, dtheta, ddtheta, _ = states(eom.n, seed=11)[0]
    expected = central_difference(lambda x: eom.inverse_dynamics(x, dtheta, ddtheta), theta, STEP)
    wrong = eom.inverse_dynamics_derivatives(theta, dtheta, ddtheta)[0].copy()
    wrong[1, 2] += 1e-8 * np.max(np.abs(wrong))
    assert relative_error(wrong, expected) > RTOL


def test_coulomb_friction_has_derivative_zero_even_at_rest(arms, library):
    """At θ̇ = 0, where sign has no derivative, ∂τ/∂θ̇ is diag(b): Coriolis terms vanish and
    Coulomb friction contributes 0 by convention."""
    eom, (dll, _) = arms["xarm"], library
    assert any(not j.coulomb.is_zero() for j in eom.chain.joints)
    b = np.diag([float(j.viscous) for j in eom.chain.joints])
    theta, zero = np.linspace(-1, 1, eom.n), np.zeros(eom.n)
    assert np.allclose(eom.inverse_dynamics_derivatives(theta, zero, zero)[1], b, rtol=0, atol=1e-15)
    assert np.allclose(c_call(dll, "xarm", INVERSE, eom.n, theta, zero, zero)[1][1], b, rtol=0, atol=1e-15)


def test_loops_equal_straight_line_code(arms, library):
    dll, _ = library
    eom = arms["odd"]
    for theta, dtheta, ddtheta, tau in states(eom.n, seed=5):
        for function, x, count in ((INVERSE, ddtheta, 2), (FORWARD, tau, 3)):
            straight = c_call(dll, "odd", function, eom.n, theta, dtheta, x, outputs=count)[1]
            looped = c_call(dll, "odd_loops", function, eom.n, theta, dtheta, x, outputs=count)[1]
            assert_close(looped, straight, function, 1e-13)


def test_tangent_sweeps_equal_straight_line_code(arms, library, monkeypatch):
    """The tangent sweeps of the odd arm (a prismatic joint, unaligned axes) and of the
    symbolic planar 3R equal their straight-line code; the Panda's and the xArm's are checked
    against Pinocchio above."""
    dll, units = library
    unit = lambda: codegen.Unit(arms["odd"], "odd", "recursive", False).tau_derivatives().cname
    assert unit() == "odd_tau_sweeps_or_straight"
    monkeypatch.setattr(codegen, "SWEEPS_FROM", math.inf)
    assert unit() == "odd_tau_derivatives"
    monkeypatch.setattr(codegen, "SWEEPS_FROM", 0)
    monkeypatch.setattr(codegen, "SWEEPS_FROM_AVX", 0)
    assert unit() == "odd_tau_sweeps"
    for name, reference in (("odd", "odd_straight"), ("planar", "planar")):
        eom, params = units[name], np.linspace(0.5, 2.0, len(units[name].param_names)) if name == "planar" else None
        for theta, dtheta, ddtheta, tau in states(eom.n, seed=6):
            for function, x, count in ((INVERSE, ddtheta, 2), (FORWARD, tau, 3)):
                straight = c_call(dll, reference, function, eom.n, theta, dtheta, x, params=params,
                                  outputs=count)[1]
                swept = c_call(dll, f"{name}_sweeps", function, eom.n, theta, dtheta, x, params=params,
                               outputs=count)[1]
                assert_close(swept, straight, f"{name} {function}", 1e-13)


def avx_runs():
    """Whether this machine runs AVX code (Linux's /proc/cpuinfo says so)."""
    cpuinfo = Path("/proc/cpuinfo")
    return cpuinfo.exists() and " avx " in f" {cpuinfo.read_text()} ".replace("\n", " ")


def test_sweeps_in_pairs_and_one_at_a_time_equal_casadi(arms, library):
    """The tangent sweeps in pairs (θ_j and θ̇_j in the two lanes of a vector) and one
    direction at a time (SD_NO_PAIRED_SWEEPS) each compiled where expected, and equal to CasADi's
    evaluation of the symbolic derivatives to 1e-12: the Panda, the xArm (friction), the odd
    arm (a prismatic joint) and the planar 3R (params)."""
    dll, units = library
    defined = {name for kind, name in symbols(Path(dll._name)) if kind in "tT"}
    for name in ("panda", "xarm", "odd_sweeps", "planar_sweeps", "panda_one", "odd_sweeps_one", "planar_sweeps_one"):
        one = name.endswith("_one")
        assert (f"{name}_tau_sweeps_paired" in defined) != one and (f"{name}_tau_sweeps_one" in defined) == one, name
        eom = units[name]
        params = np.linspace(0.5, 2.0, len(eom.param_names)) if eom.param_names else None
        for theta, dtheta, ddtheta, _ in states(eom.n, seed=9, count=2):
            expected = eom.inverse_dynamics_derivatives(theta, dtheta, ddtheta, params=params)
            got = c_call(dll, name, INVERSE, eom.n, theta, dtheta, ddtheta, params=params)[1]
            assert_close(got, expected, name, 1e-12)


def test_the_pandas_sweeps_pair_the_directions_that_move_tau(arms):
    """The Panda's θ_0 moves no τ (its axis is along gravity): its sweeps in pairs leave it
    out and pair the other 13 directions in the order they enter the chain, the last alone
    (the C of which test_sweeps_in_pairs_and_one_at_a_time_equal_casadi checks)."""
    unit = codegen.Unit(arms["panda"], "panda", "recursive", False)
    unit.tau_derivatives()
    one, paired = (unit.functions[f"panda_tau_sweeps_{x}"].plan for x in ("one", "paired"))
    assert [d for d, (_, taus) in enumerate(one.directions) if not any(taus)] == [0]
    assert paired.columns == ((7, 1), (8, 2), (9, 3), (10, 4), (11, 5), (12, 6), (13, None))


@pytest.mark.skipif(not avx_runs(), reason="needs a CPU with AVX")
@pytest.mark.parametrize("name, per_paired", [("panda", 1.0), ("xarm", 1.0), ("xarm", 1.1)])
def test_with_avx_the_straight_line_code_is_compiled_else_the_sweeps(arms, library, tmp_path, monkeypatch, name,
                                                                     per_paired):
    """The Panda's C holds forward mode's straight-line code (5926 operations) beside the
    tangent sweeps in pairs (4435), the xArm's the analytical recursions' (5975 beside about
    5600): both take the sweeps in pairs, AVX or not; the xArm's inverse derivatives take the
    straight-line code with AVX where it is preferred up to 1.1 times the operations of the
    pairs (codegen.STRAIGHT_AVX_PER_PAIRED), its forward ones the sweeps' kernels in pairs
    still (on the primal pass they share with I and the bias). Without pairs
    (SD_NO_PAIRED_SWEEPS) the straight-line code with AVX, else one direction at a time. Each
    definition is compiled only where it is called; they agree."""
    import subprocess

    dll, _ = library
    eom = arms[name]
    monkeypatch.setattr(codegen, "STRAIGHT_AVX_PER_PAIRED", per_paired)
    source = generated(eom, tmp_path, name)
    flags = ((), ("-mavx",), ("-DSD_NO_PAIRED_SWEEPS",), ("-mavx", "-DSD_NO_PAIRED_SWEEPS"))
    paired, kernels, one, straight = (f"{name}_tau_{x}" for x in ("sweeps_paired", "sweeps_paired_kernels",
                                                                   "sweeps_one", "derivatives"))
    defined = {flag: {paired, kernels, one, straight} & set(re.findall(
        rf"static int ({name}_tau_\w+)\(", subprocess.run([CC, "-E", *flag, source], capture_output=True, text=True,
                                                           check=True).stdout)) for flag in flags}
    with_avx = {straight, kernels} if per_paired > 1 else {paired, kernels}
    assert defined == {(): {paired, kernels}, ("-mavx",): with_avx, ("-DSD_NO_PAIRED_SWEEPS",): {one},
                       ("-mavx", "-DSD_NO_PAIRED_SWEEPS"): {straight}}
    assert ("analytical recursions" in Path(source).read_text()) == (name == "xarm")
    avx = ctypes.CDLL(str(compile_c([source], tmp_path / "avx.so", ["-O0", "-mavx", "-fPIC", "-shared"])))
    for theta, dtheta, ddtheta, tau in states(eom.n, seed=8):
        for function, x, count in ((INVERSE, ddtheta, 2), (FORWARD, tau, 3)):
            assert_close(c_call(avx, name, function, eom.n, theta, dtheta, x, outputs=count)[1],
                         c_call(dll, name, function, eom.n, theta, dtheta, x, outputs=count)[1], function, 1e-12)


def test_split_by_input_cuts_at_what_reads_the_late_input():
    """codegen.split_by_input (the forward derivatives' early and late passes): the outputs
    and work that read the late input y go to the late side, each early value it reads is
    kept once, and the late side on the kept values equals the function."""
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    s = ca.sin(x)
    function = ca.Function("f", [x, y], [ca.vertcat(s * y + s * s, x * x), s + 1])
    early, (kept, stand_ins), late = codegen.split_by_input(function, 1)
    assert [len(e) for e in early] == [1, 1] and [len(e) for e in late] == [1, 0]
    assert early[0][0][0] == 1 and late[0][0][0] == 0 and kept.numel() == 2   # sin x and sin² x
    at = {x: 0.7, y: -1.3}
    values = ca.Function("k", [x], [kept])(at[x])
    got = ca.Function("l", [stand_ins, x, y], [late[0][0][1]])(values, at[x], at[y])
    assert float(got) == pytest.approx(float(function(at[x], at[y])[0][0]), rel=1e-15)
    assert float(ca.Function("e", [x], [early[0][0][1]])(at[x])) == pytest.approx(0.49, rel=1e-15)


@pytest.mark.parametrize("name", ["planar", "planar_sweeps", "planar_sweeps_one"])
def test_symbolic_parameters_and_not_positive_definite(library, name):
    """With params (planar 3R; straight-line, by the sweeps in pairs on the primal pass the
    forward ones share with I and the bias, and by sweeps one direction at a time): the C
    equals CasADi; with every mass and inertia 0, I is not positive definite and the forward
    one returns 1 and writes nothing."""
    dll, units = library
    eom = units[name]
    rng = np.random.default_rng(3)
    params = rng.uniform(0.5, 2.0, len(eom.param_names))
    theta, dtheta, ddtheta, tau = states(3, seed=3)[0]
    assert_close(c_call(dll, name, INVERSE, 3, theta, dtheta, ddtheta, params=params)[1],
                 eom.inverse_dynamics_derivatives(theta, dtheta, ddtheta, params=params), f"{name} inverse", 1e-12)
    assert_close(c_call(dll, name, FORWARD, 3, theta, dtheta, tau, params=params, outputs=3)[1],
                 eom.forward_dynamics_derivatives(theta, dtheta, tau, params=params), f"{name} forward", 1e-12)
    massless = np.where([p[0] in "mI" for p in eom.param_names], 0.0, params)
    status, outs = c_call(dll, name, FORWARD, 3, theta, dtheta, tau, params=massless, outputs=3, fill=7.0)
    assert status == 1 and all(np.all(o == 7.0) for o in outs)


def test_casadi_s_forward_derivatives_refuse_an_inertia_that_is_not_positive_definite():
    """As eom.forward_dynamics and the compiled method do, rather than return NaN."""
    eom = sd.derive(sd.planar(lengths=[1.0, 0.8], masses=[3.0, 0.0], inertias=[0.3, 0.0]))   # massless tip
    zero = np.zeros(2)
    for theta, where in ((zero, r"at theta=\[0.0, 0.0\]"), (np.zeros((3, 2)), "at one of the 3 states")):
        with pytest.raises(sd.SerialdynError, match=f"forward_dynamics: I\\(theta\\) is not positive definite {where}"):
            eom.forward_dynamics_derivatives(theta, zero, zero)
    for term in ("ddtheta_wrt_theta", "ddtheta_wrt_dtheta", "ddtheta_wrt_tau"):
        with pytest.raises(sd.SerialdynError, match="is not positive definite"):
            eom.evaluate(term, theta=zero, dtheta=zero, tau=zero)


def test_threads_calling_at_once_get_identical_results(arms, library):
    """ctypes releases the GIL: four threads run the C at the same time, on shared inputs."""
    dll, _ = library
    n = arms["panda"].n
    inputs = np.random.default_rng(4).uniform(-2.0, 2.0, (100, 3, n))

    def run(_):
        return [c_call(dll, "panda", FORWARD, n, *x, outputs=3)[1] for x in inputs]

    serial = run(None)
    start = threading.Barrier(4)
    with ThreadPoolExecutor(4) as pool:
        results = list(pool.map(lambda k: (start.wait(), run(k))[1], range(4)))
    for result in results:
        assert all(np.array_equal(a, b) for ours, theirs in zip(result, serial) for a, b in zip(ours, theirs))


SANITIZED_DRIVER = r"""
#include <stdio.h>
#include "odd.h"
#include "odd_sweeps.h"

/* Reads theta, dtheta, ddtheta, tau (odd_NDOF values each) per line; prints the five matrices
 * of the straight-line code, then those of the tangent sweeps. */
#define CALL(NAME)                                                                                        \
    if (NAME##_inverse_dynamics_derivatives(x, x + odd_NDOF, x + 2 * odd_NDOF, NULL, out,                 \
                                            out + odd_NDOF * odd_NDOF) != 0) return 2;                    \
    if (NAME##_forward_dynamics_derivatives(x, x + odd_NDOF, x + 3 * odd_NDOF, NULL,                      \
                                            out + 2 * odd_NDOF * odd_NDOF, out + 3 * odd_NDOF * odd_NDOF, \
                                            out + 4 * odd_NDOF * odd_NDOF) != 0) return 3;                \
    for (k = 0; k < 5 * odd_NDOF * odd_NDOF; ++k) printf("%.17g\n", out[k]);

int main(void)
{
    double x[4 * odd_NDOF], out[5 * odd_NDOF * odd_NDOF];
    int k;
    for (;;) {
        for (k = 0; k < 4 * odd_NDOF; ++k)
            if (scanf("%lf", &x[k]) != 1) return 0;
        CALL(odd)
        CALL(odd_sweeps)
    }
}
"""


def test_under_the_sanitizers(arms, tmp_path):
    """The odd arm's C, straight-line and by tangent sweeps, built with
    -fsanitize=address,undefined, equals CasADi."""
    import subprocess

    eom = arms["odd"]
    sources = [generated(eom, tmp_path, name) for name in ("odd", "odd_sweeps")]
    (tmp_path / "driver.c").write_text(SANITIZED_DRIVER)
    program = compile_c([tmp_path / "driver.c", *sources], tmp_path / "driver", [f"-I{tmp_path}", *SANITIZE])
    given = states(eom.n, seed=9)
    text = "\n".join(" ".join(repr(float(v)) for v in np.concatenate(s)) for s in given) + "\n"
    result = subprocess.run([str(program)], input=text, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    values = np.array(result.stdout.split(), dtype=float).reshape(len(given), 2, 5, eom.n, eom.n)
    for (theta, dtheta, ddtheta, tau), got in zip(given, values):
        expected = (eom.inverse_dynamics_derivatives(theta, dtheta, ddtheta)
                    + eom.forward_dynamics_derivatives(theta, dtheta, tau))
        for formulation, matrices in zip(("straight-line", "tangent sweeps"), got):
            assert_close(np.swapaxes(matrices, -1, -2), expected, f"sanitized, {formulation}", 1e-12)


def test_functions_inputs_and_outputs_are_named_as_the_contract_says(arms):
    eom = arms["odd"]
    inverse, forward = eom.function(INVERSE), eom.function(FORWARD)
    assert inverse.name_in() == ["theta", "dtheta", "ddtheta"]
    assert inverse.name_out() == ["tau_wrt_theta", "tau_wrt_dtheta"]
    assert forward.name_in() == ["theta", "dtheta", "tau"]
    assert forward.name_out() == ["ddtheta_wrt_theta", "ddtheta_wrt_dtheta", "ddtheta_wrt_tau"]
    assert eom.function("ddtheta_wrt_tau").name_in() == ["theta"]
    assert eom.function("tau_wrt_dtheta").name_in() == ["theta", "dtheta"]
    theta, dtheta, ddtheta, tau = states(eom.n, seed=1)[0]
    by_keyword = forward(theta=theta, dtheta=dtheta, tau=tau)
    assert np.allclose(np.array(by_keyword["ddtheta_wrt_tau"]), np.linalg.inv(eom.mass_matrix(theta)), rtol=1e-12)
    assert ca.jacobian(eom.tau, eom.ddtheta).shape == eom.tau_wrt_theta.shape   # ∂τ/∂θ̈ is I: not a term


def test_a_symbolic_chain_has_params_last(library):
    _, units = library
    eom = units["planar"]
    assert eom.function(FORWARD).name_in() == ["theta", "dtheta", "tau", "params"]


def test_batches_and_validation(arms):
    eom = arms["odd"]
    rng = np.random.default_rng(2)
    theta, dtheta, ddtheta = (rng.uniform(-1, 1, (4, eom.n)) for _ in range(3))
    batch = eom.inverse_dynamics_derivatives(theta, dtheta, ddtheta)
    assert [x.shape for x in batch] == [(4, eom.n, eom.n)] * 2
    single = eom.inverse_dynamics_derivatives(theta[2], dtheta[2], ddtheta[2])
    assert all(np.array_equal(b[2], s) for b, s in zip(batch, single))
    with pytest.raises(sd.SerialdynError, match="dtheta: shape"):
        eom.inverse_dynamics_derivatives(theta[0], dtheta[0, :2], ddtheta[0])
    with pytest.raises(sd.SerialdynError, match="not a term"):
        eom.function("inverse_dynamics_derivative")


@pytest.fixture(scope="module")
def compiled(arms, tmp_path_factory):
    return arms["odd"].compile(cache=tmp_path_factory.mktemp("cache"))


def test_compiled_equals_casadi_for_one_state_and_batches(arms, compiled):
    eom = arms["odd"]
    rng = np.random.default_rng(6)
    theta, dtheta, ddtheta, tau = (rng.uniform(-1, 1, (5, eom.n)) for _ in range(4))
    for method, third in (("inverse_dynamics_derivatives", ddtheta), ("forward_dynamics_derivatives", tau)):
        expected = getattr(eom, method)(theta, dtheta, third)
        got = getattr(compiled, method)(theta, dtheta, third)
        assert all(g.flags.c_contiguous and g.shape == (5, eom.n, eom.n) for g in got)
        assert_close(got, expected, method, 1e-12)
        one = getattr(compiled, method)(theta[1], dtheta[1], third[1])
        # one state by the sweeps in pairs, batches in pairs of states on the straight-line code
        assert all(o.shape == (eom.n, eom.n) for o in one)
        assert_close(one, [g[1] for g in got], f"{method}, one state", 1e-12)
        shared = getattr(compiled, method)(theta, dtheta[1], third[1].tolist())   # shared and converted
        assert_close([s[1] for s in shared], [g[1] for g in got], f"{method}, shared", 0)
        out = tuple(np.empty((5, eom.n, eom.n)) for _ in expected)
        assert getattr(compiled, method)(theta, dtheta, third, out=out) is out
        assert all(np.array_equal(o, g) for o, g in zip(out, got))
        single = tuple(np.empty((eom.n, eom.n)) for _ in expected)
        assert getattr(compiled, method)(theta[1], dtheta[1], third[1], out=single) is single
        assert all(np.array_equal(o, g) for o, g in zip(single, one))
        # an odd count (the last state without a pair of lanes) and a state shared by all, into out=
        many = [rng.uniform(-1, 1, (301, eom.n)) for _ in range(3)]
        many[1] = many[1][0]
        out = tuple(np.empty((301, eom.n, eom.n)) for _ in expected)
        assert getattr(compiled, method)(*many, out=out) is out
        assert all(np.array_equal(o, g) for o, g in zip(out, getattr(compiled, method)(*many)))


def test_compiled_evaluate_takes_the_derivatives_names(arms, compiled):
    """fast.evaluate names them as eom.evaluate does: a group, or one of its matrices."""
    eom = arms["odd"]
    theta, dtheta, ddtheta = np.random.default_rng(5).uniform(-1, 1, (3, 4, eom.n))
    both = compiled.inverse_dynamics_derivatives(theta, dtheta, ddtheta)
    group = compiled.evaluate("inverse_dynamics_derivatives", theta=theta, dtheta=dtheta, ddtheta=ddtheta)
    assert all(np.array_equal(a, b) for a, b in zip(group, both))
    one = compiled.evaluate("tau_wrt_dtheta", theta=theta, dtheta=dtheta, ddtheta=ddtheta)
    assert np.array_equal(one, both[1])
    assert_close(one, eom.evaluate("tau_wrt_dtheta", theta=theta, dtheta=dtheta, ddtheta=ddtheta), "evaluate", 1e-12)
    out = np.empty((4, eom.n, eom.n))
    assert compiled.evaluate("ddtheta_wrt_tau", theta=theta, dtheta=dtheta, tau=ddtheta, out=out) is out
    assert np.array_equal(out, compiled.forward_dynamics_derivatives(theta, dtheta, ddtheta)[2])
    with pytest.raises(sd.SerialdynError, match="^name: 'tau_wrt_tau' is not compiled; expected one of .*'tau_wrt_theta'"):
        compiled.evaluate("tau_wrt_tau", theta=theta, dtheta=dtheta, ddtheta=ddtheta)


def test_compiled_validation(arms, compiled):
    n = arms["odd"].n
    zero = np.zeros(n)
    with pytest.raises(sd.SerialdynError, match="out: "):
        compiled.inverse_dynamics_derivatives(zero, zero, zero, out=np.empty((n, n)))
    with pytest.raises(sd.SerialdynError, match="out: "):
        compiled.inverse_dynamics_derivatives(zero, zero, zero, out=(np.empty((n, n)), np.empty((n, n + 1))))
    with pytest.raises(sd.SerialdynError, match="tau: "):
        compiled.forward_dynamics_derivatives(zero, zero, [np.nan] * n)
    one, other = np.full((n, n), 7.0), np.full((n, n), 7.0)
    with pytest.raises(sd.SerialdynError, match=r"out: out\[0\] and out\[1\] share memory"):
        compiled.inverse_dynamics_derivatives(zero, zero, zero, out=(one, one))
    with pytest.raises(sd.SerialdynError, match=r"out: out\[0\] and out\[2\] share memory"):
        compiled.forward_dynamics_derivatives(zero, zero, zero, out=(one, other, one))
    with pytest.raises(sd.SerialdynError, match="out: "):   # checked before any is written
        compiled.inverse_dynamics_derivatives(zero, zero, zero, out=(one, np.empty((n, n + 1))))
    assert np.all(one == 7.0) and np.all(other == 7.0)
    buffer = np.zeros(n * n * n)   # n states of theta, inside the first output
    with pytest.raises(sd.SerialdynError, match="out: shares memory"):
        compiled.inverse_dynamics_derivatives(buffer[:n * n].reshape(n, n), zero, zero,
                                              out=(buffer.reshape(n, n, n), np.empty((n, n, n))))


def test_the_minimum_effort_example_solves_with_both_jacobians():
    """examples/min_effort_panda.py: IPOPT through casadi.Opti with serialdyn's derivatives as
    the dynamics' Jacobian reaches the optimum that finite differences reach."""
    import importlib.util

    path = Path(__file__).parent.parent / "examples" / "min_effort_panda.py"
    spec = importlib.util.spec_from_file_location("min_effort_panda", path)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    results = example.main(["--intervals", "8"])
    exact, approximate = results["serialdyn"], results["finite differences"]
    assert exact["status"] == approximate["status"] == "Solve_Succeeded"
    assert abs(exact["cost"] - approximate["cost"]) <= 1e-6 * exact["cost"]
    assert np.allclose(exact["theta"][:, -1], example.GOAL, atol=1e-6)


def test_the_lqr_example_in_c_computes_numpy_s_gain_and_regulates(arms, tmp_path):
    """examples/panda_lqr/lqr.c on the generated derivatives: its first Riccati gain equals
    the same recursion in numpy on CasADi's derivatives, and the closed loop settles."""
    import subprocess

    eom = arms["panda"]
    _, source = sd.generate_c(eom, tmp_path, "panda", functions=["gravity", "forward_dynamics", FORWARD])
    example = Path(__file__).parent.parent / "examples" / "panda_lqr" / "lqr.c"
    program = compile_c([example, source], tmp_path / "lqr", [f"-I{tmp_path}", f"-I{example.parent.parent}", "-O1"])
    result = subprocess.run([str(program)], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    gain = np.array(result.stdout.split(), dtype=float).reshape(7, 14)

    n, dt = 7, 0.01
    theta0 = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
    wrt_theta, wrt_dtheta, wrt_tau = eom.forward_dynamics_derivatives(
        theta0, np.zeros(n), eom.evaluate("gravity", theta=theta0))
    A = np.eye(2 * n) + dt * np.block([[np.zeros((n, n)), np.eye(n)], [wrt_theta, wrt_dtheta]])
    B = dt * np.vstack([np.zeros((n, n)), wrt_tau])
    Q, P = np.diag([100.0] * n + [1.0] * n), np.diag([100.0] * n + [1.0] * n)
    for _ in range(100):
        K = np.linalg.solve(0.01 * np.eye(n) + B.T @ P @ B, B.T @ P @ A)
        P = Q + A.T @ P @ (A - B @ K)
    assert np.max(np.abs(gain - K)) <= 1e-9 * np.max(np.abs(K))


def test_the_ctypes_and_casadi_paths_agree_with_the_caller(arms, compiled):
    """Without Python's headers (ctypes) or a compiler (CasADi), the same numbers."""
    from serialdyn.evaluation.compiled import Compiled

    eom = arms["odd"]
    rng = np.random.default_rng(8)
    theta, dtheta, tau = (rng.uniform(-1, 1, (3, eom.n)) for _ in range(3))
    expected = compiled.forward_dynamics_derivatives(theta, dtheta, tau)
    for backend, functions in (("ctypes", compiled._functions), ("casadi", {})):
        other = Compiled(eom, compiled.path, functions, backend)
        assert_close(other.forward_dynamics_derivatives(theta, dtheta, tau), expected, backend, 1e-12)
        assert_close(other.inverse_dynamics_derivatives(theta[0], dtheta[0], tau[0]),
                     compiled.inverse_dynamics_derivatives(theta[0], dtheta[0], tau[0]), backend, 1e-12)
        out = tuple(np.empty((3, eom.n, eom.n)) for _ in range(3))
        assert other.forward_dynamics_derivatives(theta, dtheta, tau, out=out) is out
        assert_close(out, expected, f"{backend}, out=", 1e-12)
