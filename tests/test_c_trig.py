"""The generated code's branch-free sine and cosine against libm, angle by angle."""

import ctypes
import math
import subprocess

import numpy as np
import pytest

from serialdyn.c.statements import TRIG_SOURCE

HARNESS = """#include <math.h>
#include <stdint.h>
%s
void trig(int count, const double *x, double *s, double *c)
{
    int k;
    for (k = 0; k < count; ++k) {
        s[k] = sd_sin(x[k]);
        c[k] = sd_cos(x[k]);
    }
}

void trig2(int count, const double *x, double *s, double *c)
{
    int k;
    for (k = 0; k + 1 < count; k += 2) sd_sincos2(x[k], x[k + 1], s + k, c + k, s + k + 1, c + k + 1);
}
"""


@pytest.fixture(scope="module")
def trig(tmp_path_factory):
    folder = tmp_path_factory.mktemp("trig")
    (folder / "trig.c").write_text(HARNESS % TRIG_SOURCE)
    subprocess.run(["cc", "-std=c99", "-O2", "-Wall", "-Wextra", "-pedantic", "-Werror", "-fPIC", "-shared",
                    "-o", "trig.so", "trig.c", "-lm"], cwd=folder, check=True)
    library = ctypes.CDLL(str(folder / "trig.so"))

    def evaluate(x, function="trig"):
        x = np.ascontiguousarray(x, dtype=float)
        s, c = np.empty_like(x), np.empty_like(x)
        library[function](ctypes.c_int(x.size), *(a.ctypes.data_as(ctypes.c_void_p) for a in (x, s, c)))
        return s, c

    return evaluate


def angles():
    rng = np.random.default_rng(0)
    quadrants = np.arange(-4000, 4001) * (math.pi / 4)
    near = np.concatenate([np.nextafter(quadrants, np.inf), np.nextafter(quadrants, -np.inf)])
    return np.concatenate([rng.uniform(-4, 4, 100000), rng.uniform(-1e6, 1e6, 20000), quadrants, near,
                           [0.0, -0.0, 5e-324, 1e-300, 1e-8, 999999.9, -999999.9, 1e6, 3e7, -1e300]])


def test_close_to_libm(trig):
    """Within 2 ulp of libm where the value is not tiny; everywhere within 2 ulp of 1, which
    is all a sum of link lengths times sines can resolve (near the zeros of sin at large
    multiples of pi the reduction is exact to about 1e-28, not to the ulp of 1e-16)."""
    x = angles()
    s, c = trig(x)
    for ours, theirs in ((s, np.sin(x)), (c, np.cos(x))):
        error = np.abs(ours - theirs)
        assert error.max() <= 2 * np.spacing(1.0)
        large = np.abs(theirs) >= 1e-3
        assert np.max(error[large] / np.spacing(np.abs(theirs[large]))) <= 2


def test_nan_and_infinity_fall_back_to_libm(trig):
    assert trig([-0.0])[1][0] == 1.0
    s, c = trig([np.nan, np.inf, -np.inf])
    assert np.all(np.isnan(s)) and np.all(np.isnan(c))


def test_two_at_a_time_is_one_at_a_time_bit_for_bit(trig):
    """sd_sincos2 (the generated code's pairs of joints, one vector of two angles where the
    compiler has one) gives sd_sincos's values, also beside NaN, infinities and |x| >= 1e6."""
    x = angles()
    x = np.concatenate([x, [np.nan, 0.5, 1.25, np.inf, -np.inf, -2.0, 3e7, 0.1]])
    x = x[: x.size // 2 * 2]
    for one, two in zip(trig(x), trig(x, "trig2")):
        np.testing.assert_array_equal(one.view(np.uint64), two.view(np.uint64))


def test_avx512_fp16_is_no_excess_precision(tmp_path):
    """GCC gives FLT_EVAL_METHOD 16 where the machine has AVX512-FP16 (-march=native on it),
    which widens no double: the kernel stays in registers and pairs its joints (SD_EXCESS 0,
    SD_LANES 2), where taking it for x87 had put every reduction through memory."""
    source = tmp_path / "fp16.c"
    source.write_text("#include <math.h>\n#include <stdint.h>\n" + TRIG_SOURCE
                      + "#if FLT_EVAL_METHOD != 16 || SD_EXCESS || SD_LANES != 2\n#error not paired\n#endif\n")
    accepted = subprocess.run(["gcc", "-mavx512fp16", "-E", "-x", "c", "/dev/null"], capture_output=True)
    if accepted.returncode != 0:
        pytest.skip("gcc without -mavx512fp16")
    # GCC's default dialect, as -march=native is used; ISO C (-std=c99) says 0 there
    subprocess.run(["gcc", "-O2", "-mavx512fp16", "-Wall", "-Wextra", "-Werror", "-fsyntax-only", str(source)],
                   check=True)
