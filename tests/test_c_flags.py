"""Value-changing compiler flags do not change the generated C's numbers.

-ffast-math, -Ofast and -fassociative-math once folded the range reduction of sd_sincos
away (a planar 2R arm's gravity came out [1, -0.5] for [0.96, -0.47]); x87 arithmetic
(-mfpmath=387, -mno-sse2, 32-bit x86) left it with excess precision, so that it did not
round (a 2R arm's tau came out 7.5e-3 for -7.98). Each flag, under GCC and clang when
installed, builds the generated C of a small arm together with a harness of sd_sin and
sd_cos, checked against libm angle by angle and against CasADi term by term (the derivatives
too), one state at a time and in batches two states at a time (c/lanes.py; on x87 without
lanes).
"""

import ctypes
import os
import shutil
import subprocess

import numpy as np
import pytest
from test_c_trig import HARNESS, angles

import serialdyn as sd
from serialdyn.c import lanes
from serialdyn.c.statements import TRIG_SOURCE
from serialdyn.c.codegen import DERIVATIVES, FUNCTIONS
from serialdyn.evaluation.cache import LIBRARY, _compile_then_link
from serialdyn.mechanics.terms import TERMS, inputs

FLAGS = ["-O2 -ffast-math", "-Ofast", "-O2 -fassociative-math -fno-signed-zeros -fno-trapping-math",
         "-O2 -funsafe-math-optimizations -ffp-contract=fast"]
COMPILERS = ["gcc", "clang"]
# GCC's x87 code, where doubles carry excess precision (FLT_EVAL_METHOD 2). -std=c99 implies
# -fexcess-precision=standard, which rounds at every assignment and hid the fault: these ask
# for GCC's default outside strict ISO modes (what eom.compile gets), which rounds only when
# a value leaves a register.
X87_FLAGS = ["-O2 -mfpmath=387 -fexcess-precision=fast", "-O2 -mfpmath=387 -fexcess-precision=fast -ffast-math"]
BUILDS = [(compiler, flags) for flags in FLAGS for compiler in COMPILERS] + [("gcc", f) for f in X87_FLAGS]


@pytest.fixture(scope="module")
def sources(tmp_path_factory):
    directory = tmp_path_factory.mktemp("flags")
    eom = sd.derive(sd.planar(lengths=[1.0, 0.8], masses=[1.0, 2.0], inertias=[0.1, 0.2], gravity=9.81,
                              viscous=[0.1, 0.2]))
    saved, lanes.LANES_FROM = lanes.LANES_FROM, 0     # the batches two states at a time, under every flag
    try:
        sd.generate_c(eom, directory, "arm", batch=True)
    finally:
        lanes.LANES_FROM = saved
    (directory / "trig.c").write_text(HARNESS % TRIG_SOURCE)
    return directory, eom


def build(sources, compiler, flags):
    skip_unless_accepted(compiler, flags.split(), sources[0])
    directory, eom = sources
    # A name of its own: dlopen returns the library already loaded from a path.
    output = directory / f"{compiler}{flags.replace(' ', '').replace('=', '')}.so"
    return ctypes.CDLL(str(compiled(directory, [compiler], ["-std=c99", "-Wall", "-Wextra", "-pedantic", "-Werror",
                                                              *flags.split(), "-fPIC"], ["arm.c", "trig.c"], output))), eom


def skip_unless_accepted(compiler, flags, directory):
    """Skips where the compiler is absent or rejects a flag (-mfpmath=387 off x86)."""
    if shutil.which(compiler) is None:
        pytest.skip(f"{compiler} is not installed")
    (directory / "empty.c").write_text("typedef int empty;\n")
    result = subprocess.run([compiler, *flags, "-c", "empty.c", "-o", "empty.o"], cwd=directory, capture_output=True,
                            text=True)
    if result.returncode != 0:
        pytest.skip(f"{compiler} rejects {' '.join(flags)}: {result.stderr.strip()[:200]}")


def compiled(directory, compiler, flags, sources, output):
    """Compiled with ``flags``, linked without them, as eom.compile builds: a library linked
    with -ffast-math would set flush-to-zero in this whole test process (crtfastmath.o)."""
    for step in _compile_then_link(compiler, flags, sources, ["-lm"]):
        subprocess.run(step, cwd=directory, check=True)
    os.replace(directory / LIBRARY, output)
    return output


def pointer(a):
    return a.ctypes.data_as(ctypes.c_void_p)


@pytest.mark.parametrize(("compiler", "flags"), BUILDS)
def test_sines_cosines_and_every_function_stay_right(sources, compiler, flags):
    library, eom = build(sources, compiler, flags)
    x = angles()
    s, c = np.empty_like(x), np.empty_like(x)
    library.trig(ctypes.c_int(x.size), pointer(x), pointer(s), pointer(c))
    assert np.abs(s - np.sin(x)).max() <= 2 * np.spacing(1.0)
    assert np.abs(c - np.cos(x)).max() <= 2 * np.spacing(1.0)
    rng = np.random.default_rng(0)
    for _ in range(20):
        given = dict(zip(("theta", "dtheta", "ddtheta", "tau"), rng.uniform(-4, 4, (4, eom.n))))
        for suffix, (term, _, _) in FUNCTIONS.items():
            expected = np.atleast_1d(eom.evaluate(term, **{k: given[k] for k in TERMS[term]}))
            out = np.zeros(expected.size)
            status = getattr(library, f"arm_{suffix}")(*(pointer(given[k]) for k in TERMS[term]), None, pointer(out))
            assert status == 0
            got = out.reshape(expected.shape, order="F")
            assert np.abs(got - expected).max() <= 1e-12 * max(1.0, np.abs(expected).max()), (suffix, got, expected)
        derivatives_stay_right(library, eom, given)
    states = {k: rng.uniform(-4, 4, (3, eom.n)) for k in ("theta", "dtheta", "ddtheta", "tau")}
    for suffix, (term, _, _) in FUNCTIONS.items():
        singles = [np.atleast_1d(eom.evaluate(term, **{k: states[k][j] for k in TERMS[term]})).reshape(-1, order="F")
                   for j in range(3)]
        out = np.zeros(3 * singles[0].size)
        assert getattr(library, f"arm_{suffix}_batch")(3, *(pointer(states[k]) for k in TERMS[term]), None,
                                                       pointer(out)) == 0
        assert np.abs(out - np.concatenate(singles)).max() <= 1e-12 * max(1.0, np.abs(out).max()), (suffix, "batch")


def derivatives_stay_right(library, eom, given):
    """The derivative functions (codegen.DERIVATIVES) against eom's at one state: on x87
    the forward ones' products and the rest of their own work run as scalar code."""
    for suffix, (group, _) in DERIVATIVES.items():
        names = inputs(group)
        expected = getattr(eom, suffix)(*(given[k] for k in names))
        outs = [np.zeros(eom.n * eom.n) for _ in expected]
        assert getattr(library, f"arm_{suffix}")(*(pointer(given[k]) for k in names), None, *map(pointer, outs)) == 0
        for out, matrix in zip(outs, expected):
            got = out.reshape(matrix.shape, order="F")
            assert np.abs(got - matrix).max() <= 1e-12 * max(1.0, np.abs(matrix).max()), (suffix, got, matrix)


def test_elsewhere_a_barrier_through_memory_keeps_the_reduction(tmp_path):
    """The branch for other architectures (an asm through memory), tried here on x86-64."""
    source = TRIG_SOURCE.replace("defined(__x86_64__)", "0").replace("defined(__aarch64__)", "0")
    assert source != TRIG_SOURCE
    (tmp_path / "trig.c").write_text(HARNESS % source)
    library = ctypes.CDLL(str(compiled(tmp_path, ["gcc"], ["-O2", "-ffast-math", "-fPIC"], ["trig.c"],
                                       tmp_path / "memory.so")))
    x = angles()
    s, c = np.empty_like(x), np.empty_like(x)
    library.trig(ctypes.c_int(x.size), pointer(x), pointer(s), pointer(c))
    assert max(np.abs(s - np.sin(x)).max(), np.abs(c - np.cos(x)).max()) <= 2 * np.spacing(1.0)


def test_a_compiler_without_gnu_asm_refuses_fast_math(tmp_path):
    (tmp_path / "trig.c").write_text(HARNESS % TRIG_SOURCE.replace("defined(__GNUC__) &&", "0 &&"))
    result = subprocess.run(["gcc", "-O2", "-ffast-math", "-c", "trig.c"], cwd=tmp_path, capture_output=True, text=True)
    assert result.returncode != 0 and "serialdyn: -ffast-math would remove the range reduction" in result.stderr
    subprocess.run(["gcc", "-O2", "-c", "trig.c"], cwd=tmp_path, check=True)


def test_compiling_with_fast_math_leaves_this_process_s_subnormals_alone(tmp_path):
    """eom.compile(flags=["-ffast-math"]) loads its library into Python: linked with the flag,
    GCC's crtfastmath.o would set flush-to-zero for the whole process."""
    eom = sd.derive(sd.planar(lengths=[1.0, 0.8], masses=[1.0, 2.0], inertias=[0.1, 0.2], gravity=9.81))
    fast = eom.compile(cache=tmp_path, flags=["-O2", "-ffast-math"])
    np.testing.assert_allclose(fast.gravity([0.3, -0.2]), eom.evaluate("gravity", theta=[0.3, -0.2]), rtol=1e-12)
    tiny = 5e-324
    assert tiny * 1.0 > 0.0 and np.float64(tiny) * np.float64(1.0) > 0.0


def test_x87_inverse_dynamics_through_eom_compile(tmp_path):
    """eom.compile(flags=["-O2", "-mfpmath=387"]) builds in GCC's default mode, where the
    2R arm's tau at theta = (2, 3) came out [7.5e-03, -8.1e-05] for [-7.98, 2.23]."""
    skip_unless_accepted("gcc", ["-mfpmath=387"], tmp_path)
    eom = sd.derive(sd.planar(lengths=[1.0, 0.8], masses=[1.0, 2.0], inertias=[0.1, 0.2], gravity=9.81))
    x87 = eom.compile(cache=tmp_path, compiler="gcc", flags=["-O2", "-mfpmath=387"])
    rng = np.random.default_rng(1)
    for theta, dtheta, ddtheta in [([2.0, 3.0], [0.0, 0.0], [0.0, 0.0]), *rng.uniform(-4, 4, (20, 3, 2))]:
        expected = eom.evaluate("tau", theta=theta, dtheta=dtheta, ddtheta=ddtheta)
        got = x87.inverse_dynamics(theta, dtheta, ddtheta)
        assert np.abs(got - expected).max() <= 1e-12 * max(1.0, np.abs(expected).max()), (theta, got, expected)
