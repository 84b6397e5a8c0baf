"""Symbolic dense linear algebra that CasADi SX leaves to us."""

import casadi as ca


def cholesky_solve(A, b):
    """x with A x = b for symmetric positive definite A, by A = L Lᵀ (n³/6 operations); NaN
    in every entry when a pivot is not > 0 (A is not positive definite), as the generated C
    returns 1 then.

    Only the lower triangle of A is read.
    """
    n = A.shape[0]
    L = [[None] * n for _ in range(n)]
    definite = ca.SX(1)
    for j in range(n):
        d = A[j, j] - sum((L[j][k] ** 2 for k in range(j)), ca.SX(0))
        definite = ca.logic_and(definite, d > 0)
        L[j][j] = ca.sqrt(d)
        for i in range(j + 1, n):
            s = A[i, j] - sum((L[i][k] * L[j][k] for k in range(j)), ca.SX(0))
            L[i][j] = s / L[j][j]
    y = [None] * n
    for i in range(n):
        y[i] = (b[i] - sum((L[i][k] * y[k] for k in range(i)), ca.SX(0))) / L[i][i]
    x = [None] * n
    for i in reversed(range(n)):
        x[i] = (y[i] - sum((L[k][i] * x[k] for k in range(i + 1, n)), ca.SX(0))) / L[i][i]
    return ca.if_else(definite, ca.vertcat(*x), ca.SX.nan(n, 1))
