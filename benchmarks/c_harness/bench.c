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
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define PASTE(a, b) a##_##b
#define EXPAND(a, b) PASTE(a, b)
#define F(function) EXPAND(ROBOT, function)
#define N EXPAND(ROBOT, NDOF)

struct states {
    int count;
    double *x;      /* count * 4 * N */
};

static const double *theta(const struct states *s, int i) { return s->x + (long)i * 4 * N; }
static const double *dtheta(const struct states *s, int i) { return theta(s, i) + N; }
static const double *ddtheta(const struct states *s, int i) { return theta(s, i) + 2 * N; }
static const double *tau(const struct states *s, int i) { return theta(s, i) + 3 * N; }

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

static const char *const FUNCTIONS[] = {
    "inverse_dynamics", "mass_matrix", "gravity", "coriolis_gravity", "bias",
    "forward_dynamics", "coriolis_matrix", "joint_trig"};
#define N_FUNCTIONS ((int)(sizeof FUNCTIONS / sizeof FUNCTIONS[0]))

/* Function number `which` once on every state; returns a sum of outputs. */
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

static struct states read_states(const char *path)
{
    struct states s = {0, NULL};
    FILE *f = fopen(path, "rb");
    long bytes;
    if (!f || fseek(f, 0, SEEK_END) != 0 || (bytes = ftell(f)) <= 0) {
        fprintf(stderr, "bench: cannot read %s\n", path);
        exit(1);
    }
    rewind(f);
    s.count = (int)(bytes / (long)(4 * N * sizeof(double)));
    s.x = malloc((size_t)bytes);
    if (!s.x || s.count < 1 || fread(s.x, sizeof(double), (size_t)s.count * 4 * N, f) != (size_t)s.count * 4 * N) {
        fprintf(stderr, "bench: %s does not hold whole states of %d joints\n", path, N);
        exit(1);
    }
    fclose(f);
    return s;
}

static void print_values(const double *x, int count)
{
    int k;
    for (k = 0; k < count; ++k) printf("%.17g\n", x[k]);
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

static double thread_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static int compare(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static int bench(const struct states *s, int reps)
{
    volatile double sink = 0.0;
    double *per_call = malloc(sizeof(double) * (size_t)(reps * N_FUNCTIONS)), *sorted;
    int a, r;
    if (!per_call || !(sorted = malloc(sizeof(double) * (size_t)reps))) return 1;
    for (a = 0; a < N_FUNCTIONS; ++a) sink = sink + run_batch(a, s);   /* warm-up */
    for (r = 0; r < reps; ++r)
        for (a = 0; a < N_FUNCTIONS; ++a) {
            double t0 = thread_ns(), t1;
            sink = sink + run_batch(a, s);
            t1 = thread_ns();
            per_call[a * reps + r] = (t1 - t0) / s->count;
        }
    printf("{");
    for (a = 0; a < N_FUNCTIONS; ++a) {
        const double *x = per_call + a * reps;
        memcpy(sorted, x, sizeof(double) * (size_t)reps);
        qsort(sorted, (size_t)reps, sizeof(double), compare);
        printf("%s\n\"%s\":{\"median_ns\":%.2f,\"min_ns\":%.2f,\"samples_ns\":[", a ? "," : "", FUNCTIONS[a],
               reps % 2 ? sorted[reps / 2] : 0.5 * (sorted[reps / 2 - 1] + sorted[reps / 2]), sorted[0]);
        for (r = 0; r < reps; ++r) printf("%s%.2f", r ? "," : "", x[r]);
        printf("]}");
    }
    printf("\n}\n");
    fprintf(stderr, "bench: sink %g\n", (double)sink);
    free(per_call);
    free(sorted);
    return 0;
}

int main(int argc, char **argv)
{
    struct states s;
    if (argc == 3 && strcmp(argv[1], "check") == 0) {
        s = read_states(argv[2]);
        return check(&s);
    }
    if (argc == 4 && strcmp(argv[1], "bench") == 0 && atoi(argv[3]) > 0) {
        s = read_states(argv[2]);
        return bench(&s, atoi(argv[3]));
    }
    fprintf(stderr, "usage: bench check STATES | bench bench STATES REPS\n");
    return 2;
}
