"""The layout of the global vectors and the packed model the kernels read.

References: set arithmetic on the layout (every unknown has exactly one
column, every equation one row) and the packs' own fields (the plain form
the kernels take carries exactly the pack's arrays, in the pack's order).
"""
import numpy as np
import pytest

from bearingless_ros.mechanics import assembly as asm

from test_aerodynamics import _aero, _clamped_blade
from test_hinges import _fd_model
from test_system import _model


def _models():
    return {"multibody": _model(damped=True), "hinges and pitch links": _fd_model(),
            "pitt-peters": _clamped_blade(_aero(0.1, inflow="pitt_peters", elements=4)),
            "momentum": _clamped_blade(_aero(0.1, elements=4))}


@pytest.mark.parametrize("name", list(_models()))
def test_unknowns_and_equations_partition_the_global_vectors(name):
    """Columns: the elements' 18 each, the exposed points' 6 each, the joint
    and hinge multipliers and the inflow unknowns are disjoint and cover 0..n-1.
    Rows: the elements' rows (a point's rows shared by its two elements),
    the joints', the hinges' and the inflow's cover 0..n-1, and the
    multiplier and inflow rows belong to nothing else."""
    ix = _models()[name].indices
    n = ix.n
    cols = [ix.elem_cols.ravel()] + [pc for lay in ix.beams for pc in lay.point_cols.values()]
    extra_cols = list(ix.joint_cols) + list(ix.hinge_cols) + [ix.inflow_cols]
    allc = np.concatenate(cols + extra_cols)
    assert len(allc) == n and np.array_equal(np.sort(allc), np.arange(n))
    beam_rows = np.unique(np.concatenate([ix.elem_rows.ravel(), ix.identity_rows]))
    extra_rows = np.concatenate(list(ix.joint_rows) + list(ix.hinge_rows) + [ix.inflow_rows])
    assert len(np.unique(extra_rows)) == len(extra_rows)
    assert not set(extra_rows) & set(beam_rows)
    assert np.array_equal(np.sort(np.concatenate([beam_rows, extra_rows])), np.arange(n))
    assert len(beam_rows) == ix.n_beam_unknowns
    # every equilibrium row of a point is one of its elements' rows
    for lay in ix.beams:
        assert set(lay.eq_rows.ravel()) <= set(lay.elem_rows.ravel())


@pytest.mark.parametrize("name", list(_models()))
def test_plain_form_carries_the_named_packs(name):
    """``named`` (compiled) of the plain form gives back every field of the
    ``SystemPack`` with the very same array (same memory, shape and values),
    and the plain form holds only tuples and arrays (no named tuple: the
    dispatcher's cost of field names, assembly.py)."""
    system = _models()[name]
    pack, plain = system.pack, system.packed
    again = asm.named(plain)
    assert type(again).__name__ == "SystemPack"

    def check(a, b, where):
        if isinstance(a, tuple):
            assert type(b).__name__ == type(a).__name__ and a._fields == b._fields, where
            for f in a._fields:
                check(getattr(a, f), getattr(b, f), f"{where}.{f}")
        else:
            assert a.shape == b.shape and a.dtype == b.dtype, where
            assert a.size == 0 or np.shares_memory(a, b), where
            assert np.array_equal(a, b), where

    check(pack, again, "pack")

    def plain_only(v):
        if isinstance(v, tuple):
            return type(v) is tuple and all(plain_only(e) for e in v)
        return isinstance(v, np.ndarray)

    assert plain_only(plain)
    assert len(plain) == len(pack._fields)
