/* harness.h -- what the C timing harnesses share (bench.c, frames_regressor.c): the states
 * file, batches timed with the thread's CPU time, the functions interleaved inside each
 * repetition, JSON out, and main.
 *
 * The includer defines, before including it: ROBOT (by -D), HARNESS_NAME (a string) and
 * HARNESS_FUNCTIONS (the functions' names, comma separated); after it, run_batch() and
 * check() as declared below. N is the robot's NDOF.
 */
#define _POSIX_C_SOURCE 199309L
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

static const char *const FUNCTIONS[] = {HARNESS_FUNCTIONS};
#define N_FUNCTIONS ((int)(sizeof FUNCTIONS / sizeof FUNCTIONS[0]))

/* Function number `which` once on every state; returns a sum of outputs. */
static double run_batch(int which, const struct states *s);
/* Every output at each state, one value a line. */
static int check(const struct states *s);

static struct states read_states(const char *path)
{
    struct states s = {0, NULL};
    FILE *f = fopen(path, "rb");
    long bytes;
    if (!f || fseek(f, 0, SEEK_END) != 0 || (bytes = ftell(f)) <= 0) {
        fprintf(stderr, HARNESS_NAME ": cannot read %s\n", path);
        exit(1);
    }
    rewind(f);
    s.count = (int)(bytes / (long)(4 * N * sizeof(double)));
    s.x = malloc((size_t)bytes);
    if (!s.x || s.count < 1 || fread(s.x, sizeof(double), (size_t)s.count * 4 * N, f) != (size_t)s.count * 4 * N) {
        fprintf(stderr, HARNESS_NAME ": %s does not hold whole states of %d joints\n", path, N);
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
    fprintf(stderr, HARNESS_NAME ": sink %g\n", (double)sink);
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
    fprintf(stderr, "usage: " HARNESS_NAME " check STATES | " HARNESS_NAME " bench STATES REPS\n");
    return 2;
}
