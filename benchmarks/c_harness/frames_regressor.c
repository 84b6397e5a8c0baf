/* frames_regressor.c -- times one robot's generated frame functions and regressors the way
 * pinocchio_cpp/pin_bench.cpp times Pinocchio (see bench.c, whose conventions it follows:
 * thread CPU time around batches of precomputed states, the functions interleaved inside
 * each repetition, every result feeding a volatile sum).
 *
 * Built by frames_regressor_cpp.py, per robot NAME and tip frame F (its C identifier):
 *   cc FLAGS -c NAME.c
 *   cc FLAGS -DROBOT=NAME -DFRAME=F -include NAME.h frames_regressor.c NAME.o -lm
 *
 * Usage:
 *   frames_regressor check STATES        per state: T (16), J (6 NDOF), J-dot dtheta (6),
 *                                        Y (NDOF NREG), Y_B (NDOF NBASE), all column-major,
 *                                        one value a line
 *   frames_regressor bench STATES REPS   JSON {function: {"median_ns", "min_ns", "samples_ns"}}
 * STATES: raw doubles, per state theta, dtheta, ddtheta, tau (NDOF values each).
 */
#define HARNESS_NAME "frames_regressor"
#define HARNESS_FUNCTIONS \
    "pose", "jacobian", "pose_jacobian", "jacobian_dot_dtheta", "regressor", "base_regressor"
#include "harness.h"

#define NREG EXPAND(ROBOT, NREG)
#define NBASE EXPAND(ROBOT, NBASE)
#define OF_FRAME(kind) EXPAND(EXPAND(ROBOT, kind), FRAME)

static double run_batch(int which, const struct states *s)
{
    static double out[N * NREG], T[16];
    double sink = 0.0;
    int i;
    switch (which) {
    case 0:
        for (i = 0; i < s->count; ++i) {
            OF_FRAME(pose)(theta(s, i), NULL, T);
            sink += T[12];
        }
        break;
    case 1:
        for (i = 0; i < s->count; ++i) {
            OF_FRAME(jacobian)(theta(s, i), NULL, out);
            sink += out[6 * N - 1];
        }
        break;
    case 2: /* what computeFrameJacobian leaves in data: the pose and J, in one pass */
        for (i = 0; i < s->count; ++i) {
            OF_FRAME(pose_jacobian)(theta(s, i), NULL, T, out);
            sink += T[12] + out[6 * N - 1];
        }
        break;
    case 3:
        for (i = 0; i < s->count; ++i) {
            OF_FRAME(jacobian_dot_dtheta)(theta(s, i), dtheta(s, i), NULL, out);
            sink += out[3];
        }
        break;
    case 4:
        for (i = 0; i < s->count; ++i) {
            F(regressor)(theta(s, i), dtheta(s, i), ddtheta(s, i), NULL, out);
            sink += out[N - 1];
        }
        break;
    case 5:
        for (i = 0; i < s->count; ++i) {
            F(base_regressor)(theta(s, i), dtheta(s, i), ddtheta(s, i), NULL, out);
            sink += out[N - 1];
        }
        break;
    }
    return sink;
}

static int check(const struct states *s)
{
    static double out[N * NREG];
    int i;
    for (i = 0; i < s->count; ++i) {
        OF_FRAME(pose)(theta(s, i), NULL, out);
        print_values(out, 16);
        OF_FRAME(jacobian)(theta(s, i), NULL, out);
        print_values(out, 6 * N);
        OF_FRAME(jacobian_dot_dtheta)(theta(s, i), dtheta(s, i), NULL, out);
        print_values(out, 6);
        F(regressor)(theta(s, i), dtheta(s, i), ddtheta(s, i), NULL, out);
        print_values(out, N * NREG);
        F(base_regressor)(theta(s, i), dtheta(s, i), ddtheta(s, i), NULL, out);
        print_values(out, N * NBASE);
    }
    return 0;
}
