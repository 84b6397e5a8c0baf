/* Operational-space control of the Franka Panda's hand at 1 kHz, on the C serialdyn
 * generated from the Panda's URDF with the hand's frame (see the Makefile).
 *
 * The hand's position x follows a circle. Every millisecond the controller reads
 * (theta, dtheta) and commands
 *
 *     tau = J^T Lambda (a - J' dtheta) + b + N^T tau0,
 *     a = x''_d + Kp (x_d - x) + Kd (x'_d - J dtheta),   Lambda = (J I^-1 J^T)^-1,
 *     N^T = 1 - J^T Lambda J I^-1,   tau0 = -Kp0 (theta - theta0) - Kd0 dtheta,
 *
 * with J the translational rows of the hand's world-aligned Jacobian, b = h - gamma/2 +
 * dV/dtheta + friction (NAME_bias). Then x'' = a exactly (J I^-1 N^T = 0): the position
 * error obeys e'' + Kd e' + Kp e = 0, and the posture acts only in the null space. The plant
 * is the same model, its forward dynamics integrated by 4th-order Runge-Kutta with the
 * torque held over each period. The program prints the position error every half second and
 * exits with 1 if it has not fallen below TOLERANCE in the last second. */

#include <math.h>
#include <stdio.h>
#include <time.h>

#include "panda.h"

#define N panda_NDOF
#define RATE 1000       /* control rate, Hz */
#define SECONDS 5       /* simulated time */
#define WN 20.0         /* task-space natural frequency, rad/s: Kp = WN^2, Kd = 2 WN */
#define TOLERANCE 1e-4  /* m */

#if panda_NDOF != 7
#error "expected the Panda's 7 arm joints"
#endif

#include "panda_plant.h"

static const double posture[N] = {0.0, -0.3, 0.0, -1.8, 0.0, 1.6, 0.8};

/* x_d: a circle of radius 0.1 m in a vertical plane, about a point in front of the robot. */
static void reference(double t, double *x, double *dx, double *ddx)
{
    const double pi = 3.14159265358979323846, r = 0.1, w = 2.0 * pi * 0.25;
    const double centre[3] = {0.45, 0.0, 0.45};
    x[0] = centre[0];                 dx[0] = 0.0;                    ddx[0] = 0.0;
    x[1] = centre[1] + r * sin(w * t); dx[1] = r * w * cos(w * t);    ddx[1] = -r * w * w * sin(w * t);
    x[2] = centre[2] + r * cos(w * t); dx[2] = -r * w * sin(w * t);   ddx[2] = -r * w * w * cos(w * t);
}

/* In place: the lower Cholesky factor of the k x k column-major a; 1 if a is not PD. */
static int cholesky(double *a, int k)
{
    int i, j, m;
    for (j = 0; j < k; ++j) {
        double d = a[j * k + j];
        for (m = 0; m < j; ++m) d -= a[m * k + j] * a[m * k + j];
        if (!(d > 0.0)) return 1;
        a[j * k + j] = sqrt(d);
        for (i = j + 1; i < k; ++i) {
            double s = a[j * k + i];
            for (m = 0; m < j; ++m) s -= a[m * k + i] * a[m * k + j];
            a[j * k + i] = s / a[j * k + j];
        }
    }
    return 0;
}

/* In place: x <- (L L^T)^-1 x for one column x, L from cholesky(). */
static void solve(const double *l, int k, double *x)
{
    int i, m;
    for (i = 0; i < k; ++i) {
        for (m = 0; m < i; ++m) x[i] -= l[m * k + i] * x[m];
        x[i] /= l[i * k + i];
    }
    for (i = k - 1; i >= 0; --i) {
        for (m = i + 1; m < k; ++m) x[i] -= l[i * k + m] * x[m];
        x[i] /= l[i * k + i];
    }
}

/* The operational-space torque at state (q, dq) for the reference at time t; also |x_d - x|. */
static int control(double t, const double *q, const double *dq, double *tau, double *error)
{
    const double kp = WN * WN, kd = 2.0 * WN, kp0 = 10.0, kd0 = 2.0 * sqrt(10.0);
    double pose[16], jac[6 * N], bias6[6], inertia[N * N], b[N];
    double jt[3][N], xd[3], dxd[3], ddxd[3], a[3], lam[9], f[3], y[N], tau0[N];
    int i, j, r, c;

    panda_pose_panda_hand(q, NULL, pose);
    panda_jacobian_panda_hand(q, NULL, jac);
    panda_jacobian_dot_dtheta_panda_hand(q, dq, NULL, bias6);
    panda_mass_matrix(q, NULL, inertia);
    panda_bias(q, dq, NULL, b);
    if (cholesky(inertia, N) != 0) return 1;

    reference(t, xd, dxd, ddxd);
    *error = 0.0;
    for (r = 0; r < 3; ++r) {
        double x = pose[12 + r], v = 0.0;           /* the translation: column 3 of T */
        for (j = 0; j < N; ++j) v += jac[j * 6 + 3 + r] * dq[j];
        a[r] = ddxd[r] + kp * (xd[r] - x) + kd * (dxd[r] - v) - bias6[3 + r];
        *error = fmax(*error, fabs(xd[r] - x));
    }
    /* jt[r] = I^-1 J_r^T, then Lambda^-1 = J I^-1 J^T (3 x 3), factored. */
    for (r = 0; r < 3; ++r) {
        for (j = 0; j < N; ++j) jt[r][j] = jac[j * 6 + 3 + r];
        solve(inertia, N, jt[r]);
    }
    for (r = 0; r < 3; ++r)
        for (c = 0; c < 3; ++c) {
            double s = 0.0;
            for (j = 0; j < N; ++j) s += jac[j * 6 + 3 + r] * jt[c][j];
            lam[c * 3 + r] = s;
        }
    if (cholesky(lam, 3) != 0) return 1;
    for (r = 0; r < 3; ++r) f[r] = a[r];
    solve(lam, 3, f);                                /* f = Lambda a */
    /* N^T tau0 = tau0 - J^T Lambda J I^-1 tau0 */
    for (j = 0; j < N; ++j) tau0[j] = y[j] = -kp0 * (q[j] - posture[j]) - kd0 * dq[j];
    solve(inertia, N, y);
    {
        double g[3];
        for (r = 0; r < 3; ++r) {
            g[r] = 0.0;
            for (j = 0; j < N; ++j) g[r] += jac[j * 6 + 3 + r] * y[j];
        }
        solve(lam, 3, g);
        for (r = 0; r < 3; ++r) f[r] -= g[r];
    }
    for (i = 0; i < N; ++i) {
        double s = b[i] + tau0[i];
        for (r = 0; r < 3; ++r) s += jac[i * 6 + 3 + r] * f[r];
        tau[i] = s;
    }
    return 0;
}

/* Nanoseconds per control step, for information. */
static double nanoseconds_per_step(const double *x)
{
    double tau[N], error;
    const long calls = 20000;
    long k;
    clock_t start = clock();
    for (k = 0; k < calls; ++k)
        control(0.0, x, x + N, tau, &error);
    return 1e9 * (double)(clock() - start) / CLOCKS_PER_SEC / calls;
}

int main(void)
{
    const double h = 1.0 / RATE;
    double x[2 * N], tau[N], worst = 0.0;
    int step, i;

    for (i = 0; i < N; ++i) {
        x[i] = posture[i];
        x[N + i] = 0.0;
    }
    printf("time [s]  max |x_d - x| [m]\n");
    for (step = 0; step <= SECONDS * RATE; ++step) {
        double t = step * h, error;
        if (control(t, x, x + N, tau, &error) != 0) {
            fprintf(stderr, "control: a matrix is not positive definite (a singular pose?)\n");
            return 2;
        }
        if (step % (RATE / 2) == 0)
            printf("%8.3f  %.3e\n", t, error);
        if (step >= (SECONDS - 1) * RATE)
            worst = fmax(worst, error);
        if (step < SECONDS * RATE && runge_kutta(x, tau, h) != 0) {
            fprintf(stderr, "forward dynamics: the mass matrix is not positive definite\n");
            return 2;
        }
    }
    printf("max position error over the last second: %.3e m (tolerance %.0e)\n", worst, TOLERANCE);
    printf("control step: %.0f ns\n", nanoseconds_per_step(x));
    return worst < TOLERANCE ? 0 : 1;
}
