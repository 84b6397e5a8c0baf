"""Chains, equations of motion and compiled objects pickle: to a file, and to other processes."""

import dataclasses
import multiprocessing
import pickle
import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import serialdyn as sd
from pin_oracle import EXAMPLE_ROBOTS

EXAMPLES = Path(__file__).parent.parent / "examples"
PANDA = EXAMPLE_ROBOTS / "panda_description/urdf/panda.urdf"


def chains():
    return {"planar3r": sd.planar(3), "stanford": sd.load(EXAMPLES / "stanford.toml"),
            "panda": sd.from_urdf(PANDA, tip="panda_hand"),
            "friction": sd.planar(lengths=[1, "a2"], masses=[2, "m2"], viscous=[0.1, "b2"], coulomb=[0.2, 0.3])}


def values(model, seed=0, count=4):
    """I, τ and θ̈ of an EquationsOfMotion or a compiled object at a few random states."""
    rng = np.random.default_rng(seed)
    params = rng.uniform(0.5, 2.0, len(model.param_names)) if model.param_names else None
    theta, dtheta, ddtheta = rng.uniform(-1, 1, (3, count, model.n))
    tau = model.inverse_dynamics(theta, dtheta, ddtheta, params=params)
    return model.mass_matrix(theta, params=params), tau, model.forward_dynamics(theta, dtheta, tau, params=params)


def leaves(value):
    """Every field of a chain, its joints and bodies, SX as (sparsity, text) so that they compare."""
    if isinstance(value, ca.SX):
        return (value.sparsity().get_triplet(), value.shape, str(value))
    if dataclasses.is_dataclass(value):
        return {f.name: leaves(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, (tuple, list)):
        return [leaves(v) for v in value]
    return value


@pytest.mark.parametrize("name", ["planar3r", "stanford", "panda", "friction"])
def test_a_chain_comes_back_field_for_field_and_its_symbols_stay_one(name):
    chain = chains()[name]
    back = pickle.loads(pickle.dumps(chain))
    assert type(back) is sd.Chain and leaves(back) == leaves(chain)
    # m1 in a body's mass and m1 in params must be one symbol, or derive's functions have free variables.
    for original, copy in zip(values(sd.derive(chain)), values(sd.derive(back))):
        np.testing.assert_array_equal(original, copy)


def test_equations_of_motion_come_back_with_their_terms_evaluated_or_not():
    eom = sd.derive(sd.planar(3))
    fresh = pickle.loads(pickle.dumps(eom))
    expected = values(eom)      # evaluates, so eom now holds casadi.Functions and mapped Functions
    used = pickle.loads(pickle.dumps(eom))
    for copy in (fresh, used):
        assert type(copy) is sd.EquationsOfMotion and copy.param_names == eom.param_names
        for a, b in zip(expected, values(copy)):
            np.testing.assert_array_equal(a, b)
        assert copy.latex("I[1,2]") == eom.latex("I[1,2]")


@pytest.fixture(scope="module")
def compiled(tmp_path_factory):
    """The one C compilation of this module: the Panda, in a private cache."""
    return sd.derive(sd.from_urdf(PANDA, tip="panda_hand")).compile(cache=tmp_path_factory.mktemp("cache"))


def test_a_compiled_object_comes_back_on_the_same_library(compiled):
    back = pickle.loads(pickle.dumps(compiled))
    assert type(back) is type(compiled) and back.path == compiled.path and back.backend == compiled.backend
    for a, b in zip(values(compiled), values(back)):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)


def test_a_compiled_object_whose_library_is_gone_compiles_again(compiled, monkeypatch, tmp_path):
    from serialdyn.evaluation import compiled as module

    data = pickle.dumps(compiled)
    calls = []
    monkeypatch.setattr(module, "valid_entry", lambda entry, key: False)
    monkeypatch.setattr(module, "compile_eom", lambda eom, **options: calls.append((eom.n, options)) or "again")
    assert pickle.loads(data) == "again"
    options = {"native": None, "flags": ("-O2",), "formulation": "recursive"}
    assert calls == [(7, {"cache": compiled.path.parent.parent, "frames": [], "base": None, **options})]
    moved = tmp_path / "elsewhere"      # as on another machine, where that cache directory is not
    compiled.path.parent.parent.rename(moved)
    try:
        assert pickle.loads(data) == "again" and calls[-1] == (7, {"cache": None, "frames": [], "base": None, **options})
    finally:
        moved.rename(compiled.path.parent.parent)


def test_native_code_on_another_cpu_compiles_again(compiled, monkeypatch):
    """The library is intact in a shared cache, but -march=native code may not run here."""
    from serialdyn.evaluation import compiled as module

    assert "-march=native" in compiled.flags
    data = pickle.dumps(compiled)
    monkeypatch.setattr(module, "host_cpu", lambda: "model name: another CPU")
    monkeypatch.setattr(module, "compile_eom", lambda eom, **options: options)
    assert pickle.loads(data)["native"] is None
    monkeypatch.undo()
    assert pickle.loads(data).path == compiled.path


def test_without_a_compiler_the_casadi_backed_object_pickles(monkeypatch):
    from serialdyn.evaluation import cache, compiled as module

    monkeypatch.setattr(module, "compiler_command", lambda compiler=None: None)
    monkeypatch.setattr(cache, "_WARNED", set())
    with pytest.warns(RuntimeWarning, match="no C compiler"):
        slow = sd.derive(sd.planar(2)).compile()
    back = pickle.loads(pickle.dumps(slow))
    assert back.backend == slow.backend == "casadi"
    for a, b in zip(values(slow), values(back)):
        np.testing.assert_array_equal(a, b)


def test_regressors_base_parameters_and_a_compiled_object_with_them_pickle(monkeypatch):
    """Their Y are SX of the equations' symbols: the other side builds them again (the base
    parameters by the same seeded decision, also those of base_at)."""
    from serialdyn.evaluation import cache, compiled as module

    eom = sd.derive(sd.planar(lengths=[1.0, 0.8], masses=[3.0, 2.0], inertias=[0.3, 0.2]))
    reg = sd.regressor(eom, friction=True)
    planar = sd.regressor(sd.derive(sd.planar(3)))
    lengths = {"a1": 0.5, "a2": 0.4, "a3": 0.3, "g": 9.81}
    theta, dtheta, ddtheta = np.random.default_rng(8).uniform(-1, 1, (3, 4, 2))
    for base in (reg.base, planar.base_at(lengths), planar.base_symbolic.at(lengths)):
        back = pickle.loads(pickle.dumps(base))
        assert back.names == base.names and np.array_equal(back.K, base.K) and back.indices == base.indices
        n = base.regressor.eom.n
        states = [np.random.default_rng(9).uniform(-1, 1, (4, n)) for _ in range(3)]
        np.testing.assert_array_equal(back.evaluate(*states), base.evaluate(*states))
    back = pickle.loads(pickle.dumps(reg))
    np.testing.assert_array_equal(back.evaluate(theta, dtheta, ddtheta), reg.evaluate(theta, dtheta, ddtheta))
    monkeypatch.setattr(module, "compiler_command", lambda compiler=None: None)
    monkeypatch.setattr(cache, "_WARNED", set())
    with pytest.warns(RuntimeWarning, match="no C compiler"):
        slow = eom.compile(frames=["tool"], base=reg.base)
    back = pickle.loads(pickle.dumps(slow))
    np.testing.assert_array_equal(back.base_regressor(theta, dtheta, ddtheta), slow.base_regressor(theta, dtheta, ddtheta))
    np.testing.assert_array_equal(back.frame_pose("tool", theta), slow.frame_pose("tool", theta))


def in_a_worker(model, seed):
    """What a multiprocessing worker does with a model it was sent: evaluate it."""
    return values(model if not isinstance(model, sd.Chain) else sd.derive(model), seed)


def test_models_go_to_spawned_processes(compiled):
    eom = sd.derive(sd.planar(3))
    jobs = [(eom.chain, 1), (eom, 2), (compiled, 3)]
    with multiprocessing.get_context("spawn").Pool(1) as pool:
        results = pool.starmap(in_a_worker, jobs)
    for (model, seed), result in zip(jobs, results):
        for a, b in zip(in_a_worker(model, seed), result):
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)


def test_a_model_saved_to_a_file_loads_in_a_later_process(tmp_path):
    eom = sd.derive(sd.load(EXAMPLES / "stanford.toml"))
    with open(tmp_path / "stanford.pickle", "wb") as file:
        pickle.dump(eom, file)
    script = ("import pickle, numpy as np\n"
              "eom = pickle.load(open('stanford.pickle', 'rb'))\n"
              "np.save('I.npy', eom.mass_matrix([0.1, 0.2, 0.3, 0.4, 0.5, 0.6]))\n")
    result = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    np.testing.assert_array_equal(np.load(tmp_path / "I.npy"), eom.mass_matrix([0.1, 0.2, 0.3, 0.4, 0.5, 0.6]))
