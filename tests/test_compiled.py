"""eom.compile(): compiled C agrees with CasADi, the cache is reused, validated and safe to
share, bad arguments give SerialdynError, and without a compiler CasADi answers instead.

Each model is compiled once per session, into one temporary cache. The cache tests count
compilations with a compiler wrapper that logs each command line, across processes.
"""

import json
import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

import serialdyn as sd
from serialdyn.evaluation import cache as library_cache
from serialdyn.evaluation import caller
from serialdyn.c.codegen import FUNCTIONS
from serialdyn.mechanics.terms import TERMS
from pin_oracle import EXAMPLE_ROBOTS
from random_chains import random_chain

PANDA = EXAMPLE_ROBOTS / "panda_description/urdf/panda.urdf"
TESTS = Path(__file__).parent


@pytest.fixture(scope="session")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("serialdyn-cache")


def _model(chain, cache):
    eom = sd.derive(chain)
    return eom, eom.compile(cache=cache)


@pytest.fixture(scope="session")
def planar3(cache):
    """Fully symbolic: every function takes params."""
    return _model(sd.planar(3), cache)


@pytest.fixture(scope="session")
def random4(cache):
    """3-D, prismatic joints, viscous and Coulomb friction, rotor inertia."""
    return _model(random_chain(4, np.random.default_rng(4), prismatic=0.5, friction=True, armature=True), cache)


@pytest.fixture(scope="session")
def panda(cache):
    """The URDF's joint damping included."""
    return _model(sd.from_urdf(PANDA, tip="panda_hand"), cache)


@pytest.fixture(scope="session")
def pendulum(cache):
    """n = 1: vectors stay (1,) and matrices (1, 1), as in CasADi's evaluation."""
    return _model(sd.planar(lengths=[1.0], masses=[1.0], inertias=[0.1], viscous=[0.2]), cache)


@pytest.fixture(params=["planar3", "random4", "panda", "pendulum"])
def model(request):
    return request.getfixturevalue(request.param)


def parameters(eom, rng):
    return rng.uniform(0.5, 2.0, len(eom.param_names)) if eom.param_names else None


def inputs(eom, suffix, rng, count=None):
    shape = (eom.n,) if count is None else (count, eom.n)
    return {x: rng.uniform(-2, 2, shape) for x in TERMS[FUNCTIONS[suffix][0]]}


def assert_close(got, expected):
    expected = np.asarray(expected, dtype=float)
    assert np.shape(got) == expected.shape
    assert np.max(np.abs(got - expected), initial=0) <= 1e-12 * max(1.0, np.max(np.abs(expected)))


# Agreement with CasADi

@pytest.mark.parametrize("suffix", list(FUNCTIONS))
def test_single_states_agree_with_casadi(model, suffix):
    eom, fast = model
    rng = np.random.default_rng(1)
    assert fast.backend == "c"
    for _ in range(3):
        given, params = inputs(eom, suffix, rng), parameters(eom, rng)
        term = FUNCTIONS[suffix][0]
        value = getattr(fast, suffix)(*given.values(), params=params)
        assert_close(value, eom.evaluate(term, **given, params=params))
        assert_close(fast.evaluate(term, **given, params=params), value)
    if suffix in ("kinetic_energy", "potential_energy"):
        assert isinstance(value, float)


@pytest.mark.parametrize("suffix", list(FUNCTIONS))
def test_batches_agree_with_casadi_map(model, suffix):
    eom, fast = model
    rng = np.random.default_rng(2)
    given, params = inputs(eom, suffix, rng, count=40), parameters(eom, rng)
    batch = getattr(fast, suffix)(*given.values(), params=params)
    assert_close(batch, eom.evaluate(FUNCTIONS[suffix][0], **given, params=params))
    assert batch.flags.c_contiguous
    singles = [getattr(fast, suffix)(*(x[k] for x in given.values()), params=params) for k in (0, 17, 39)]
    assert_close(batch[[0, 17, 39]], np.array(singles))


def test_coriolis_matrix_is_not_transposed(random4):
    """C θ̇ = h - ½γ: holds only for C the right way round (C is not symmetric)."""
    eom, fast = random4
    rng = np.random.default_rng(3)
    theta, dtheta = rng.uniform(-2, 2, (2, 30, eom.n))
    C = fast.coriolis_matrix(theta, dtheta)
    assert np.abs(C - C.transpose(0, 2, 1)).max() > 1e-3
    assert_close(np.einsum("kij,kj->ki", C, dtheta), fast.coriolis(theta, dtheta))
    assert_close(fast.h(theta, dtheta) - fast.gamma(theta, dtheta) / 2, fast.coriolis(theta, dtheta))


def test_params_as_dict_and_shared_single_states(planar3):
    eom, fast = planar3
    rng = np.random.default_rng(5)
    params = parameters(eom, rng)
    theta, dtheta, ddtheta = rng.uniform(-2, 2, (3, 10, 3))
    by_name = dict(zip(eom.param_names, params))
    np.testing.assert_array_equal(fast.inverse_dynamics(theta, dtheta, ddtheta, by_name),
                                  fast.inverse_dynamics(theta, dtheta, ddtheta, params))
    shared = fast.inverse_dynamics(theta[0], dtheta, ddtheta[0].tolist(), params)
    np.testing.assert_array_equal(shared, fast.inverse_dynamics(np.repeat(theta[:1], 10, 0), dtheta,
                                                                np.repeat(ddtheta[:1], 10, 0), params))
    assert_close(shared, eom.inverse_dynamics(theta[0], dtheta, ddtheta[0], params))


def test_converted_inputs_give_the_same_numbers(random4):
    """Lists, integers, float32, Fortran order and strided views take the validating path."""
    eom, fast = random4
    rng = np.random.default_rng(6)
    theta, dtheta = rng.uniform(-2, 2, (2, 8, eom.n))
    expected = fast.mass_matrix(theta)
    wide = np.zeros((8, 2 * eom.n))
    wide[:, ::2] = theta
    for variant in (theta.tolist(), np.asfortranarray(theta), wide[:, ::2], theta.astype(">f8")):
        np.testing.assert_array_equal(fast.mass_matrix(variant), expected)
    np.testing.assert_array_equal(fast.mass_matrix(np.round(theta).astype(int)), fast.mass_matrix(np.round(theta)))
    assert_close(fast.gravity(theta.astype(np.float32)), fast.gravity(theta.astype(np.float32).astype(float)))


def test_out_is_filled_and_returned(random4):
    eom, fast = random4
    rng = np.random.default_rng(7)
    theta, dtheta, ddtheta = rng.uniform(-2, 2, (3, 6, eom.n))
    for suffix, args, shape in (("inverse_dynamics", (theta, dtheta, ddtheta), (6, eom.n)),
                                ("coriolis_matrix", (theta, dtheta), (6, eom.n, eom.n)),
                                ("kinetic_energy", (theta, dtheta), (6,)),
                                ("mass_matrix", (theta[0],), (eom.n, eom.n)),
                                ("potential_energy", (theta[0],), ())):
        out = np.full(shape, np.nan)
        assert getattr(fast, suffix)(*args, out=out) is out
        np.testing.assert_array_equal(out, getattr(fast, suffix)(*args))
        # The validating path fills out too.
        out[...] = np.nan
        assert getattr(fast, suffix)(*(a.tolist() for a in args), out=out) is out
        np.testing.assert_array_equal(out, getattr(fast, suffix)(*args))


def test_forward_dynamics_inverts_inverse_dynamics(panda):
    eom, fast = panda
    rng = np.random.default_rng(8)
    theta, dtheta, ddtheta = rng.uniform(-2, 2, (3, 100, eom.n))
    tau = fast.inverse_dynamics(theta, dtheta, ddtheta)
    assert np.abs(fast.forward_dynamics(theta, dtheta, tau) - ddtheta).max() < 1e-9


def test_threads_evaluate_batches_at_once(panda):
    """The GIL is released while a batch runs: threads share one Compiled."""
    from concurrent.futures import ThreadPoolExecutor

    eom, fast = panda
    rng = np.random.default_rng(11)
    batches = [rng.uniform(-2, 2, (3, 2000, eom.n)) for _ in range(8)]
    with ThreadPoolExecutor(4) as pool:
        results = list(pool.map(lambda x: fast.inverse_dynamics(*x), batches))
    for x, tau in zip(batches, results):
        np.testing.assert_array_equal(tau, fast.inverse_dynamics(*x))


# Bad arguments

def test_wrong_shapes_and_dtypes_give_serialdyn_errors(planar3):
    eom, fast = planar3
    params = np.ones(len(eom.param_names))
    q = np.zeros(3)
    bad = [((np.zeros(4), q, q), "theta"), ((np.zeros((5, 4)), q, q), "theta"), ((np.zeros((2, 2, 3)), q, q), "theta"),
           ((np.zeros((0, 3)), q, q), "theta"), ((q, ["a", "b", "c"], q), "dtheta"), ((q, q, [0, np.nan, 0]), "ddtheta"),
           ((q, q, {"x": 1}), "ddtheta"), ((np.zeros((5, 3)), np.zeros((4, 3)), q), "^dtheta: 4 states"),
           ((q, q, None), "ddtheta")]
    for args, field in bad:
        with pytest.raises(sd.SerialdynError, match=field) as error:
            fast.inverse_dynamics(*args, params=params)
        with pytest.raises(sd.SerialdynError) as expected:     # eom's: the same message
            eom.inverse_dynamics(*args, params=params)
        assert str(error.value) == str(expected.value)
    for params_, field in ((None, "params"), (np.ones(3), "params"), ({"a1": 1}, "params"), ([np.inf] * 10, "params")):
        with pytest.raises(sd.SerialdynError, match=field):
            fast.inverse_dynamics(q, q, q, params=params_)


def test_params_for_a_chain_without_symbols(random4):
    eom, fast = random4
    q = np.zeros(eom.n)
    with pytest.raises(sd.SerialdynError, match="no symbolic parameters"):
        fast.gravity(q, params=[1.0])
    np.testing.assert_array_equal(fast.gravity(q, params=[]), fast.gravity(q))


def test_bad_out_gives_serialdyn_errors(random4):
    eom, fast = random4
    theta = np.zeros((4, eom.n))
    for out in (np.zeros((4, eom.n + 1)), np.zeros((4, eom.n), dtype=np.float32), np.zeros((eom.n, 4)).T,
                np.zeros(4 * eom.n)[::1].reshape(4, eom.n)[::-1], [0.0] * 4 * eom.n, theta):
        with pytest.raises(sd.SerialdynError, match="out"):
            fast.gravity(theta, out=out)
    frozen = np.zeros((4, eom.n))
    frozen.flags.writeable = False
    with pytest.raises(sd.SerialdynError, match="out"):
        fast.gravity(theta, out=frozen)


def test_singular_inertia_in_forward_dynamics(planar3):
    eom, fast = planar3
    params = dict(zip(eom.param_names, np.ones(10)))
    params.update(m1=-5.0, m2=-5.0, m3=-5.0, I1=-1.0, I2=-1.0, I3=-1.0)
    with pytest.raises(sd.SerialdynError, match="positive definite"):
        fast.forward_dynamics(np.zeros(3), np.zeros(3), np.zeros(3), params)


def test_unknown_term(planar3):
    with pytest.raises(sd.SerialdynError, match="name"):
        planar3[1].evaluate("Idot", theta=np.zeros(3), dtheta=np.zeros(3))
    for name in (["tau"], {"tau": 1}):     # unhashable: no TypeError from a dict lookup
        with pytest.raises(sd.SerialdynError, match=r"name: .* is not compiled"):
            planar3[1].evaluate(name, theta=np.zeros(3), dtheta=np.zeros(3), ddtheta=np.zeros(3))


def test_bad_options(tmp_path, monkeypatch):
    eom = sd.derive(sd.planar(lengths=[1.0], masses=[1.0], inertias=[0.1]))
    for options, field in [(dict(compiler="/nonexistent/cc"), "compiler"), (dict(compiler='gcc "'), "compiler"),
                           (dict(compiler=["gcc"]), "compiler"), (dict(compiler="/bin/true"), "compiler"),
                           (dict(compiler="false"), "compiler"), (dict(flags=["-fno-such-flag"]), "compiler"),
                           (dict(flags="-O2"), "flags"), (dict(flags=[2]), "flags"),
                           (dict(cache=123), "cache"), (dict(cache=""), "cache"), (dict(cache=b"x"), "cache")]:
        with pytest.raises(sd.SerialdynError, match=f"^{field}: "):
            eom.compile(**{"cache": tmp_path / "cache", **options})
    monkeypatch.setenv("CC", 'gcc "')
    with pytest.raises(sd.SerialdynError, match=r"^\$CC: "):
        eom.compile(cache=tmp_path / "cache")
    assert not [p for p in (tmp_path / "cache").iterdir() if p.name.startswith(".")]


def test_native_by_default_unless_the_flags_choose_a_cpu_or_the_compiler_refuses_it(tmp_path):
    eom = sd.derive(sd.planar(lengths=[1.0], masses=[1.0], inertias=[0.1]))
    cache = tmp_path / "cache"
    assert eom.compile(cache=cache).flags == ("-O2", "-march=native")
    assert eom.compile(cache=cache, native=False).flags == ("-O2",)
    assert eom.compile(cache=cache, flags=["-O1", "-march=x86-64"]).flags == ("-O1", "-march=x86-64")
    with pytest.raises(sd.SerialdynError, match="^native: 'yes' is not a flag; expected True, False or None"):
        eom.compile(cache=cache, native="yes")
    refusing = tmp_path / "cc"
    refusing.write_text("#!/bin/sh\ncase \"$*\" in *-march=native*) echo 'unknown -march' >&2; exit 1;; esac\n"
                        f"exec '{library_cache.compiler_command()[0]}' \"$@\"\n")
    refusing.chmod(0o755)
    fast = eom.compile(cache=cache, compiler=str(refusing))
    assert fast.flags == ("-O2",) and fast.backend == "c"
    assert_close(fast.mass_matrix([0.3]), eom.mass_matrix([0.3]))
    with pytest.raises(sd.SerialdynError, match="(?s)^compiler: .*unknown -march"):
        eom.compile(cache=cache, compiler=str(refusing), native=True)


def test_options_are_named_in_help():
    text = sd.EquationsOfMotion.compile.__doc__
    assert all(f"{option}:" in text for option in ("cache", "native", "flags", "compiler", "formulation"))


def test_a_read_only_cache_serves_its_libraries_and_refuses_to_build(pendulum, cache, monkeypatch):
    """Read-only for the test's user, and for root (whom permissions do not stop) as os.access says."""
    eom, fast = pendulum
    access = os.access
    monkeypatch.setattr(library_cache.os, "access", lambda path, mode: Path(path) != cache and access(path, mode))
    before = sorted(p.name for p in cache.iterdir())
    cache.chmod(0o555)
    try:
        again = eom.compile(cache=cache)
        assert again.path == fast.path and again.backend == "c"
        other = sd.derive(sd.planar(lengths=[1.0], masses=[3.0], inertias=[0.1]))
        with pytest.raises(sd.SerialdynError, match="^cache: .* not writable"):
            other.compile(cache=cache)
    finally:
        cache.chmod(0o755)
    assert sorted(p.name for p in cache.iterdir()) == before


# Forward dynamics where I is not positive definite

@pytest.fixture(scope="session")
def massless_tip(cache):
    """A 2R arm whose tip body has no mass: I is singular, the forward dynamics undefined."""
    rows = [dict(a=1.0, alpha=0.0, d=0.0, theta=0.0)] * 2
    return _model(sd.dh(rows, bodies=[sd.Body(mass=1.0, inertia=[0.1] * 3 + [0] * 3), sd.Body(mass=0.0)]), cache)


def test_singular_forward_dynamics_is_one_error_on_every_path(massless_tip):
    """CasADi (forward_dynamics, evaluate), the compiled C (one state, a batch, out given)
    and the ctypes path raise the same error; out is left as it was for a single state."""
    eom, fast = massless_tip
    q, batch = np.zeros(2), np.zeros((3, 2))
    assert_close(fast.mass_matrix(q), [[0.1 + 1.0 * 1.0 ** 2, 0.0], [0.0, 0.0]])   # I_zz + m a1^2, and a massless tip
    calls = [lambda: eom.forward_dynamics(q, q, q), lambda: eom.evaluate("forward_dynamics", theta=q, dtheta=q, tau=q),
             lambda: fast.forward_dynamics(q, q, q), lambda: fast.forward_dynamics(batch, batch, batch),
             lambda: fast.forward_dynamics(q.tolist(), q, q), lambda: eom.forward_dynamics(batch, batch, batch)]
    messages = set()
    for call in calls:
        with pytest.raises(sd.SerialdynError, match="^forward_dynamics: I\\(theta\\) is not positive definite") as error:
            call()
        messages.add(str(error.value).split(" at ")[0])
    assert len(messages) == 1
    out = np.full(2, 7.0)
    with pytest.raises(sd.SerialdynError, match="positive definite"):
        fast.forward_dynamics(q, q, q, out=out)
    np.testing.assert_array_equal(out, [7.0, 7.0])


# Other ways of calling the same C

def test_ctypes_path_gives_the_same_numbers(random4, cache, monkeypatch):
    """Without Python's headers the C is called through ctypes: same code, same bits."""
    eom, fast = random4
    monkeypatch.setattr(library_cache, "_WARNED", set())
    monkeypatch.setattr(caller.sysconfig, "get_paths", lambda: {"include": "/nonexistent"})
    with pytest.warns(RuntimeWarning, match="Python.h"):
        slow = eom.compile(cache=cache)
    assert slow.backend == "ctypes"
    rng = np.random.default_rng(9)
    for suffix in FUNCTIONS:
        for count in (None, 5):
            given = inputs(eom, suffix, rng, count)
            np.testing.assert_array_equal(getattr(slow, suffix)(*given.values()), getattr(fast, suffix)(*given.values()))
    out = np.zeros((5, eom.n, eom.n))
    theta, dtheta = rng.uniform(-1, 1, (2, 5, eom.n))
    assert slow.coriolis_matrix(theta, dtheta, out=out) is out
    np.testing.assert_array_equal(out, fast.coriolis_matrix(theta, dtheta))


def test_without_a_compiler_casadi_answers_and_warns_once(planar3, monkeypatch):
    eom, fast = planar3
    monkeypatch.setattr(library_cache, "_WARNED", set())
    monkeypatch.setenv("CC", "/nonexistent/cc")
    with pytest.warns(RuntimeWarning, match="no C compiler") as record:
        fallback = eom.compile()
        again = eom.compile()
    assert len(record) == 1
    assert fallback.backend == again.backend == "casadi"
    rng = np.random.default_rng(10)
    params = parameters(eom, rng)
    for suffix in FUNCTIONS:
        for count in (None, 7):
            given = inputs(eom, suffix, rng, count)
            assert_close(getattr(fallback, suffix)(*given.values(), params=params),
                         getattr(fast, suffix)(*given.values(), params=params))
    out = np.zeros((7, 3))
    theta, dtheta, ddtheta = rng.uniform(-1, 1, (3, 7, 3))
    assert fallback.inverse_dynamics(theta, dtheta, ddtheta, params, out=out) is out
    assert_close(fallback.regressor(theta, dtheta, ddtheta, params), fast.regressor(theta, dtheta, ddtheta, params))
    assert_close(out, fast.inverse_dynamics(theta, dtheta, ddtheta, params))
    with pytest.raises(sd.SerialdynError, match="theta"):
        fallback.mass_matrix(np.zeros(2), params)
    with pytest.raises(sd.SerialdynError, match="positive definite"):
        fallback.forward_dynamics(np.zeros(3), np.zeros(3), np.zeros(3), -np.ones(10))
    with pytest.raises(sd.SerialdynError, match="positive definite"):
        fallback.forward_dynamics(np.zeros((4, 3)), np.zeros(3), np.zeros(3), -np.ones(10))


# The cache

def test_cache_directory_and_its_environment(tmp_path, monkeypatch):
    monkeypatch.delenv("SERIALDYN_CACHE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert library_cache.cache_directory() == tmp_path / "xdg" / "serialdyn"
    monkeypatch.setenv("SERIALDYN_CACHE", str(tmp_path / "env"))
    assert library_cache.cache_directory() == tmp_path / "env"
    assert library_cache.cache_directory(tmp_path / "arg") == tmp_path / "arg"
    (tmp_path / "file").write_text("")
    with pytest.raises(sd.SerialdynError, match="cache"):
        library_cache.cache_directory(tmp_path / "file" / "below")
    with pytest.raises(sd.SerialdynError, match=r"cache: .* cannot be created \(embedded null byte\)"):
        library_cache.cache_directory(f"{tmp_path}/a\0b")


def test_cache_key_ignores_the_date_and_nothing_else():
    command = library_cache.compiler_command()
    source = "/*\n * generated by serialdyn on 2026-01-01\n */\nint f(void) { return 1; }\n"
    key = library_cache.cache_key(command, ["-O2"], {"a.c": source})
    assert library_cache.cache_key(command, ["-O2"], {"a.c": source.replace("01-01", "12-31")}) == key
    assert library_cache.cache_key(command, ["-O3"], {"a.c": source}) != key
    assert library_cache.cache_key(command, ["-O2"], {"a.c": source.replace("1;", "2;")}) != key
    assert library_cache.cache_key(command, ["-O2", "-march=native"], {"a.c": source}) != key


@pytest.fixture(scope="session")
def counting_compiler(tmp_path_factory):
    """A compiler that appends each command line to its log, then runs cc."""
    directory = tmp_path_factory.mktemp("counting-cc")
    log, script = directory / "log", directory / "cc"
    script.write_text(f"#!/bin/sh\necho \"$@\" >> '{log}'\nexec '{library_cache.compiler_command()[0]}' \"$@\"\n")
    script.chmod(0o755)
    log.write_text("")
    return script, log


def builds(log, source):
    return sum(source in line for line in log.read_text().splitlines())


CHILD = textwrap.dedent("""
    import sys, time, json
    from pathlib import Path
    import numpy as np, serialdyn as sd
    cache, compiler, barrier, count = sys.argv[1:5]
    eom = sd.derive(sd.planar(lengths=[1.0, 0.7], masses=[2.0, 1.0], inertias=[0.2, 0.1]))
    Path(barrier, sys.argv[5]).touch()
    while len(list(Path(barrier).iterdir())) < int(count):
        time.sleep(0.002)
    fast = eom.compile(cache=cache, compiler=compiler)
    print(json.dumps([fast.backend, str(fast.path), fast.mass_matrix([0.3, -0.2]).tolist()]))
""")


def run_children(cache, compiler, count, tmp_path):
    """``count`` processes compile the 2R arm at once (released together from a barrier)."""
    barrier = tmp_path / f"barrier-{time.monotonic_ns()}"
    barrier.mkdir()
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(TESTS.parent / "src"), os.environ.get("PYTHONPATH", "")]))
    children = [subprocess.Popen([sys.executable, "-c", CHILD, str(cache), str(compiler), str(barrier), str(count), str(k)],
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
                for k in range(count)]
    results = [child.communicate(timeout=120) for child in children]
    assert all(child.returncode == 0 for child in children), [err for _, err in results]
    return [json.loads(out) for out, _ in results]


@pytest.fixture(scope="session")
def two_at_once(tmp_path_factory, counting_compiler):
    """Two processes compile the same model into an empty cache at the same moment."""
    cache = tmp_path_factory.mktemp("shared-cache")
    return cache, run_children(cache, counting_compiler[0], 2, tmp_path_factory.mktemp("barriers"))


def test_two_processes_compiling_at_once_share_one_valid_entry(two_at_once, counting_compiler):
    cache, results = two_at_once
    _, log = counting_compiler
    assert builds(log, "model.c") == 2, "both processes should have compiled (the race this test is about)"
    assert results[0] == results[1] and results[0][0] == "c"
    eom = sd.derive(sd.planar(lengths=[1.0, 0.7], masses=[2.0, 1.0], inertias=[0.2, 0.1]))
    assert_close(results[0][2], eom.mass_matrix([0.3, -0.2]))
    entries = [p for p in cache.iterdir()]
    assert all(not p.name.startswith(".") for p in entries), entries     # no build or stale leftovers
    assert len(entries) == 2 and all(library_cache.valid_entry(p, p.name) for p in entries)   # model, caller


def test_a_second_process_compiles_nothing(two_at_once, counting_compiler, tmp_path):
    cache, first = two_at_once
    _, log = counting_compiler
    before, library = log.read_text(), Path(first[0][1])
    mtime = library.stat().st_mtime_ns
    assert run_children(cache, counting_compiler[0], 1, tmp_path) == first[:1]
    assert log.read_text() == before
    assert library.stat().st_mtime_ns == mtime


def test_stale_or_corrupt_entries_are_rebuilt_never_loaded(tmp_path, counting_compiler):
    compiler, log = counting_compiler
    command = library_cache.compiler_command(str(compiler))
    flags = ["-O2", "-fPIC", "-shared"]
    sources = {"unit.c": "int unit_value(void) { return 7; }\n"}
    path = library_cache.cached_library(tmp_path, command, flags, sources)
    entry, good = path.parent, path.read_bytes()
    meta = json.loads((entry / "meta.json").read_text())
    assert builds(log, "unit.c") == 1
    assert library_cache.cached_library(tmp_path, command, flags, sources) == path
    assert builds(log, "unit.c") == 1
    other = library_cache.cached_library(tmp_path, command, flags, {"other.c": "int unit_value(void) { return -1; }\n"})

    def damage(library=None, sidecar=None):
        for name, content in (("library.so", library), ("meta.json", sidecar)):
            if content is not None:     # a new file renamed over the old, as a mapped library needs
                (entry / "new").write_bytes(content)
                os.replace(entry / "new", entry / name)

    damages = [dict(library=good[: len(good) // 2]),                                     # truncated
               dict(library=good[:100] + bytes([good[100] ^ 1]) + good[101:]),           # one bit flipped
               dict(library=other.read_bytes()),                                         # another library
               dict(sidecar=json.dumps(dict(meta, key="0" * 64)).encode()),              # another entry's sidecar
               dict(sidecar=b"{not json")]
    for k, change in enumerate(damages):
        damage(**change)
        assert not library_cache.valid_entry(entry, entry.name)
        assert library_cache.cached_library(tmp_path, command, flags, sources) == path
        assert builds(log, "unit.c") == 2 + k, change
        assert path.read_bytes() == good and library_cache.valid_entry(entry, entry.name)
    (entry / "meta.json").unlink()
    library_cache.cached_library(tmp_path, command, flags, sources)
    assert path.read_bytes() == good and library_cache.valid_entry(entry, entry.name)
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []
