"""Two states at once (c/lanes.py): every _batch function gives what its single-state function
gives, bit for bit, for any number of states, with lanes and with -DSD_NO_PAIRS; a state
whose I is not positive definite stops a batch where it stops without lanes."""

import ctypes
import re

import numpy as np
import pytest
from cbuild import compile_c
from random_chains import random_chain

import serialdyn as sd
from serialdyn.c import codegen, lanes

N = 5   # two pairs and one state alone


@pytest.fixture(scope="module")
def libraries(tmp_path_factory):
    """{(chain, lanes on): (ctypes library, header text, n)}, every function paired (LANES_FROM 0),
    the random chain's derivatives (4169 operations) straight-line, not tangent sweeps (whose
    batches are tests/test_derivatives.py's)."""
    directory = tmp_path_factory.mktemp("lanes")
    chains = {"random": sd.derive(random_chain(4, np.random.default_rng(3), friction=True)),
              "symbolic": sd.derive(sd.planar(3))}
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(lanes, "LANES_FROM", 0)
        patch.setattr(codegen, "SWEEPS_FROM", codegen.STATES_PAIRED_UP_TO)
        patch.setattr(codegen, "FORWARD_PAIRED_UP_TO", codegen.FORWARD_PAIRED_UP_TO_AVX)
        paths = {key: sd.generate_c(eom, directory / key, "arm", batch=True, frames=["tool"])
                 for key, eom in chains.items()}
    built = {}
    for key, (header, source) in paths.items():
        for on in (True, False):
            library = compile_c([source], directory / f"{key}{on}.so",
                                ["-O2", "-fPIC", "-shared"] + ([] if on else ["-DSD_NO_PAIRS"]))
            built[key, on] = ctypes.CDLL(str(library)), open(header).read(), chains[key]
    return built


def batched(header):
    """(single function, its array inputs) of each NAME_f_batch(count, inputs..., params, out)."""
    for match in re.finditer(r"int (arm_\w+)_batch\(int count, ([^;]*)\);", header):
        names = [a.strip().split("*")[-1] for a in match[2].split(",")]
        yield match[1], names[:-2]


def singles(dll, function, arrays, params, size=4096):
    """The single-state function on each state, and how many values it writes (NaN beyond)."""
    outputs = []
    for k in range(len(arrays[0])):
        out = np.full(size, np.nan)
        assert getattr(dll, function)(*(ctypes.c_void_p(a[k].ctypes.data) for a in arrays), params,
                                      ctypes.c_void_p(out.ctypes.data)) == 0
        outputs.append(out)
    written = max(int(np.nonzero(~np.isnan(out))[0].max()) for out in outputs) + 1
    return np.array([out[:written] for out in outputs]), written


def inputs(rng, eom, names, count):
    return [rng.uniform(-2, 2, (count, eom.n)) for _ in names]


def parameters(eom):
    values = np.linspace(0.5, 1.5, len(eom.param_names))
    return (values, ctypes.c_void_p(values.ctypes.data)) if eom.param_names else (None, None)


@pytest.mark.parametrize("key", ["random", "symbolic"])
@pytest.mark.parametrize("on", [True, False])
def test_every_batch_equals_its_single_state_function_bit_for_bit(libraries, key, on):
    dll, header, eom = libraries[key, on]
    _, params = parameters(eom)
    rng = np.random.default_rng(7)
    checked = 0
    for function, names in batched(header):
        arrays = inputs(rng, eom, names, N)
        for count in (1, 2, 3, N):
            expected, size = singles(dll, function, [a[:count] for a in arrays], params)
            out = np.full(count * size + 3, np.nan)
            assert getattr(dll, f"{function}_batch")(count, *(ctypes.c_void_p(a.ctypes.data) for a in arrays), params,
                                                     ctypes.c_void_p(out.ctypes.data)) == 0
            assert np.array_equal(out[:count * size].reshape(count, size), expected), (function, count)
            assert np.isnan(out[count * size:]).all(), (function, count)
        checked += 1
    assert checked >= 15


@pytest.mark.parametrize("on", [True, False])
def test_the_derivatives_planes_equal_the_stacked_singles(libraries, on):
    dll, _, eom = libraries["random", on]
    rng = np.random.default_rng(8)
    n = eom.n
    for suffix, count in (("inverse_dynamics_derivatives", 2), ("forward_dynamics_derivatives", 3)):
        arrays = inputs(rng, eom, range(3), N)
        expected, size = singles(dll, f"arm_{suffix}_stacked", arrays, None)
        assert size == count * n * n
        out = np.empty((count, N, n, n))
        planes = (ctypes.c_void_p * count)(*(plane.ctypes.data for plane in out))
        assert getattr(dll, f"arm_{suffix}_planes_batch")(N, *(ctypes.c_void_p(a.ctypes.data) for a in arrays), None,
                                                          planes) == 0
        columns = expected.reshape(N, count, n, n)      # each matrix column-major: [state, j, column, row]
        assert np.array_equal(out, columns.transpose(1, 0, 3, 2))


def test_at_the_default_threshold_long_code_is_paired_and_short_code_is_not(libraries, tmp_path):
    """The random chain's derivatives, tangent sweeps for one state, pair states on their
    straight-line code (under STATES_PAIRED_UP_TO operations) with or without AVX."""
    long, short = (open(sd.generate_c(libraries[key, True][2], tmp_path / key, "arm", batch=True)[1]).read()
                   for key in ("random", "symbolic"))
    assert "static int arm_tau_sweeps_or_straight_lanes(" in long and "!defined(SD_NO_PAIRS)" in long
    before = long[:long.index("static int arm_tau_sweeps_or_straight_lanes(")]
    assert before[before.rindex("#if"):].startswith("#if SD_PAIRS\n")     # not only with AVX
    assert "_lanes(" not in short     # the planar 3R: every function under LANES_FROM operations


def test_forward_pairs_with_avx_only_leave_nothing_unused_without(tmp_path):
    """Where the forward derivatives' pair of states fits the instruction cache only with AVX
    (FORWARD_PAIRED_UP_TO below its operations) and they are the unit's only derivatives, the
    pair of ∂τ/∂x they call is emitted only with AVX too: the C compiles cleanly (-Werror)
    with and without AVX, pairing the forward derivatives' states only with it."""
    eom = sd.derive(sd.planar(2))
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(lanes, "LANES_FROM", 0)
        patch.setattr(codegen, "FORWARD_PAIRED_UP_TO", 0)
        _, source = sd.generate_c(eom, tmp_path, "arm", batch=True, functions=["forward_dynamics_derivatives"])
    text = open(source).read()
    for name in ("arm_forward_dynamics_derivatives_stacked_lanes(", "arm_tau_derivatives_lanes("):
        before = text[:text.index(f"static int {name}")]
        assert before[before.rindex("#if"):].startswith("#if SD_PAIRS && defined(__AVX__)\n"), name
    for flags in (["-O2"], ["-O2", "-mavx"]):
        compile_c([source], tmp_path / "arm.o", flags + ["-c"], link=False)


@pytest.mark.parametrize("at", [0, 1, 2])
@pytest.mark.parametrize("on", [True, False])
def test_a_state_that_is_not_positive_definite_stops_the_batch_where_it_would_alone(tmp_path, at, on):
    """A NaN angle leaves no positive pivot in I's factor: the forward derivatives' batch
    returns 1 at that state having written exactly the states before it, whether the state
    is first or second of a pair, with lanes or without."""
    eom = sd.derive(sd.planar(2))
    saved, lanes.LANES_FROM = lanes.LANES_FROM, 0
    try:
        _, source = sd.generate_c(eom, tmp_path, "arm", batch=True, functions=["forward_dynamics_derivatives"])
    finally:
        lanes.LANES_FROM = saved
    assert "static int arm_forward_dynamics_derivatives_stacked_lanes(" in open(source).read()
    dll = ctypes.CDLL(str(compile_c([source], tmp_path / "arm.so", ["-O2", "-fPIC", "-shared"]
                                    + ([] if on else ["-DSD_NO_PAIRS"]))))
    arrays = inputs(np.random.default_rng(at), eom, range(3), 4)
    _, params = parameters(eom)
    expected, size = singles(dll, "arm_forward_dynamics_derivatives_stacked", arrays, params)
    arrays[0][at, 1] = np.nan
    out = np.full(4 * size, 7.0)
    status = dll.arm_forward_dynamics_derivatives_stacked_batch(
        4, *(ctypes.c_void_p(a.ctypes.data) for a in arrays), params, ctypes.c_void_p(out.ctypes.data))
    assert status == 1
    assert np.array_equal(out[:at * size].reshape(at, size), expected[:at])
    assert (out[at * size:] == 7.0).all()
