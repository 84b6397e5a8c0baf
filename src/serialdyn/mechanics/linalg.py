"""Symbolic dense linear algebra that CasADi SX leaves to us."""

import casadi as ca


def cholesky_factor(A):
    """L, lower triangular (a list of rows), with A = L Lᵀ for symmetric positive definite A
    (n³/6 operations). Only the lower triangle of A is read. Where A is not positive
    definite a pivot is <= 0: its square root is NaN or 0, so every solve with L gives NaN or
    infinities, which numeric evaluation reports as an error (the generated C returns 1)."""
    n = A.shape[0]
    L = [[None] * n for _ in range(n)]
    for j in range(n):
        d = A[j, j] - sum((L[j][k] ** 2 for k in range(j)), ca.SX(0))
        L[j][j] = ca.sqrt(d)
        for i in range(j + 1, n):
            s = A[i, j] - sum((L[i][k] * L[j][k] for k in range(j)), ca.SX(0))
            L[i][j] = s / L[j][j]
    return L


def factored_solve(L, b):
    """x with L Lᵀ x = b, for one column b: forward then back substitution (2n² operations)."""
    n = len(L)
    y = [None] * n
    for i in range(n):
        y[i] = (b[i] - sum((L[i][k] * y[k] for k in range(i)), ca.SX(0))) / L[i][i]
    x = [None] * n
    for i in reversed(range(n)):
        x[i] = (y[i] - sum((L[k][i] * x[k] for k in range(i + 1, n)), ca.SX(0))) / L[i][i]
    return ca.vertcat(*x)


def cholesky_solve(A, B):
    """X with A X = B for symmetric positive definite A, by A = L Lᵀ factored once for all
    the columns of B. Only the lower triangle of A is read."""
    L = cholesky_factor(A)
    return ca.horzcat(*(factored_solve(L, B[:, k]) for k in range(B.shape[1])))
