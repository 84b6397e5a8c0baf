/* The examples' one piece of dense linear algebra: solves with a symmetric positive definite
 * matrix by Cholesky, row-major. Small and unoptimised. */

#ifndef EXAMPLES_DENSE_H
#define EXAMPLES_DENSE_H

#include <math.h>

/* X <- S^-1 X for symmetric positive definite S (n x n, destroyed) and X (n x c); 1 if S is not. */
static int solve(double *S, double *X, int n, int c)
{
    int i, j, k;
    for (j = 0; j < n; ++j) {
        double d = S[j * n + j];
        for (k = 0; k < j; ++k) d -= S[j * n + k] * S[j * n + k];
        if (!(d > 0.0)) return 1;
        S[j * n + j] = sqrt(d);
        for (i = j + 1; i < n; ++i) {
            double s = S[i * n + j];
            for (k = 0; k < j; ++k) s -= S[i * n + k] * S[j * n + k];
            S[i * n + j] = s / S[j * n + j];
        }
    }
    for (j = 0; j < c; ++j) {
        for (i = 0; i < n; ++i) {
            for (k = 0; k < i; ++k) X[i * c + j] -= S[i * n + k] * X[k * c + j];
            X[i * c + j] /= S[i * n + i];
        }
        for (i = n - 1; i >= 0; --i) {
            for (k = i + 1; k < n; ++k) X[i * c + j] -= S[k * n + i] * X[k * c + j];
            X[i * c + j] /= S[i * n + i];
        }
    }
    return 0;
}

#endif
