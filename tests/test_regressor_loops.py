"""NAME_regressor and NAME_base_regressor as C loops (codegen's ``loops``, the default from
LOOPS_FROM joints on) against the CasADi evaluation of sd.regressor: a random 16-joint chain,
a short one with prismatic joints, friction and armature, and the symbolic planar 3R whose
base parameters fix its geometry or, exact (reg.base_symbolic), take it from params. One
strict compilation for the module.
"""

import ctypes

import numpy as np
import pytest
from cbuild import compile_c
from random_chains import random_chain
from test_newton_euler import chain_for

import serialdyn as sd
from serialdyn.c.codegen import LOOPS_FROM

GEOMETRY = {"a1": 0.5, "a2": 0.4, "a3": 0.3, "g": 9.81}


def cases():
    """name -> (eom, base, params, generate_c's loops)."""
    long = sd.derive(random_chain(LOOPS_FROM, np.random.default_rng(16), friction=True, armature=True))
    short = sd.derive(chain_for(2))
    planar = sd.derive(sd.planar(3))
    params = dict(GEOMETRY, m1=2.0, m2=1.5, m3=1.0, I1=0.1, I2=0.05, I3=0.02)
    values = np.array([params[k] for k in planar.param_names])
    exact = sd.regressor(planar).base_symbolic          # Y_B of the geometry in params
    return {"long": (long, sd.regressor(long, friction=True).base, None, None),
            "short": (short, sd.regressor(short, friction=True, armature=True).base, None, True),
            "planar": (planar, sd.regressor(planar).base_at(GEOMETRY), values, True),
            "exact": (planar, exact, values, True), "exact_straight": (planar, exact, values, False)}


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    directory = tmp_path_factory.mktemp("regressor-loops")
    table = cases()
    sources = [sd.generate_c(eom, directory, name, functions=["regressor", "base_regressor"], loops=loops,
                             base=base, batch=True)[1] for name, (eom, base, _, loops) in table.items()]
    return table, ctypes.CDLL(str(compile_c(sources, directory / "loops.so", ["-O1", "-fPIC", "-shared"]))), directory


def call(library, function, n, width, states, params):
    """NAME_<function> at each state, (N·n, width)."""
    pointer = ctypes.POINTER(ctypes.c_double)
    rows = []
    for state in zip(*states):
        out = np.zeros(n * width)
        args = [np.ascontiguousarray(x).ctypes.data_as(pointer) for x in state]
        given = None if params is None else params.ctypes.data_as(pointer)
        assert getattr(library, function)(*args, given, out.ctypes.data_as(pointer)) == 0
        rows.append(out.reshape(width, n).T)       # column-major
    return np.vstack(rows)


def relative(ours, theirs):
    return np.abs(ours - theirs).max() / np.abs(theirs).max()


@pytest.mark.parametrize("name", ["long", "short", "planar", "exact", "exact_straight"])
def test_looped_regressors_are_y_and_y_b(built, name):
    table, library, directory = built
    eom, base, params, loops = table[name]
    assert ("body columns in loops" in (directory / f"{name}.c").read_text()) == (loops is not False)
    if isinstance(base, sd.SymbolicBaseParameters):
        base = base.at(dict(zip(eom.param_names, params)))
    rng = np.random.default_rng(3)
    states = tuple(rng.uniform(-s, s, (3, eom.n)) for s in (np.pi, 2.0, 3.0))
    reg = sd.regressor(eom, friction=True, armature=True)
    Y = call(library, f"{name}_regressor", eom.n, reg.p, states, params)
    assert relative(Y, reg.evaluate(*states, params=params)) < 1e-12
    tau = eom.inverse_dynamics(*states, params=params).reshape(-1)
    assert relative(Y @ reg.parameter_values(params), tau) < 1e-12
    Y_B = call(library, f"{name}_base_regressor", eom.n, base.b, states, params)
    assert relative(Y_B, base.evaluate(*states)) < 1e-12
    if name == "exact":
        assert "#define exact_BASE_ZZ1R 2   /* ZZ1R = ZZ1 + a1^2 M2 + a1^2 M3 */" in (directory / "exact.h").read_text()


def test_the_batch_form_stacks_the_states(built):
    """NAME_regressor_batch over N states (C-order (N, n) inputs) equals N single calls."""
    table, library, _ = built
    eom, _, _, _ = table["long"]
    rng = np.random.default_rng(4)
    states = tuple(np.ascontiguousarray(rng.uniform(-1, 1, (3, eom.n))) for _ in range(3))
    width, pointer = 13 * eom.n, ctypes.POINTER(ctypes.c_double)
    out = np.zeros(3 * eom.n * width)
    assert library.long_regressor_batch(ctypes.c_int(3), *(x.ctypes.data_as(pointer) for x in states), None,
                                        out.ctypes.data_as(pointer)) == 0
    stacked = np.vstack([block.reshape(width, eom.n).T for block in out.reshape(3, -1)])
    assert np.array_equal(stacked, call(library, "long_regressor", eom.n, width, states, None))


def test_the_regressor_is_emitted_by_default_at_any_length(tmp_path):
    eom = sd.derive(random_chain(LOOPS_FROM, np.random.default_rng(1)))
    header = open(sd.generate_c(eom, tmp_path, "arm")[0]).read()
    assert f"#define arm_NREG {13 * LOOPS_FROM}" in header and "int arm_regressor(" in header
