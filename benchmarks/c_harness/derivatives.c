/* derivatives.c -- times one robot's generated derivatives of the dynamics the way
 * pinocchio_cpp/pin_bench.cpp times computeRNEADerivatives and computeABADerivatives (see
 * bench.c, whose conventions it follows: thread CPU time around batches of precomputed
 * states, every result feeding a volatile sum); each state's matrices are written over the
 * last state's, as Pinocchio writes its data.
 *
 * Built by derivatives.py, per robot NAME, with the flags under test:
 *   cc FLAGS -c NAME.c
 *   cc FLAGS -DROBOT=NAME -include NAME.h derivatives.c NAME.o -lm
 *
 * Usage:
 *   derivatives check STATES        per state: dtau/dtheta, dtau/ddtheta, then ddtheta'' by
 *                                   theta, dtheta and tau, each column-major, a value a line
 *   derivatives bench STATES REPS   JSON {function: {"median_ns", "min_ns", "samples_ns"}}
 * STATES: raw doubles, per state theta, dtheta, ddtheta, tau (NDOF values each).
 */
#define HARNESS_NAME "derivatives"
#define HARNESS_FUNCTIONS "inverse_dynamics_derivatives", "forward_dynamics_derivatives"
#include "harness.h"

static double run_batch(int which, const struct states *s)
{
    double a[N * N], b[N * N], c[N * N], sink = 0.0;
    int i;
    for (i = 0; i < s->count; ++i) {
        if (which == 0) {
            F(inverse_dynamics_derivatives)(theta(s, i), dtheta(s, i), ddtheta(s, i), NULL, a, b);
        } else {
            F(forward_dynamics_derivatives)(theta(s, i), dtheta(s, i), tau(s, i), NULL, a, b, c);
            sink += c[N * N - 1];
        }
        sink += a[0] + b[N * N - 1];
    }
    return sink;
}

static int check(const struct states *s)
{
    double a[N * N], b[N * N], c[N * N];
    int i;
    for (i = 0; i < s->count; ++i) {
        F(inverse_dynamics_derivatives)(theta(s, i), dtheta(s, i), ddtheta(s, i), NULL, a, b);
        print_values(a, N * N);
        print_values(b, N * N);
        if (F(forward_dynamics_derivatives)(theta(s, i), dtheta(s, i), tau(s, i), NULL, a, b, c) != 0) return 1;
        print_values(a, N * N);
        print_values(b, N * N);
        print_values(c, N * N);
    }
    return 0;
}
