"""Sparse LU factors usable from compiled code.

SuperLU (COLAMD ordering, partial pivoting) factors the Newton matrix; its
triangular factors are copied out so that compiled loops (the time
integrator's Newton iteration) can solve with them without returning to
Python.  The solve itself runs at SuperLU's own speed (bench/time_bench.py).
"""
from __future__ import annotations

import numpy as np
from numba import njit
from scipy.sparse.linalg import splu

__all__ = ["SparseLU", "lu_solve"]


@njit(cache=True)
def lu_solve(Lp, Li, Lx, Up, Ui, Ux, Udiag, perm_r, perm_c, b, out, z):
    """``out = Pc U^-1 L^-1 Pr b`` for ``Pr A Pc = L U`` (L unit lower, CSC)."""
    n = b.shape[0]
    for i in range(n):
        z[perm_r[i]] = b[i]
    for j in range(n):
        zj = z[j]
        if zj != 0.0:
            for p in range(Lp[j], Lp[j + 1]):
                i = Li[p]
                if i > j:
                    z[i] -= Lx[p] * zj
    for j in range(n - 1, -1, -1):
        yj = z[j] / Udiag[j]
        z[j] = yj
        if yj != 0.0:
            for p in range(Up[j], Up[j + 1]):
                i = Ui[p]
                if i < j:
                    z[i] -= Ux[p] * yj
    for i in range(n):
        out[i] = z[perm_c[i]]


class SparseLU:
    """LU factors of a sparse matrix as plain arrays (``.arrays``)."""

    def __init__(self, matrix) -> None:
        lu = splu(matrix.tocsc(), permc_spec="COLAMD")
        L, U = lu.L.tocsc(), lu.U.tocsc()
        L.sort_indices()
        U.sort_indices()
        udiag = U.diagonal()
        if np.any(udiag == 0.0):
            raise RuntimeError("singular factor")
        self.arrays = (L.indptr.astype(np.int64), L.indices.astype(np.int64), L.data,
                       U.indptr.astype(np.int64), U.indices.astype(np.int64), U.data, udiag,
                       lu.perm_r.astype(np.int64), lu.perm_c.astype(np.int64))
        self.n = matrix.shape[0]
        self.nnz = L.nnz + U.nnz

    def solve(self, b: np.ndarray) -> np.ndarray:
        out = np.empty(self.n)
        lu_solve(*self.arrays, np.ascontiguousarray(b, dtype=float), out, np.empty(self.n))
        return out
