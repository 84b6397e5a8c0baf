"""The inertia algebra of the recursions: rotating symmetric 3x3 matrices as cheaply as
their structure allows (R S Rᵀ of inertias and of the Coriolis factors B_k)."""

import casadi as ca

def symmetric(matrix):
    """The upper triangle mirrored: the same matrix, without computing its lower half twice."""
    return ca.triu(matrix) + ca.triu(matrix, False).T


def congruence(rotation, matrix):
    """R S Rᵀ of a symmetric S: by double angles (``turned``) when R turns about one
    coordinate axis, else as products (free for signed permutations, whose entries are 0, ±1)."""
    plane = turning_plane(rotation)
    return symmetric(rotation @ matrix @ rotation.T) if plane is None else turned(matrix, *plane)


def turning_plane(rotation):
    """(i, j, c, s) when R turns the plane of axes i, j (cyclic) about the third axis k,
    R e_i = c e_i + s e_j, and c and s are not the 0 and ±1 of a right angle; else None."""
    for k in range(3):
        i, j = (k + 1) % 3, (k + 2) % 3
        keeps_k = rotation[k, k].is_one() and all(rotation[a, b].is_zero() for a, b in ((k, i), (k, j), (i, k), (j, k)))
        if not keeps_k:
            continue
        c, s = rotation[i, i], rotation[j, i]
        if c.is_constant() and s.is_constant() and (c.is_zero() or s.is_zero()):
            return None
        return i, j, c, s
    return None


def turned(matrix, i, j, c, s):
    """R S Rᵀ for R turning the (i, j) plane by the angle φ (c = cos φ, s = sin φ):

        S'_ii = A + D,  S'_jj = A - D,  S'_ij = B sin 2φ + S_ij cos 2φ,  D = B cos 2φ - S_ij sin 2φ,
        S'_ik = c S_ik - s S_jk,  S'_jk = s S_ik + c S_jk,  S'_kk = S_kk

    with A = (S_ii + S_jj) / 2, B = (S_ii - S_jj) / 2: 18 operations, against 45 or more as
    products.
    """
    k = 3 - i - j
    cos2, sin2 = c * c - s * s, 2 * c * s
    mean, half = 0.5 * (matrix[i, i] + matrix[j, j]), 0.5 * (matrix[i, i] - matrix[j, j])
    shift = half * cos2 - matrix[i, j] * sin2
    out = ca.SX.zeros(3, 3)
    out[i, i], out[j, j], out[k, k] = mean + shift, mean - shift, matrix[k, k]
    out[i, j] = out[j, i] = half * sin2 + matrix[i, j] * cos2
    out[i, k] = out[k, i] = c * matrix[i, k] - s * matrix[j, k]
    out[j, k] = out[k, j] = s * matrix[i, k] + c * matrix[j, k]
    return out
