"""Small dense linear algebra of the compiled laws: Cholesky, and the damped pseudo-inverse.

The planners and the task-space controllers work with task Jacobians J (m, n), m ≤ 6: their
Gram matrices JJᵀ + λ²I are factored once (:func:`factor_damped_gram`) and the damped
pseudo-inverse J⁺ = Jᵀ(JJᵀ + λ²I)⁻¹ is applied without being formed
(:func:`apply_damped_pinv`, :func:`add_null_projection`). For matrices this small, these
loops cost a fraction of a LAPACK call from numba (its workspace and copies). Matrices are
flat row-major arrays of m·m.
"""

from __future__ import annotations

import math

import numpy as np

from adcc._jit import jit


@jit
def cholesky_factor(A: np.ndarray, L: np.ndarray, m: int) -> bool:
    """Lower Cholesky factor L of the m×m matrix A (both flat, row-major); False if A is not
    positive definite."""
    for j in range(m):
        d = A[j * m + j]
        for k in range(j):
            d -= L[j * m + k] * L[j * m + k]
        if not d > 0.0:
            return False
        d = math.sqrt(d)
        L[j * m + j] = d
        for i in range(j + 1, m):
            v = A[i * m + j]
            for k in range(j):
                v -= L[i * m + k] * L[j * m + k]
            L[i * m + j] = v / d
    return True


@jit
def cholesky_solve(L: np.ndarray, b: np.ndarray, m: int) -> None:
    """b ← (L Lᵀ)⁻¹ b in place (L flat, row-major m×m; first m entries of b)."""
    for i in range(m):
        v = b[i]
        for k in range(i):
            v -= L[i * m + k] * b[k]
        b[i] = v / L[i * m + i]
    for i in range(m - 1, -1, -1):
        v = b[i]
        for k in range(i + 1, m):
            v -= L[k * m + i] * b[k]
        b[i] = v / L[i * m + i]


@jit
def singular_values_at_least(J: np.ndarray, sigma: float) -> bool:
    """True if every singular value of J (m, n), m ≤ n, exceeds σ: JJᵀ − σ²I is positive
    definite (one small Cholesky factorization, no eigenvalues)."""
    m = J.shape[0]
    return factor_damped_gram(J, -sigma * sigma, np.empty(m * m), np.zeros(m * m))


@jit
def factor_damped_gram(J: np.ndarray, lam2: float, A: np.ndarray, L: np.ndarray) -> bool:
    """A = JJᵀ + λ²I (m×m, flat row-major) of a task Jacobian J (m, n), and its Cholesky
    factor L; False where A is not positive definite to round-off (at a singularity).

    With it, J⁺ = Jᵀ(JJᵀ + λ²I)⁻¹ (the damped pseudo-inverse of the planners) is applied by
    :func:`apply_damped_pinv` and :func:`add_null_projection` without being formed.
    """
    m, n = J.shape
    for a in range(m):
        for b in range(a + 1):
            v = 0.0
            for j in range(n):
                v += J[a, j] * J[b, j]
            A[a * m + b] = v
            A[b * m + a] = v
        A[a * m + a] += lam2
    return cholesky_factor(A, L, m)


@jit
def add_null_projection(
    J: np.ndarray, L: np.ndarray, z: np.ndarray, y: np.ndarray, out: np.ndarray, m: int, n: int
) -> None:
    """out += (I − J⁺J) z (n,), with L from :func:`factor_damped_gram`; y (m,) is work."""
    for a in range(m):
        v = 0.0
        for j in range(n):
            v += J[a, j] * z[j]
        y[a] = v
    cholesky_solve(L, y, m)
    add_residual(J, y, z, out, m, n)


@jit
def add_residual(
    J: np.ndarray, c: np.ndarray, z: np.ndarray, out: np.ndarray, m: int, n: int
) -> None:
    """out += z − Jᵀc (n,): the part of z outside J's row space when c solves JJᵀc = Jz."""
    for j in range(n):
        v = z[j]
        for a in range(m):
            v -= J[a, j] * c[a]
        out[j] += v


@jit
def apply_damped_pinv(
    J: np.ndarray, L: np.ndarray, e: np.ndarray, y: np.ndarray, out: np.ndarray, m: int, n: int
) -> None:
    """out = Jᵀ (LLᵀ)⁻¹ e (n,), with L the Cholesky factor of JJᵀ + λ²I; y (m,) is work."""
    for a in range(m):
        y[a] = e[a]
    cholesky_solve(L, y, m)
    for j in range(n):
        v = 0.0
        for a in range(m):
            v += J[a, j] * y[a]
        out[j] = v
