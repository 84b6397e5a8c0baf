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

#include "dense.h"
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

/* The operational-space torque at state (q, dq) for the reference at time t; also |x_d - x|. */
static int control(double t, const double *q, const double *dq, double *tau, double *error)
{
    const double kp = WN * WN, kd = 2.0 * WN, kp0 = 10.0, kd0 = 2.0 * sqrt(10.0);
    double pose[16], jac[6 * N], bias6[6], inertia[N * N], b[N];
    double x[N * 4], xd[3], dxd[3], ddxd[3], lam[9], rhs[6], tau0[N];
    int i, j, r, c;

    panda_pose_panda_hand(q, NULL, pose);
    panda_jacobian_panda_hand(q, NULL, jac);
    panda_jacobian_dot_dtheta_panda_hand(q, dq, NULL, bias6);
    panda_mass_matrix(q, NULL, inertia);     /* symmetric: row-major as it is */
    panda_bias(q, dq, NULL, b);

    reference(t, xd, dxd, ddxd);
    *error = 0.0;
    for (r = 0; r < 3; ++r) {
        double position = pose[12 + r], v = 0.0;    /* the translation: column 3 of T */
        for (j = 0; j < N; ++j) v += jac[j * 6 + 3 + r] * dq[j];
        rhs[r * 2] = ddxd[r] + kp * (xd[r] - position) + kd * (dxd[r] - v) - bias6[3 + r];
        *error = fmax(*error, fabs(xd[r] - position));
    }
    /* x = I^-1 [J^T, tau0] (N x 4), J the translational rows */
    for (j = 0; j < N; ++j) {
        tau0[j] = -kp0 * (q[j] - posture[j]) - kd0 * dq[j];
        for (r = 0; r < 3; ++r) x[j * 4 + r] = jac[j * 6 + 3 + r];
        x[j * 4 + 3] = tau0[j];
    }
    if (solve(inertia, x, N, 4) != 0) return 1;
    /* Lambda^-1 = J I^-1 J^T; then [Lambda a, Lambda J I^-1 tau0] */
    for (r = 0; r < 3; ++r) {
        double s = 0.0;
        for (c = 0; c < 3; ++c) {
            double l = 0.0;
            for (j = 0; j < N; ++j) l += jac[j * 6 + 3 + r] * x[j * 4 + c];
            lam[r * 3 + c] = l;
        }
        for (j = 0; j < N; ++j) s += jac[j * 6 + 3 + r] * x[j * 4 + 3];
        rhs[r * 2 + 1] = s;
    }
    if (solve(lam, rhs, 3, 2) != 0) return 1;
    /* tau = b + N^T tau0 + J^T Lambda a,  N^T tau0 = tau0 - J^T Lambda J I^-1 tau0 */
    for (i = 0; i < N; ++i) {
        double s = b[i] + tau0[i];
        for (r = 0; r < 3; ++r) s += jac[i * 6 + 3 + r] * (rhs[r * 2] - rhs[r * 2 + 1]);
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
        if (advance(x, tau, step, error, &worst) != 0)
            return 2;
    }
    printf("max position error over the last second: %.3e m (tolerance %.0e)\n", worst, TOLERANCE);
    printf("control step: %.0f ns\n", nanoseconds_per_step(x));
    return worst < TOLERANCE ? 0 : 1;
}
