/* Computed-torque control of the Franka Panda at 1 kHz, on the C serialdyn generated from
 * the Panda's URDF (see the Makefile).
 *
 * Every millisecond the controller reads (theta, dtheta) and commands
 *
 *     tau = I(theta) (ddtheta_d + Kp e + Kd de) + h - gamma/2 + dV/dtheta + friction,
 *     e = theta_d - theta,
 *
 * which is the inverse dynamics at the commanded acceleration: one Newton-Euler pass, no
 * mass matrix. The plant is the same model, its forward dynamics integrated by 4th-order
 * Runge-Kutta with the torque held over each period. The error then obeys
 * e'' + Kd e' + Kp e = 0 up to the sampling. The program prints the tracking error every
 * half second and exits with 1 if it has not fallen below TOLERANCE in the last second. */

#include <math.h>
#include <stdio.h>
#include <time.h>

#include "panda.h"

#define N panda_NDOF
#define RATE 1000       /* control rate, Hz */
#define SECONDS 5       /* simulated time */
#define WN 20.0         /* closed-loop natural frequency, rad/s: Kp = WN^2, Kd = 2 WN */
#define TOLERANCE 1e-3  /* rad: the torque held over each period leaves errors of some 1e-4 */

#if panda_NDOF != 7
#error "expected the Panda's 7 arm joints"
#endif

#include "panda_plant.h"

/* A smooth reference: each joint swings about a pose well inside the Panda's limits. */
static void reference(double t, double *q, double *dq, double *ddq)
{
    static const double middle[N] = {0.0, -0.3, 0.0, -1.8, 0.0, 1.6, 0.8};
    const double pi = 3.14159265358979323846;
    int i;
    for (i = 0; i < N; ++i) {
        double amplitude = 0.3 + 0.05 * i, omega = 2.0 * pi * (0.2 + 0.07 * i);
        q[i] = middle[i] + amplitude * sin(omega * t);
        dq[i] = amplitude * omega * cos(omega * t);
        ddq[i] = -amplitude * omega * omega * sin(omega * t);
    }
}

/* Nanoseconds per call of the controller's one function, for information. */
static double nanoseconds_per_call(const double *x, const double *command)
{
    double tau[N];
    const long calls = 200000;
    long k;
    clock_t start = clock();
    for (k = 0; k < calls; ++k)
        panda_inverse_dynamics(x, x + N, command, NULL, tau);
    return 1e9 * (double)(clock() - start) / CLOCKS_PER_SEC / calls;
}

int main(void)
{
    const double h = 1.0 / RATE, kp = WN * WN, kd = 2.0 * WN;
    double x[2 * N], qd[N], dqd[N], ddqd[N], command[N], tau[N], worst = 0.0;
    int step, i;

    reference(0.0, x, x + N, ddqd);
    for (i = 0; i < N; ++i)
        x[i] += 0.05;   /* start 0.05 rad off the reference */
    printf("time [s]  max |theta_d - theta| [rad]\n");
    for (step = 0; step <= SECONDS * RATE; ++step) {
        double t = step * h, error = 0.0;
        reference(t, qd, dqd, ddqd);
        for (i = 0; i < N; ++i) {
            double e = qd[i] - x[i], de = dqd[i] - x[N + i];
            command[i] = ddqd[i] + kp * e + kd * de;
            error = fmax(error, fabs(e));
        }
        panda_inverse_dynamics(x, x + N, command, NULL, tau);
        if (advance(x, tau, step, error, &worst) != 0)
            return 2;
    }
    printf("max error over the last second: %.3e rad (tolerance %.0e)\n", worst, TOLERANCE);
    printf("inverse dynamics: %.0f ns per call\n", nanoseconds_per_call(x, command));
    return worst < TOLERANCE ? 0 : 1;
}
