"""The compiled stepping path (issue 9): ``Integrator.run``, the extrapolating
predictor, the in-place LU refactorisation.

References: ``step()`` one call per step (the same equations, so run() must
reproduce it exactly); a tolerance-1e-12 solution of the same steps (Newton
error of the real-time settings bounded by their tolerance); SuperLU's own
factorisation of the same matrix (refactorised factors solve to round-off).
"""
import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from bearingless_ros.analyses.dynamics import IntegrationError, Integrator, TimeOptions
from bearingless_ros.analyses.sparse_lu import SparseLU, coo_to_permuted
from bearingless_ros.configuration.model_config import build_system, load_config
from bearingless_ros.mechanics.beam import PointLoad
from bearingless_ros.mechanics.system import Inputs

from testkit import ROOT

SMALL = ROOT / "test" / "data" / "small_rotor.yaml"
OMEGA, DT = 20.0, 1e-3


@pytest.fixture(scope="module")
def model():
    system, _, so = build_system(load_config(SMALL))
    base = Integrator.from_steady(system, Inputs(OMEGA), loads=[], static_options=so)
    return system, base


def _fresh(model, **opt):
    system, base = model
    return Integrator(system, base.x, base.xdot, base.q_ref, base.inputs, loads=[], options=TimeOptions(**opt))


def _tip(t):
    return 20.0 + 10.0 * np.sin(OMEGA * t) + 5.0 * np.sin(2 * OMEGA * t)


def test_run_equals_step_by_step(model):
    """60 steps with a 1P/2P tip force and a speed ramp: run() in batches of
    7 with per-step load values and speeds equals 60 step() calls with the
    same loads and speeds, bit for bit (one code path, one predictor
    history, one refresh rule)."""
    a = _fresh(model, tolerance=1e-9, convergence="predicted")
    b = _fresh(model, tolerance=1e-9, convergence="predicted")
    speeds = OMEGA + 0.02 * np.arange(1, 61)
    for k in range(60):
        t1 = (k + 1) * DT
        a.step(DT, Inputs(speeds[k]), [PointLoad("blade", 6, np.array([0.0, 0.0, _tip(t1)]))])
    k = 0
    loads = [PointLoad("blade", 6, np.zeros(3))]
    while k < 60:
        m = min(7, 60 - k)
        vals = np.zeros((m, 1, 6))
        vals[:, 0, 2] = _tip(DT * np.arange(k + 1, k + m + 1))
        b.run(DT, m, speeds[k:k + m], loads, load_values=vals)
        k += m
    assert a.t == pytest.approx(b.t, abs=1e-15)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.xdot, b.xdot)
    assert b.loads[0].force[2] == _tip(60 * DT)
    assert a.inputs.rotor_speed == b.inputs.rotor_speed == speeds[-1]


@pytest.mark.parametrize("opts, tol", [({"tolerance": 1e-8}, 1e-6),
                                        ({"tolerance": 1e-7, "convergence": "predicted"}, 1e-5),
                                        ({"tolerance": 1e-7, "convergence": "predicted", "predictor": "constant"},
                                         1e-5)])
def test_real_time_settings_converge_to_the_tight_solution(model, opts, tol):
    """After 200 steps of a 1P/2P tip force, the state of each setting equals
    the tolerance-1e-12 solution of the same steps within ``tol`` (scaled
    state, relative to its largest entry): the predictor and the reused
    matrix change how a step's iteration starts, not what it converges to."""
    system, _ = model
    ref = _fresh(model, tolerance=1e-12)
    it = _fresh(model, **opts)
    loads = [PointLoad("blade", 6, np.zeros(3))]
    vals = np.zeros((200, 1, 6))
    vals[:, 0, 2] = _tip(DT * np.arange(1, 201))
    ref.run(DT, 200, None, loads, load_values=vals)
    rep = it.run(DT, 200, None, loads, load_values=vals)
    xs, rs = it.x / system.col_scale, ref.x / system.col_scale
    assert np.abs(xs - rs).max() < tol * np.abs(rs).max()
    assert rep.substeps == 200 and rep.cutbacks == 0


def test_extrapolated_predictor_needs_fewer_corrections():
    """BO-105/BMR at 425 RPM, 1 deg steps, the 1P/2P tip force of
    bench/time_bench.py, real-time setting.  Reference: the constant-rate
    predictor on the same steps.  The extrapolated corrections leave a
    residual about 100x smaller, so fewer corrections are needed (measured
    1.06 against 1.40 per step over five revolutions, docs/performance.md;
    asserted: at least 15 % fewer over one revolution)."""
    omega = 44.506
    dt = 2 * np.pi / omega / 360
    system, _, so = build_system(load_config(ROOT / "config" / "bo105_bmr.yaml"))
    base = Integrator.from_steady(system, Inputs(omega), loads=[PointLoad("blade", 20, np.array([0, 0, 100.0]))],
                                  static_options=so)
    psi = omega * dt * np.arange(1, 721)
    vals = np.zeros((720, 1, 6))
    vals[:, 0, 2] = 100.0 + 60.0 * np.sin(psi) + 30.0 * np.sin(2 * psi)
    counts = {}
    for pred in ("extrapolated", "constant"):
        it = Integrator(system, base.x, base.xdot, base.q_ref, base.inputs, loads=base.loads,
                        options=TimeOptions(tolerance=1e-7, convergence="predicted", predictor=pred))
        it.run(dt, 360, None, base.loads, load_values=vals[:360])            # settle the matrix policy
        counts[pred] = it.run(dt, 360, None, base.loads, load_values=vals[360:]).iterations
    assert counts["extrapolated"] < 0.85 * counts["constant"], counts


def _refactored_solves_like_superlu(system, base, lu, rng, rate_shift):
    """Refactor ``lu`` in place for the Newton matrix at a perturbed state,
    rates and speed; its solve must leave the residual of SuperLU's own
    factorisation of that matrix (within 100 times, and below 1e-8)."""
    x2 = base.x + 1e-3 * rng.normal(size=system.n) * system.col_scale
    _, vx, vxd = system.residual(x2, base.xdot + rate_shift, Inputs(1.1 * OMEGA), base.q_ref, True)
    vx, vxd = vx.copy(), vxd.copy()
    A = system.csc(0.6 * vx + 2000.0 * vxd)
    coo_to_permuted(vx, vxd, 0.6, 2000.0, system._coo_to_csc, system._entry_scale, lu.b_from_a,
                    np.zeros(system.nnz), lu.b_data)
    assert lu.refactor(lu.b_data)
    b = rng.normal(size=system.n)
    mine = np.abs(A @ lu.solve(b) - b).max()
    theirs = np.abs(A @ splu(A).solve(b) - b).max()
    assert mine < 100 * max(theirs, 1e-14) and mine < 1e-8


def test_refactorisation_solves_like_superlu(model):
    """The Newton matrix at a perturbed state and speed, factored in place on
    the structure and pivot order of the first factorisation, solves
    A x = b to the same round-off as SuperLU's own factorisation of it."""
    system, base = model
    rng = np.random.default_rng(7)
    _, vx, vxd = system.residual(base.x, base.xdot, Inputs(OMEGA), base.q_ref, True)
    lu = SparseLU(system.csc(0.6 * vx + 2000.0 * vxd))
    _refactored_solves_like_superlu(system, base, lu, rng, 0.0)
    # the structure: too little room is reported (SparseLU then doubles it), enough gives the same
    from bearingless_ros.analyses.sparse_lu import _symbolic
    assert not _symbolic(*lu.b_pattern, 10)[4]
    big = _symbolic(*lu.b_pattern, 10 * lu.nnz + system.n)
    assert big[4] and all(np.array_equal(a, b) for a, b in zip(big[:4], (lu.arrays[0], lu.arrays[1],
                                                                          lu.arrays[3], lu.arrays[4])))
    # a factor that no longer has a usable pivot is reported, not used
    zero = np.zeros_like(lu.b_data)
    assert not lu.refactor(zero)


def test_failure_in_a_batch_keeps_the_good_steps(model):
    """A run whose 5th step cannot converge (a non-finite load target would be
    rejected upstream; here an absurd follower moment) raises IntegrationError
    at that step's start time and keeps the four good steps and their loads."""
    it = _fresh(model, tolerance=1e-9, max_cutbacks=1, max_iterations=4)
    vals = np.zeros((8, 1, 6))
    vals[:, 0, 2] = 10.0
    vals[4:, 0, 5] = 1e9                       # a tip moment far beyond anything the model can carry
    with pytest.raises(IntegrationError) as exc:
        it.run(DT, 8, None, [PointLoad("blade", 6, np.zeros(3), np.zeros(3), True)], load_values=vals)
    assert exc.value.time == pytest.approx(4 * DT, abs=1e-12)
    assert it.t == pytest.approx(4 * DT, abs=1e-12)
    assert np.all(np.isfinite(it.x))
    assert it.loads[0].force[2] == 10.0 and it.loads[0].moment[2] == 0.0


@pytest.mark.parametrize("config", [SMALL, ROOT / "config" / "bo105_bmr.yaml"])
def test_momenta_first_and_zero_free_factors_solve_exactly(config):
    """The integrator's factorisation (the sparsest of momenta eliminated
    first or not, COLAMD or minimum degree, the model's identically zero
    entries left out) solves the Newton matrix of another,
    perturbed state after in-place refactorisation to SuperLU's round-off,
    with fewer factor entries than ordering the whole pattern.  The support
    holds every entry that is nonzero at a fourth random state (reference:
    the assembled exact Jacobian there; outside it at most round-off, 1e-12
    of the largest scaled entry)."""
    system, _, so = build_system(load_config(config))
    base = Integrator.from_steady(system, Inputs(OMEGA), loads=[], static_options=so)
    rng = np.random.default_rng(11)
    keep = system.jacobian_support()
    assert 0 < keep.sum() < len(keep)
    # every entry nonzero somewhere else lies in the support (an entry outside it would be lost)
    x4 = rng.normal(scale=0.2, size=system.n)
    _, vx, vxd = system.residual(x4, rng.normal(size=system.n), Inputs(33.0), base.q_ref, True)
    for v in (vx, vxd):
        data = np.abs(np.bincount(system._coo_to_csc, weights=v, minlength=system.nnz) * system._entry_scale)
        assert data[~keep].max() <= 1e-12 * data.max()       # round-off of cancelling terms at most
    _, vx, vxd = system.residual(base.x, base.xdot, Inputs(OMEGA), base.q_ref, True)
    A0 = system.csc(0.6 * vx + 2000.0 * vxd)
    whole = SparseLU(A0)
    lu = SparseLU.sparsest(A0, first=system.momentum_pairs, keep=keep)
    assert lu.nnz < whole.nnz
    first = SparseLU(A0, first=system.momentum_pairs, keep=keep)
    rows, cols = system.momentum_pairs
    assert np.array_equal(first.arrays[7][rows], np.arange(len(rows)))     # pivots in the first positions
    assert np.array_equal(first.arrays[8][cols], np.arange(len(cols)))
    for f in (first, lu):
        x = f.solve(b0 := rng.normal(size=system.n))
        assert np.abs(A0 @ x - b0).max() < 1e-8
    _refactored_solves_like_superlu(system, base, lu, rng, 0.1)
    with pytest.raises(ValueError):
        SparseLU(A0, keep=keep[:-1])


def test_factors_in_the_orders_of_others():
    """``SparseLU.with_orders_of``: a matrix whose pattern has a few more
    entries than another's, factored in the other's row and column orders,
    solves it to round-off (reference: the residual A x - b, 1e-10 relative)
    with those orders; a pivot that is zero in that order raises (the
    integrator then orders anew); a matrix of another size is refused."""
    rng = np.random.default_rng(11)
    n = 60
    A = sp.random(n, n, density=0.05, random_state=4, format="csc") + sp.diags(4.0 + rng.uniform(size=n))
    A = A.tocsc()
    A.sort_indices()
    lu0 = SparseLU(A, permc_spec="MMD_AT_PLUS_A")
    lu0.ordering = (False, "MMD_AT_PLUS_A")
    extra = sp.csc_matrix((rng.normal(size=6), (rng.integers(0, n, 6), rng.integers(0, n, 6))), shape=(n, n))
    B = (A + extra).tocsc()
    B.sort_indices()
    lu = SparseLU.with_orders_of(B, lu0)
    assert all(np.array_equal(a, b) for a, b in zip(lu.arrays[7:9], lu0.arrays[7:9]))
    assert lu.ordering == lu0.ordering
    b = rng.normal(size=n)
    x = lu.solve(b)
    assert np.abs(B @ x - b).max() <= 1e-10 * np.abs(b).max()
    # the first pivot of that order made zero: raises
    r0 = int(np.flatnonzero(lu0.arrays[7] == 0)[0])
    c0 = int(np.flatnonzero(lu0.arrays[8] == 0)[0])
    Z = B.tolil()
    Z[r0, c0] = 0.0
    Z = Z.tocsc()
    Z.eliminate_zeros()
    Zc = Z.tocsr().tocsc()
    with pytest.raises(RuntimeError):
        SparseLU.with_orders_of(Zc, lu0)
    with pytest.raises(ValueError):
        SparseLU.with_orders_of(sp.identity(n + 1, format="csc"), lu0)


def test_block_inverse_of_the_momenta_is_exact():
    """``D^-1`` of a permuted block-diagonal matrix (the element momenta's
    6 x 6 blocks) from its dense blocks: ``D^-1 D = I`` to 1e-12
    (reference: the identity); a wider block than allowed or a singular
    one gives None (the Schur complement then solves with D as a whole)."""
    from bearingless_ros.analyses.sparse_lu import _block_inverse

    rng = np.random.default_rng(3)
    blocks = [rng.normal(size=(6, 6)) + 6 * np.eye(6) for _ in range(30)] + [rng.normal(size=(3, 3)) + 3 * np.eye(3)]
    D = sp.block_diag(blocks).tocsc()
    p = rng.permutation(D.shape[0])
    D = D[p][:, p].tocsc()
    Di = _block_inverse(D)
    assert Di is not None
    assert np.abs((Di @ D).toarray() - np.eye(D.shape[0])).max() < 1e-12
    assert _block_inverse(D, largest=5) is None
    S = D.tolil()
    S[p[0], :] = 0.0
    assert _block_inverse(S.tocsc()) is None


def test_a_new_follower_target_keeps_the_ordering():
    """A stack's first load on a new follower target changes the Jacobian's
    pattern (the load turns with its section): the integrator factors the
    new pattern once, in the row and column orders of the system's last
    factors (SparseLU built once with those orders: no ordering search, no
    Schur complement, no SuperLU call; the search cost 1.9 s per blade of
    the BO-105 in the node, a search in the kept ordering still ~16 ms), and
    the steps after it equal those of an integrator on a system that had the
    target (at zero) from its start, whose ordering was searched with the
    target's entries (1e-9 relative on the state; both meet the 1e-10
    tolerance)."""
    import bearingless_ros.analyses.dynamics as dyn

    system, _, so = build_system(load_config(ROOT / "config" / "bo105_bmr.yaml"))
    tip = system.beams[system.beam_index["blade"]].n_elements
    start = [PointLoad("blade", tip, np.array([0.0, 0.0, 100.0]))]
    new = start + [PointLoad("flexbeam_1", 6, np.array([0.0, 0.0, 20.0]), follower=True)]
    opts = TimeOptions(tolerance=1e-10)
    base = Integrator.from_steady(system, Inputs(OMEGA), loads=start, static_options=so)
    it = Integrator(system, base.x, base.xdot, base.q_ref, base.inputs, loads=start, options=opts)
    it.run(DT, 3)
    version, ordering, last, _ = dyn._ORDERINGS[system]
    old_orders = [a.copy() for a in last.arrays[7:9]]
    built = []
    init = SparseLU.__init__

    def counting(self, *a, **k):
        built.append(k.get("orders"))
        init(self, *a, **k)

    SparseLU.__init__ = counting
    try:
        it.run(DT, 5, loads=new)
    finally:
        SparseLU.__init__ = init
    assert system.pattern_version != version               # the target did change the pattern
    assert len(built) == it.last_report.factorizations == 1 and built[0] is not None, built
    assert all(np.array_equal(a, b) for a, b in zip(built[0][:2], old_orders))
    now = dyn._ORDERINGS[system]
    assert now[0] == system.pattern_version and now[1] == ordering and now[2] is it._cache.lu
    assert now[2].nnz <= 1.1 * now[3]
    # the same steps by an integrator on a system that had the target (at zero) from the start: its
    # ordering was searched on the pattern with the target's entries
    ref_sys, _, _ = build_system(load_config(ROOT / "config" / "bo105_bmr.yaml"))
    zero = start + [PointLoad("flexbeam_1", 6, np.zeros(3), follower=True)]
    ref = Integrator(ref_sys, base.x, base.xdot, base.q_ref, base.inputs, loads=zero, options=opts)
    ref.run(DT, 3)
    ref.run(DT, 5, loads=new)
    assert np.abs(it.x - ref.x).max() <= 1e-9 * np.abs(ref.x).max()


def test_the_runner_counts_its_residuals_and_solves(model):
    """The compiled runner counts its residual evaluations and triangular
    solves (``_state[5:7]``, bench/time_bench.py's cost split): at least one
    residual per step, one solve per Newton correction, and only counting:
    the steps equal those of a runner whose counters started elsewhere."""
    a = _fresh(model, tolerance=1e-8, convergence="predicted")
    b = _fresh(model, tolerance=1e-8, convergence="predicted")
    b._state[5:7] = 1000.0
    rep = a.run(DT, 30, load_values=None)
    b.run(DT, 30)
    assert a._state[5] >= 30 and a._state[6] == rep.iterations
    assert b._state[5] - 1000.0 == a._state[5] and b._state[6] - 1000.0 == a._state[6]
    assert np.array_equal(a.x, b.x)


def test_chart_angle_is_the_largest_rotation_of_any_chart(model):
    """``chart_angle`` (checked before every run): 4 arctan(|p| / 4) of the
    largest rotation parameter vector, as np.linalg.norm forms it."""
    from bearingless_ros.analyses.static import chart_angle
    system, base = model
    rng = np.random.default_rng(3)
    cols = system.rotation_columns()
    for scale in (1e-9, 1e-2, 1.0, 30.0):
        x = base.x + scale * rng.normal(size=system.n)
        want = float(4.0 * np.arctan(np.linalg.norm(x[cols], axis=1).max() / 4.0))
        assert chart_angle(system, x) == want


def test_dead_loads_on_one_point_add_up(model):
    """Two dead loads on one point act as their sum, also when only their
    values are written (``set_point_load_values``, the per-step path: one
    load per point is written directly, several are summed)."""
    from bearingless_ros.mechanics.beam import PointRef
    system, base = model
    rows = system.indices.point_rows(PointRef("blade", 3))[:3]
    targets = (("blade", 3, False), ("blade", 3, False))
    for values in (np.array([[0.25, 2.0, 1.0, 0, 0, 0], [0.75, 0.0, 2.0, 0, 0, 0]]),
                   np.array([[1.0, 1.0, 1.0, 0, 0, 0], [0.0, 1.0, 2.0, 0, 0, 0]])):
        system.set_point_load_values(targets, values)
        assert np.array_equal(system.pack.point_loads.dead[rows], [1.0, 2.0, 3.0])
    system.set_point_load_values(targets[:1], np.array([[1.0, 2.0, 3.0, 0, 0, 0]]))
    system.set_point_load_values(targets[:1], np.array([[3.0, 2.0, 1.0, 0, 0, 0]]))
    assert np.array_equal(system.pack.point_loads.dead[rows], [3.0, 2.0, 1.0])
    system.set_point_loads([])


def test_charts_within_is_chart_angle_against_a_bound(model):
    """``charts_within`` (the check before every run, first on the bound
    max |p_i| <= |p|) decides exactly as ``chart_angle(x) <= angle`` for
    states on both sides of the angle."""
    from bearingless_ros.analyses.static import chart_angle, charts_within
    system, base = model
    rng = np.random.default_rng(5)
    seen = set()
    for scale in (1e-6, 0.05, 0.3, 1.0, 3.0):
        for _ in range(20):
            x = base.x + scale * rng.normal(size=system.n)
            for angle in (0.1, 1.0, 2.356194490192345, chart_angle(system, x)):
                want = chart_angle(system, x) <= angle
                assert charts_within(system, x, angle) == want
                seen.add(want)
    assert seen == {True, False}


def test_inputs_after_a_run_are_those_of_its_last_step(model):
    """``inputs`` after a run (made from its last boundary row when read):
    the speed and controls of the last step and the integrated azimuth,
    the same as an ``Inputs`` built from them; a next run starts from them."""
    integ = _fresh(model, tolerance=1e-9, convergence="predicted")
    speeds = OMEGA + 0.1 * np.arange(1, 6)
    controls = np.tile([0.02, 0.01, -0.01], (5, 1)) * np.arange(1, 6)[:, None]
    integ.run(DT, 5, speeds, controls=controls)
    want = Inputs(rotor_speed=speeds[-1], collective=controls[-1, 0], cyclic_cos=controls[-1, 1],
                  cyclic_sin=controls[-1, 2], azimuth=integ.azimuth)
    assert integ.inputs == want
    assert integ.azimuth == pytest.approx(DT * (0.5 * OMEGA + speeds[:-1].sum() + 0.5 * speeds[-1]), rel=1e-14)
    integ.step(DT)                                   # held: the same speed and controls
    assert integ.inputs.rotor_speed == speeds[-1] and integ.inputs.collective == controls[-1, 0]


def test_written_load_values_are_copied(model):
    """``set_point_load_values`` keeps its own copy: a caller reusing its
    array does not change the loads the model holds."""
    from bearingless_ros.mechanics.beam import PointRef
    system, _ = model
    rows = system.indices.point_rows(PointRef("blade", 3))[:3]
    values = np.array([[1.0, 2.0, 3.0, 0, 0, 0]])
    system.set_point_load_values((("blade", 3, False),), values)
    values[:] = 7.0
    assert np.array_equal(system.pack.point_loads.dead[rows], [1.0, 2.0, 3.0])
    assert np.array_equal(system.point_loads[0].force, [1.0, 2.0, 3.0])
    system.set_point_loads([])
