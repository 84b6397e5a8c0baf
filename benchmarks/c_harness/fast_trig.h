/* fast_trig.h -- a prototype for the generator, used by c_vs_pinocchio.py --trig branchless:
 * the sine and cosine of a joint angle without libm's branches, which random angles
 * mispredict (libm's sincos costs 20-35 ns on this machine). Cody-Waite reduction by pi/2 in
 * three parts (k * part exact for |x| < 1e6; libm beyond), fdlibm's kernels __kernel_sin and
 * __kernel_cos on [-pi/4, pi/4], the quadrant applied with bit masks. Within 2 ulp of glibc's
 * sin and cos (max |difference| 1.1e-16 for |x| <= 1e4). The rewritten NAME.c calls
 * sd_sin(theta[k]) and sd_cos(theta[k]); inlined, GCC computes the reduction once per angle. */
#include <stdint.h>

typedef union { double d; uint64_t u; } sd_bits;

#if defined(__GNUC__)
__attribute__((always_inline))
#endif
static inline void sd_sincos(double x, double *s, double *c)
{
    const double shifter = 6755399441055744.0;   /* 1.5 * 2^52: adding it rounds to an integer */
    sd_bits t, sn, cs, out;
    double k, r, z, ps, pc, hz, w;
    uint64_t odd;
    if (!(fabs(x) < 1e6)) {
        *s = sin(x);
        *c = cos(x);
        return;
    }
    t.d = x * 0.63661977236758134308 + shifter;   /* the low bits of t hold k mod 4 */
    k = t.d - shifter;
    r = ((x - k * 1.57079632673412561417e+00) - k * 6.07710050630396597660e-11) - k * 2.02226624871116645580e-21;
    z = r * r;
    ps = -1.66666666666666324348e-01 + z * (8.33333333332248946124e-03 + z * (-1.98412698298579493134e-04
         + z * (2.75573137070700676789e-06 + z * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10))));
    sn.d = r + r * z * ps;
    pc = z * (4.16666666666666019037e-02 + z * (-1.38888888888741095749e-03 + z * (2.48015872894767294178e-05
         + z * (-2.75573143513906633035e-07 + z * (2.08757232129817482790e-09 + z * -1.13596475577881948265e-11)))));
    hz = 0.5 * z;
    w = 1.0 - hz;
    cs.d = w + (((1.0 - w) - hz) + z * pc);
    odd = -(t.u & 1u);                             /* all ones in quadrants 1 and 3: swap */
    out.u = ((sn.u & ~odd) | (cs.u & odd)) ^ ((t.u & 2u) << 62);
    *s = out.d;
    out.u = ((cs.u & ~odd) | (sn.u & odd)) ^ (((t.u + 1u) & 2u) << 62);
    *c = out.d;
}

static inline double sd_sin(double x) { double s, c; sd_sincos(x, &s, &c); return s; }
static inline double sd_cos(double x) { double s, c; sd_sincos(x, &s, &c); return c; }
