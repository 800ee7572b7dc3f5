"""GMRES for the Newton steps of the periodic solve (``periodic``): a
linear operator given as a function, restarted never (the periodic map's
Newton systems need about as many iterations as there are modes that
survive a revolution)."""
from __future__ import annotations

import math

import numpy as np

__all__ = ["gmres"]


def gmres(apply, b: np.ndarray, rtol: float, maxiter: int) -> tuple[np.ndarray, int]:
    """Solve ``apply(x) = b`` by GMRES from x = 0 (Arnoldi with modified
    Gram-Schmidt, reorthogonalised once; Givens rotations; Saad & Schultz
    1986) to ``|apply(x) - b| <= rtol |b|`` or ``maxiter`` iterations.
    Returns ``(x, iterations)``."""
    beta = float(np.linalg.norm(b))
    if beta == 0.0:
        return np.zeros_like(b), 0
    V = [b / beta]
    R = np.zeros((maxiter + 1, maxiter))
    cs, sn = np.zeros(maxiter), np.zeros(maxiter)
    g = np.zeros(maxiter + 1)
    g[0] = beta
    k = 0
    for j in range(maxiter):
        w = apply(V[j])
        h = np.zeros(j + 2)
        for _ in range(2):
            for i in range(j + 1):
                d = float(w @ V[i])
                h[i] += d
                w = w - d * V[i]
        h[j + 1] = float(np.linalg.norm(w))
        for i in range(j):
            h[i], h[i + 1] = cs[i] * h[i] + sn[i] * h[i + 1], -sn[i] * h[i] + cs[i] * h[i + 1]
        d = math.hypot(h[j], h[j + 1])
        cs[j], sn[j] = (h[j] / d, h[j + 1] / d) if d > 0 else (1.0, 0.0)
        g[j], g[j + 1] = cs[j] * g[j], -sn[j] * g[j]
        norm_w = h[j + 1]
        h[j], h[j + 1] = d, 0.0
        R[:j + 2, j] = h
        k = j + 1
        if abs(g[j + 1]) <= rtol * beta or norm_w <= 1e-14 * beta:
            break
        V.append(w / norm_w)
    y = np.linalg.solve(np.triu(R[:k, :k]), g[:k])
    x = np.zeros_like(b)
    for i in range(k):
        x += y[i] * V[i]
    return x, k
