"""Small dense linear algebra in plain Python floats (faster than numpy for 3x3 in a loop)."""

from __future__ import annotations

from typing import Sequence

__all__ = ["solve", "SingularMatrixError"]


class SingularMatrixError(ValueError):
    """Raised when a matrix is singular to working precision."""


def solve(A: Sequence[Sequence[float]], b: Sequence[float]) -> list[float]:
    """Solve A x = b by Gaussian elimination with partial pivoting."""
    n = len(b)
    if n == 3:
        return _solve3(A, b)
    M = [list(row) + [b[i]] for i, row in enumerate(A)]
    scale = max(abs(v) for row in A for v in row) or 1.0
    for col in range(n):
        pivot = max(range(col, n), key=lambda i: abs(M[i][col]))
        if abs(M[pivot][col]) <= 1e-13 * scale:
            raise SingularMatrixError("matrix is singular to working precision")
        if pivot != col:
            M[col], M[pivot] = M[pivot], M[col]
        prow = M[col]
        inv = 1.0 / prow[col]
        for i in range(col + 1, n):
            row = M[i]
            factor = row[col] * inv
            if factor:
                for j in range(col, n + 1):
                    row[j] -= factor * prow[j]
    x = [0.0] * n
    for i in range(n - 1, -1, -1):
        row = M[i]
        acc = row[n]
        for j in range(i + 1, n):
            acc -= row[j] * x[j]
        x[i] = acc / row[i]
    return x


def _solve3(A: Sequence[Sequence[float]], b: Sequence[float]) -> list[float]:
    """Cramer's rule for 3x3 (well conditioned systems here; checked against pivoting in the tests)."""
    (a, b_, c), (d, e, f), (g, h, i) = A
    co0 = e * i - f * h
    co1 = f * g - d * i
    co2 = d * h - e * g
    det = a * co0 + b_ * co1 + c * co2
    scale = max(abs(a), abs(b_), abs(c), abs(d), abs(e), abs(f), abs(g), abs(h), abs(i)) or 1.0
    if abs(det) <= 1e-12 * scale**3:
        raise SingularMatrixError("matrix is singular to working precision")
    y0, y1, y2 = b
    inv = 1.0 / det
    return [
        (co0 * y0 + (c * h - b_ * i) * y1 + (b_ * f - c * e) * y2) * inv,
        (co1 * y0 + (a * i - c * g) * y1 + (c * d - a * f) * y2) * inv,
        (co2 * y0 + (b_ * g - a * h) * y1 + (a * e - b_ * d) * y2) * inv,
    ]
