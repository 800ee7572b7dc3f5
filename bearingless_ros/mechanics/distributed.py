"""Distributed loads on the elements: the model file's and those given at
stations along a beam (airloads from a stack).

Every element carries one dead force and moment per unit length (hub-frame
*a* components) and one follower force and moment (deformed section-frame
*B* components): ``DistributedLoadPack``, which the element kernel reads
(docs/theory.md (T16), ``fbar``, ``mbar``; follower ones with their Jacobian
through ``A``).  ``stack_distributed_loads`` builds it from the beams'
``DistributedLoad``s; ``write_element_loads`` replaces one beam's rows by
its model-file loads plus new ones, in place (the arrays every packed model
and integrator holds), so they act from the next evaluation on.

A distribution is given at arc-length stations ``s`` (m, from the beam's
first point, non-decreasing; two equal stations make a jump) with force per
length ``f`` (N/m) and moment per length ``m`` (N m/m) there; between the
stations it is linear, outside ``[s[0], s[-1]]`` zero.  Element i of a beam
with ends ``s_nodes[i], s_nodes[i+1]`` receives the exact mean of it over the
element: its integral over the element divided by the element's arc length.
Under the element's one-point integration ((T16), (T17), ``fbar = h f``)
that keeps the resultant of every element (and of the beam) exact; the
element's value is then one more distributed load, added to the model
file's (``StructuralSystem.set_airloads``).

Compiled: a stack sends one distribution per beam per blade per frame
(16 at 100 Hz for a four-bladed rotor of four beams), so checking and
interpolating one costs about a microsecond, not the tens of microseconds
of a chain of numpy calls (docs/performance.md, "Airloads").
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

__all__ = ["element_means", "scan_distribution", "DistributedLoadPack", "stack_distributed_loads",
           "write_element_loads", "element_load_rows"]


class DistributedLoadPack(NamedTuple):
    """Distributed loads per element, each (n_elem, 3): dead force (N/m) and
    moment (N m/m) in frame a, follower force and moment in frame B."""

    dead_force: np.ndarray
    dead_moment: np.ndarray
    follower_force: np.ndarray
    follower_moment: np.ndarray


def stack_distributed_loads(beams) -> DistributedLoadPack:
    """The model file's distributed loads of ``beams`` (``beam.Beam``), their
    elements stacked in model order."""
    arrays = [b.distributed_load_arrays() for b in beams]   # per beam (dead f, dead m, follower f, follower m)
    stack = [np.ascontiguousarray(np.concatenate([a[k] for a in arrays])) for k in range(4)]
    return DistributedLoadPack(dead_force=stack[0], dead_moment=stack[1], follower_force=stack[2],
                               follower_moment=stack[3])


def element_load_rows(pack: DistributedLoadPack) -> np.ndarray:
    """The loads as rows (n_elem, 12): dead force, dead moment, follower
    force, follower moment."""
    return np.hstack([pack.dead_force, pack.dead_moment, pack.follower_force, pack.follower_moment])


def write_element_loads(pack: DistributedLoadPack, elements: slice, rows: np.ndarray) -> None:
    """Rows (k, 12) (``element_load_rows`` order) into the elements
    ``elements`` of ``pack``, in place."""
    pack.dead_force[elements] = rows[:, 0:3]
    pack.dead_moment[elements] = rows[:, 3:6]
    pack.follower_force[elements] = rows[:, 6:9]
    pack.follower_moment[elements] = rows[:, 9:12]


@njit(cache=True, error_model="numpy", nogil=True)
def scan_distribution(s, f, m):
    """``(finite, non-decreasing, max |f|, max |m|)`` of a distribution:
    stations ``s`` (n,), force ``f`` and moment ``m`` (n, 3).  The maxima
    are over the finite rows (inf when a norm overflows)."""
    finite = True
    increasing = True
    fmax = 0.0
    mmax = 0.0
    for i in range(s.shape[0]):
        f2 = f[i, 0] * f[i, 0] + f[i, 1] * f[i, 1] + f[i, 2] * f[i, 2]
        m2 = m[i, 0] * m[i, 0] + m[i, 1] * m[i, 1] + m[i, 2] * m[i, 2]
        if not (np.isfinite(s[i]) and np.isfinite(f[i, 0]) and np.isfinite(f[i, 1]) and np.isfinite(f[i, 2])
                and np.isfinite(m[i, 0]) and np.isfinite(m[i, 1]) and np.isfinite(m[i, 2])):
            finite = False
            continue
        if i > 0 and s[i] < s[i - 1]:
            increasing = False
        if f2 > fmax:
            fmax = f2
        if m2 > mmax:
            mmax = m2
    return finite, increasing, math.sqrt(fmax), math.sqrt(mmax)


@njit(cache=True, error_model="numpy", nogil=True)
def _means_into(s_nodes, s, f, m, out):
    n = s.shape[0]
    n_el = s_nodes.shape[0] - 1
    out[:] = 0.0
    if n < 2:
        return
    j = 0
    for i in range(n_el):
        a = s_nodes[i]
        b = s_nodes[i + 1]
        while j < n - 2 and s[j + 1] <= a:
            j += 1
        k = j
        while k < n - 1 and s[k] < b:
            lo = max(a, s[k])
            hi = min(b, s[k + 1])
            if hi > lo:                       # zero-width segments (jumps) carry nothing
                w = s[k + 1] - s[k]
                ta = (lo - s[k]) / w
                tb = (hi - s[k]) / w
                half = 0.5 * (hi - lo)
                for c in range(3):
                    df = f[k + 1, c] - f[k, c]
                    out[i, c] += half * (2.0 * f[k, c] + df * (ta + tb))
                    dm = m[k + 1, c] - m[k, c]
                    out[i, 3 + c] += half * (2.0 * m[k, c] + dm * (ta + tb))
            k += 1
        inv = 1.0 / (b - a)
        for c in range(6):
            out[i, c] *= inv


def element_means(s_nodes, s, force, moment) -> np.ndarray:
    """Element means (n_elem, 6) (force N/m, moment N m/m) of the
    distribution ``s`` (n,), ``force``, ``moment`` (n, 3) on elements with
    ends ``s_nodes`` (n_elem + 1,) (module docstring); fewer than two
    stations are no load."""
    s_nodes = np.ascontiguousarray(s_nodes, dtype=np.float64)
    out = np.empty((len(s_nodes) - 1, 6))
    _means_into(s_nodes, np.ascontiguousarray(s, dtype=np.float64), np.ascontiguousarray(force, dtype=np.float64),
                np.ascontiguousarray(moment, dtype=np.float64), out)
    return out
