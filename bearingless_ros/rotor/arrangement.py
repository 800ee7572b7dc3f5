"""The blade arrangement of an N-bladed rotor: azimuths, the blade-to-hub
rotation and the per-blade naming of topics and result keys.

Blade k (k = 0..N-1) of a rotor of N identical blades sits at azimuth
``psi_k = 2 pi k / N`` about the hub z axis of the rotating hub frame
``rotor_hub``.  Each blade is solved in its own blade-aligned frame (the
model file's frame, blade 0 coincides with it); a vector v in that frame has
hub components ``Rz(psi_k) v``, an orientation quaternion q becomes
``qz(psi_k) q``.

Names: with N > 1 every per-blade topic (and the key of a per-blade result
series) gets the prefix ``blade_<k>/`` (``blade_2/clevis/flexbeam_1/wrench``);
a single-blade rotor keeps the bare names.  Rotor-level topics
(``rotor_speed``, ``hub/rotor_speed``) never carry a prefix.

A rotor split over processes (``blade_set``): each steps a subset of the
blades under the same numbering, azimuths and names as the whole rotor.

No solver: the log reader and the node use this without it.  The two
rotations live with the other rotation maths (``mechanics.rotations``), as
the analyses' results use them too.
"""
from __future__ import annotations

import math
import numbers

from ..mechanics.rotations import azimuth_matrix, azimuth_quaternion
from ..topics.naming import BLADE_SEGMENT, blade_prefix, split_blade  # re-exported: the names are the catalogue's

__all__ = ["blade_azimuth", "blade_prefix", "blade_set", "split_blade", "azimuth_matrix", "azimuth_quaternion",
           "BLADE_SEGMENT"]


def blade_azimuth(k: int, n: int) -> float:
    """Azimuth ``psi_k = 2 pi k / n`` (rad) of blade k of n about hub z."""
    if not 0 <= k < n:
        raise ValueError(f"blade index {k} is outside 0..{n - 1}")
    return 2.0 * math.pi * k / n




def blade_set(blades, n: int) -> tuple[int, ...]:
    """The blades ``blades`` (indices of a rotor of ``n``) as a sorted
    tuple; None: all of them.  ``ValueError`` (one line) for an empty set,
    an index that is not a whole number within 0..n-1, or one given twice."""
    if blades is None:
        return tuple(range(n))
    given = list(blades)
    if not given:
        raise ValueError(f"no blades given; the rotor has blades 0..{n - 1}")
    for k in given:
        if isinstance(k, bool) or not isinstance(k, numbers.Integral) or not 0 <= k < n:
            raise ValueError(f"blade {k!r} is not one of the rotor's blades 0..{n - 1}")
    twice = sorted({int(k) for k in given if given.count(k) > 1})
    if twice:
        raise ValueError(f"blade {twice[0]} is given twice")
    return tuple(sorted(int(k) for k in given))
