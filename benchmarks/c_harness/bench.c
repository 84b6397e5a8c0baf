/* bench.c -- times one robot's generated C the way pinocchio_cpp/pin_bench.cpp times
 * Pinocchio: thread CPU time around batches of precomputed states, the functions
 * interleaved inside each repetition, every result feeding a volatile sum.
 *
 * Built by c_vs_pinocchio.py, per robot NAME, with the flags under test:
 *   cc FLAGS -c NAME.c
 *   cc FLAGS -DROBOT=NAME -include NAME.h bench.c NAME.o -lm
 * The generated code is its own translation unit (no LTO), as in a controller that links
 * NAME.o: every state costs one call.
 *
 * Usage:
 *   bench check STATES        every function's output at each state, one value a line
 *   bench bench STATES REPS   JSON {function: {"median_ns", "min_ns", "samples_ns"}}
 * STATES: raw doubles, per state theta, dtheta, ddtheta, tau (NDOF values each).
 */
#define HARNESS_NAME "bench"
#define HARNESS_FUNCTIONS \
    "inverse_dynamics", "mass_matrix", "gravity", "coriolis_gravity", "bias", \
    "forward_dynamics", "coriolis_matrix", "joint_trig"
#include "harness.h"

#include <math.h>

/* The n sine-cosine pairs alone, as every generated function computes them first: the
 * floor under any function of theta. */
__attribute__((noinline)) static void joint_trig(const double *q, double *out)
{
    int k;
    for (k = 0; k < N; ++k) {
        const double angle = q[k];   /* read once, so that GCC fuses the two into sincos */
        out[2 * k] = cos(angle);
        out[2 * k + 1] = sin(angle);
    }
}

static double run_batch(int which, const struct states *s)
{
    double out[N * N], g[N], sink = 0.0;
    int i, k;
    switch (which) {
    case 0:
        for (i = 0; i < s->count; ++i) {
            F(inverse_dynamics)(theta(s, i), dtheta(s, i), ddtheta(s, i), NULL, out);
            sink += out[0];
        }
        break;
    case 1:
        for (i = 0; i < s->count; ++i) {
            F(mass_matrix)(theta(s, i), NULL, out);
            sink += out[(N - 1) * N];
        }
        break;
    case 2:
        for (i = 0; i < s->count; ++i) {
            F(gravity)(theta(s, i), NULL, out);
            sink += out[0];
        }
        break;
    case 3: /* nonLinearEffects = C dtheta + g: two calls and the sum */
        for (i = 0; i < s->count; ++i) {
            F(coriolis)(theta(s, i), dtheta(s, i), NULL, out);
            F(gravity)(theta(s, i), NULL, g);
            for (k = 0; k < N; ++k) out[k] += g[k];
            sink += out[0];
        }
        break;
    case 4: /* the same in one call, NAME_bias (no friction here) */
        for (i = 0; i < s->count; ++i) {
            F(bias)(theta(s, i), dtheta(s, i), NULL, out);
            sink += out[0];
        }
        break;
    case 5:
        for (i = 0; i < s->count; ++i) {
            F(forward_dynamics)(theta(s, i), dtheta(s, i), tau(s, i), NULL, out);
            sink += out[0];
        }
        break;
    case 6:
        for (i = 0; i < s->count; ++i) {
            F(coriolis_matrix)(theta(s, i), dtheta(s, i), NULL, out);
            sink += out[(N - 1) * N];
        }
        break;
    case 7:
        for (i = 0; i < s->count; ++i) {
            joint_trig(theta(s, i), out);
            sink += out[0];
        }
        break;
    }
    return sink;
}

/* Per state: tau, I (column-major), g, c + g, ddtheta, C (column-major). */
static int check(const struct states *s)
{
    double out[N * N], g[N];
    int i, k;
    for (i = 0; i < s->count; ++i) {
        F(inverse_dynamics)(theta(s, i), dtheta(s, i), ddtheta(s, i), NULL, out);
        print_values(out, N);
        F(mass_matrix)(theta(s, i), NULL, out);
        print_values(out, N * N);
        F(gravity)(theta(s, i), NULL, g);
        print_values(g, N);
        F(coriolis)(theta(s, i), dtheta(s, i), NULL, out);
        for (k = 0; k < N; ++k) out[k] += g[k];
        print_values(out, N);
        F(bias)(theta(s, i), dtheta(s, i), NULL, out);
        print_values(out, N);
        if (F(forward_dynamics)(theta(s, i), dtheta(s, i), tau(s, i), NULL, out) != 0) return 1;
        print_values(out, N);
        F(coriolis_matrix)(theta(s, i), dtheta(s, i), NULL, out);
        print_values(out, N * N);
    }
    return 0;
}

