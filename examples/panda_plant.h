/* The plant of the Panda examples: the model itself, x = (theta, dtheta), its forward
 * dynamics integrated by 4th-order Runge-Kutta with the torque held over each period.
 * Include after panda.h, with N defined as panda_NDOF, RATE (Hz) and SECONDS. */

#ifndef PANDA_PLANT_H
#define PANDA_PLANT_H

/* x = (theta, dtheta): dx = (dtheta, forward dynamics). */
static int derivative(const double *x, const double *tau, double *dx)
{
    int i;
    for (i = 0; i < N; ++i)
        dx[i] = x[N + i];
    return panda_forward_dynamics(x, x + N, tau, NULL, dx + N);
}

static int runge_kutta(double *x, const double *tau, double h)
{
    double k1[2 * N], k2[2 * N], k3[2 * N], k4[2 * N], y[2 * N];
    int i;
    if (derivative(x, tau, k1) != 0) return 1;
    for (i = 0; i < 2 * N; ++i) y[i] = x[i] + 0.5 * h * k1[i];
    if (derivative(y, tau, k2) != 0) return 1;
    for (i = 0; i < 2 * N; ++i) y[i] = x[i] + 0.5 * h * k2[i];
    if (derivative(y, tau, k3) != 0) return 1;
    for (i = 0; i < 2 * N; ++i) y[i] = x[i] + h * k3[i];
    if (derivative(y, tau, k4) != 0) return 1;
    for (i = 0; i < 2 * N; ++i) x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    return 0;
}

/* One control period of the simulation, at step `step` of SECONDS * RATE: print the error
 * every half second, keep the worst over the last second, then advance x under tau. 1 (with
 * a message) if the forward dynamics fails. */
static int advance(double *x, const double *tau, int step, double error, double *worst)
{
    if (step % (RATE / 2) == 0)
        printf("%8.3f  %.3e\n", step / (double)RATE, error);
    if (step >= (SECONDS - 1) * RATE)
        *worst = fmax(*worst, error);
    if (step < SECONDS * RATE && runge_kutta(x, tau, 1.0 / RATE) != 0) {
        fprintf(stderr, "forward dynamics: the mass matrix is not positive definite\n");
        return 1;
    }
    return 0;
}

#endif
