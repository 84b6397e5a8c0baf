/* One step of a linearised model-predictive controller for the Franka Panda, in C, on the
 * derivatives serialdyn generated from the Panda's URDF (see the Makefile).
 *
 * About the pose THETA0 at rest, held by the torque u0 = dV/dtheta, the dynamics
 * x' = (dtheta, FD(theta, dtheta, u)) linearise to
 *
 *     A_c = [0, 1; d ddtheta/d theta, d ddtheta/d dtheta],   B_c = [0; d ddtheta/d tau = I^-1]
 *
 * from one call of panda_forward_dynamics_derivatives. With A = 1 + dt A_c, B = dt B_c, the
 * finite-horizon Riccati recursion runs backwards over HORIZON steps,
 *
 *     K = (R + B^T P B)^-1 B^T P A,   P <- Q + A^T P (A - B K),   P_HORIZON = Q,
 *
 * and the first gain K (NU x NX) is the controller u = u0 - K (x - x0). The program prints K
 * row by row, then closes the loop on the nonlinear model (panda_forward_dynamics, 4th-order
 * Runge-Kutta) from a perturbed start and exits with 1 unless the error has fallen below
 * TOLERANCE after SECONDS. */

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "dense.h"
#include "panda.h"

#define N panda_NDOF
#define NX (2 * N)
#define DT 0.01         /* controller period, s */
#define HORIZON 100     /* Riccati steps */
#define SECONDS 3.0
#define TOLERANCE 1e-4  /* rad and rad/s */

static const double THETA0[N] = {0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785};

/* C = A B (r x m times m x c), all row-major; C must not be A or B. */
static void multiply(const double *A, const double *B, double *C, int r, int m, int c)
{
    int i, j, k;
    for (i = 0; i < r; ++i)
        for (j = 0; j < c; ++j) {
            double s = 0.0;
            for (k = 0; k < m; ++k) s += A[i * m + k] * B[k * c + j];
            C[i * c + j] = s;
        }
}

static void transpose(const double *A, double *T, int r, int c)
{
    int i, j;
    for (i = 0; i < r; ++i)
        for (j = 0; j < c; ++j) T[j * r + i] = A[i * c + j];
}

/* A (NX x NX) and B (NX x N), row-major, of the Euler-discretised linearisation at (theta, 0, u0). */
static int linearise(const double *theta, const double *u0, double *A, double *B)
{
    double zero[N] = {0}, wrt_theta[N * N], wrt_dtheta[N * N], wrt_tau[N * N];
    int i, j;
    if (panda_forward_dynamics_derivatives(theta, zero, u0, NULL, wrt_theta, wrt_dtheta, wrt_tau)) return 1;
    memset(A, 0, sizeof(double) * NX * NX);
    memset(B, 0, sizeof(double) * NX * N);
    for (i = 0; i < NX; ++i) A[i * NX + i] = 1.0;
    for (i = 0; i < N; ++i) {
        A[i * NX + N + i] = DT;
        for (j = 0; j < N; ++j) {   /* the derivatives are column-major: entry (i, j) at [j * N + i] */
            A[(N + i) * NX + j] += DT * wrt_theta[j * N + i];
            A[(N + i) * NX + N + j] += DT * wrt_dtheta[j * N + i];
            B[(N + i) * N + j] = DT * wrt_tau[j * N + i];
        }
    }
    return 0;
}

/* The first gain of the finite-horizon LQR, Q = diag(100 for theta, 1 for dtheta), R = 0.01. */
static int riccati(const double *A, const double *B, double *K)
{
    double P[NX * NX], At[NX * NX], Bt[N * NX], BtP[N * NX], S[N * N], BtPA[N * NX];
    double BK[NX * NX], AmBK[NX * NX], PAmBK[NX * NX];
    int i, step;
    transpose(A, At, NX, NX);
    transpose(B, Bt, NX, N);
    memset(P, 0, sizeof P);
    for (i = 0; i < NX; ++i) P[i * NX + i] = i < N ? 100.0 : 1.0;
    for (step = 0; step < HORIZON; ++step) {
        multiply(Bt, P, BtP, N, NX, NX);
        multiply(BtP, B, S, N, NX, N);
        for (i = 0; i < N; ++i) S[i * N + i] += 0.01;
        multiply(BtP, A, BtPA, N, NX, NX);
        if (solve(S, BtPA, N, NX)) return 1;
        memcpy(K, BtPA, sizeof BtPA);
        multiply(B, K, BK, NX, N, NX);
        for (i = 0; i < NX * NX; ++i) AmBK[i] = A[i] - BK[i];
        multiply(P, AmBK, PAmBK, NX, NX, NX);
        multiply(At, PAmBK, P, NX, NX, NX);
        for (i = 0; i < NX; ++i) P[i * NX + i] += i < N ? 100.0 : 1.0;
    }
    return 0;
}

/* x' = (dtheta, FD(theta, dtheta, u)). */
static int rate(const double *x, const double *u, double *dx)
{
    memcpy(dx, x + N, sizeof(double) * N);
    return panda_forward_dynamics(x, x + N, u, NULL, dx + N);
}

static int step(double *x, const double *u, double dt)
{
    double k1[NX], k2[NX], k3[NX], k4[NX], y[NX];
    int i, status = rate(x, u, k1);
    for (i = 0; i < NX; ++i) y[i] = x[i] + 0.5 * dt * k1[i];
    status |= rate(y, u, k2);
    for (i = 0; i < NX; ++i) y[i] = x[i] + 0.5 * dt * k2[i];
    status |= rate(y, u, k3);
    for (i = 0; i < NX; ++i) y[i] = x[i] + dt * k3[i];
    status |= rate(y, u, k4);
    for (i = 0; i < NX; ++i) x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    return status;
}

int main(void)
{
    double u0[N], A[NX * NX], B[NX * N], K[N * NX], x[NX], u[N], error = 0.0;
    int i, j, k;
    panda_gravity(THETA0, NULL, u0);
    if (linearise(THETA0, u0, A, B) || riccati(A, B, K)) {
        fprintf(stderr, "I or R + B^T P B not positive definite\n");
        return 2;
    }
    for (i = 0; i < N; ++i)
        for (j = 0; j < NX; ++j) printf("%.17g%c", K[i * NX + j], j + 1 < NX ? ' ' : '\n');
    for (i = 0; i < N; ++i) {   /* start 0.1 rad off in every joint, at rest */
        x[i] = THETA0[i] + 0.1;
        x[N + i] = 0.0;
    }
    for (k = 0; k < (int)(SECONDS / DT + 0.5); ++k) {
        for (i = 0; i < N; ++i) {
            u[i] = u0[i];
            for (j = 0; j < NX; ++j) u[i] -= K[i * NX + j] * (x[j] - (j < N ? THETA0[j] : 0.0));
        }
        if (step(x, u, DT)) return 2;
    }
    for (i = 0; i < NX; ++i) error = fmax(error, fabs(x[i] - (i < N ? THETA0[i] : 0.0)));
    fprintf(stderr, "largest error after %.1f s: %.3g\n", SECONDS, error);
    return error < TOLERANCE ? 0 : 1;
}
