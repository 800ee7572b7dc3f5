"""Structural damping and axial spring-dampers (issue 12, first slice).

References and tolerances are stated per test.  Beams are unit-free unless
stated (L = 1 m, EI = 1 N m^2, mu = 1 kg/m).
"""
import numpy as np
import pytest

from bearingless_ros.analyses.dynamics import Integrator, TimeOptions
from bearingless_ros.analyses.energy import (damper_dissipation, mechanical_energy,
                                              structural_dissipation)
from bearingless_ros.analyses.modal import modal_analysis
from bearingless_ros.analyses.static import solve_static
from bearingless_ros.configuration.model_config import build_system, load_config
from bearingless_ros.mechanics.beam import PointLoad
from bearingless_ros.mechanics.connections import Damper, Joint, PointRef
from bearingless_ros.mechanics.system import Inputs, StructuralSystem

from testkit import ROOT, straight_beam

SECTION = dict(EA=1e6, GA=1e6, EI=1.0, EI_lag=3.0, GJ=1.0, mass=1.0, i22=1e-4, i33=1e-4)


def _cantilever(mu=0.0, N=20):
    b = straight_beam(elements=N, **SECTION)
    b.damping = mu
    return StructuralSystem([b], [Joint("hub/beam", PointRef("beam", 0), role="hub")])


def _modes(system, n=3, omega=0.0):
    return modal_analysis(system, solve_static(system, Inputs(rotor_speed=omega)), n_modes=n).modes


@pytest.mark.validation
def test_cantilever_modal_damping_ratio_is_mu_omega_over_two():
    """Uniform cantilever (flap EI = 1, lag EI = 3, 20 elements), scalar
    mu = 2e-3 s: Kelvin-Voigt stiffness-proportional damping,
    M q'' + mu K q' + K q = 0, gives zeta_i = mu omega_i / 2 with omega_i the
    undamped natural frequency (Clough & Penzien, Dynamics of Structures,
    Sec. 12-5; BeamDyn theory manual): within 2 % for modes 1-3 (flap 1,
    lag 1, flap 2), natural frequency |s| unchanged within 1e-6.  The
    element's Kelvin-Voigt law is exact, so the agreement is also checked to
    1e-8."""
    mu = 2e-3
    und = _modes(_cantilever(0.0))
    dmp = _modes(_cantilever(mu))
    assert [m.kind for m in dmp] == [m.kind for m in und] == ["flap", "lag", "flap"]
    for m0, m1 in zip(und, dmp):
        w0 = 2 * np.pi * m0.natural_frequency_hz
        assert abs(m0.damping_ratio) < 1e-8
        assert m1.natural_frequency_hz == pytest.approx(m0.natural_frequency_hz, rel=1e-6)
        assert m1.damping_ratio == pytest.approx(mu * w0 / 2, rel=0.02), m1.kind
        # the linearised mixed form is exactly M q'' + mu K q' + K q (element.py)
        assert m1.damping_ratio == pytest.approx(mu * w0 / 2, rel=1e-8), m1.kind


@pytest.mark.validation
def test_per_component_damping_acts_on_its_strain_only():
    """mu as a 6-vector, only on kappa_2 (flap bending): flap modes get
    zeta = mu_2 omega / 2 (2 %), the lag mode (kappa_3) stays undamped
    (|zeta| < 1e-6): BeamDyn's per-component mu."""
    mu2 = 3e-3
    und = _modes(_cantilever(0.0))
    dmp = _modes(_cantilever(np.array([0.0, 0.0, 0.0, 0.0, mu2, 0.0])))
    for m0, m1 in zip(und, dmp):
        w0 = 2 * np.pi * m0.natural_frequency_hz
        if m1.kind == "flap":
            assert m1.damping_ratio == pytest.approx(mu2 * w0 / 2, rel=0.02)
        else:
            assert abs(m1.damping_ratio) < 1e-6


def _peaks(t, y):
    """Times and values of the local maxima of y (parabolic interpolation)."""
    k = np.where((y[1:-1] > y[:-2]) & (y[1:-1] >= y[2:]))[0] + 1
    a, b, c = y[k - 1], y[k], y[k + 1]
    p = 0.5 * (a - c) / (a - 2 * b + c)
    dt = t[1] - t[0]
    return t[k] + p * dt, b - 0.25 * (a - c) * p


def _release(system, point, P, dt, steps, tau, rho=1.0):
    """Static deflection under a point force P (a PointLoad target), released
    by a cosine ramp over tau (consistent start); yields each step."""
    beam, pt = point
    system.set_point_loads([PointLoad(beam, pt, P)])
    sol = solve_static(system)
    integ = Integrator(system, sol.x, np.zeros(system.n), sol.q_ref, loads=[PointLoad(beam, pt, P)],
                       options=TimeOptions(rho_inf=rho, tolerance=1e-11))
    for k in range(steps):
        t = (k + 1) * dt
        w = 0.5 * (1.0 + np.cos(np.pi * min(t, tau) / tau))
        integ.step(dt, loads=[PointLoad(beam, pt, w * P)])
        yield k, integ


@pytest.mark.validation
def test_cantilever_free_decay_log_decrement_matches_modal_damping():
    """Damped cantilever (mu = 0.0114 s, zeta_1 ~ 2 %) released from a static
    tip deflection of 1e-4 L (linear): the logarithmic decrement delta of the
    tip flap peaks over 8 periods, zeta = delta / sqrt(4 pi^2 + delta^2),
    equals the modal damping ratio of flap mode 1 within 3 %.  Implicit
    midpoint (rho_inf = 1, no numerical damping), 100 steps per period; the
    first two periods (higher modes, damped ~ omega) are skipped."""
    system = _cantilever(0.0114)
    mode = _modes(system, n=1)[0]
    T = 1.0 / mode.frequency_hz
    dt = T / 100
    col = system.layout("beam").point_cols[20][2]
    t, w = [], []
    for k, integ in _release(system, ("beam", 20), np.array([0.0, 0.0, 3e-4]), dt, 1100, T / 2):
        t.append(integ.t)
        w.append(integ.x[col])
    t, w = np.array(t), np.array(w)
    tp, yp = _peaks(t, w)
    sel = tp > 2 * T
    tp, yp = tp[sel], yp[sel]
    assert len(yp) >= 8
    delta = np.log(yp[0] / yp[-1]) / (len(yp) - 1)
    zeta = delta / np.sqrt(4 * np.pi ** 2 + delta ** 2)
    assert mode.damping_ratio > 0.015
    assert zeta == pytest.approx(mode.damping_ratio, rel=0.03)
    # the period between peaks is the damped one
    assert np.mean(np.diff(tp)) == pytest.approx(T, rel=5e-3)


def _mass_on_damper(K=100.0, c=2.0):
    """A rigid 1 kg bar (0.1 m, 10 kg/m) guided along hub x (a joint fixes
    y, z and the rotations of its start point), tied to the hub point
    (-1, 0, 0) by an axial spring-damper: a single-DOF oscillator."""
    b = straight_beam("mass", length=0.1, elements=2, EI=1e6, EA=1e8, GA=1e8, GJ=1e6, mass=10.0,
                      i22=1e-4, i33=1e-4)
    guide = Joint("guide", PointRef("mass", 0), None, axes=np.eye(3)[[1, 2]], rotation=True, role="support")
    d = Damper("spring", PointRef("mass", 0), None, stiffness=K, damping=c, hub_point=np.array([-1.0, 0.0, 0.0]))
    return StructuralSystem([b], [guide], dampers=[d])


@pytest.mark.validation
def test_point_mass_on_spring_damper_matches_the_analytic_oscillator():
    """m x'' + c x' + K x = 0 with m = 1 kg, K = 100 N/m, c = 2 N s/m:
    omega_n = 10 rad/s, zeta = c / (2 sqrt(K m)) = 0.1, omega_d = omega_n
    sqrt(1 - zeta^2).  Modal eigenvalue s = -zeta omega_n + i omega_d within
    1e-5 (the bar's axial flexibility is ~1e-8).  Free decay after a ramp
    release from x = 1 cm (200 steps per period, rho_inf = 1): period between
    peaks = 2 pi / omega_d within 0.2 %, peak ratio exp(-zeta omega_n T_d)
    within 0.5 %, and the energy lost equals the integral of c v^2 (the
    damper's dissipation) within 0.1 %."""
    K, c, m = 100.0, 2.0, 1.0
    wn = np.sqrt(K / m)
    z = c / (2 * np.sqrt(K * m))
    wd = wn * np.sqrt(1 - z ** 2)
    system = _mass_on_damper(K, c)
    mode = _modes(system, n=1)[0]
    assert mode.eigenvalue.real == pytest.approx(-z * wn, rel=1e-5)
    assert mode.eigenvalue.imag == pytest.approx(wd, rel=1e-5)
    Td = 2 * np.pi / wd
    dt = Td / 200
    col = system.point_columns(PointRef("mass", 0))[0]
    t, x, E, Pd = [], [], [], []
    for k, integ in _release(system, ("mass", 0), np.array([-1.0, 0.0, 0.0]), dt, 800, Td / 4):
        t.append(integ.t)
        x.append(integ.x[col])
        if integ.t >= Td / 4 - 1e-12:
            E.append(mechanical_energy(system, integ.x))
            Pd.append(damper_dissipation(system, integ.x, integ.xdot))
    tp, yp = _peaks(np.array(t), np.array(x))
    sel = tp > Td / 4
    tp, yp = tp[sel], yp[sel]
    assert len(yp) >= 3
    assert np.mean(np.diff(tp)) == pytest.approx(Td, rel=2e-3)
    assert np.mean(yp[1:] / yp[:-1]) == pytest.approx(np.exp(-z * wn * Td), rel=5e-3)
    lost = E[0] - E[-1]
    assert lost > 0.9 * E[0]
    assert lost == pytest.approx(np.trapezoid(Pd, dx=dt), rel=1e-3)
    s, v, f = system.damper_states(integ.x, integ.xdot)["spring"]
    assert f == pytest.approx(K * s + c * v, rel=1e-12)


@pytest.mark.validation
def test_structural_damping_dissipation_balances_the_energy_lost():
    """The damped cantilever's mechanical energy lost after release equals
    the time integral of the structural dissipation Delta L eps_dot . D K
    eps_dot (element.py, F3) within 0.5 % (200 steps per period, midpoint
    rule): the damping term is the one the dissipation formula says."""
    system = _cantilever(0.0114, N=10)
    T = 1.0 / _modes(system, n=1)[0].frequency_hz
    dt = T / 200
    E, Pd = [], []
    for k, integ in _release(system, ("beam", 10), np.array([0.0, 0.0, 3e-3]), dt, 600, T / 2):
        if integ.t >= T / 2 - 1e-12:
            E.append(mechanical_energy(system, integ.x))
            Pd.append(structural_dissipation(system, integ.xdot))
    lost = E[0] - E[-1]
    assert lost > 0.2 * E[0]
    assert lost == pytest.approx(np.trapezoid(Pd, dx=dt), rel=5e-3)


def test_zero_damping_reproduces_the_undamped_model():
    """mu = 0 (default and an explicit zero 6-vector) and no dampers: the
    assembled residual and Jacobian products J_x v, J_xdot v of the
    test_system model (joints, snubber, follower loads, gravity, rotation,
    random state and rates) equal those stored from the code before damping
    existed (main a2df915, test/data/undamped_system_reference.npz) within
    1e-12 of their largest entry."""
    from test_system import _model
    ref = np.load(ROOT / "test" / "data" / "undamped_system_reference.npz")
    for zero in (None, np.zeros(6)):
        sys_ = _model()
        if zero is not None:
            for b in sys_.beams:
                b.damping = zero
            sys_ = StructuralSystem(sys_.beams, sys_.joints, sys_.snubbers, sys_.point_loads,
                                    gravity=sys_.gravity)
        r, vx, vxd = sys_.residual(ref["x"], ref["xdot"], Inputs(rotor_speed=3.0, load_factor=0.7), ref["q"], True)
        for got, want in ((r, ref["residual"]), (sys_.csc(vx.copy(), scaled=False) @ ref["v"], ref["jx_v"]),
                          (sys_.csc(vxd.copy(), scaled=False) @ ref["v"], ref["jxd_v"])):
            assert np.abs(got - want).max() <= 1e-12 * np.abs(want).max()


LAG_DAMPER = {"name": "lag_damper", "point_a": {"beam": "blade", "at": "start"}, "hub_point": [0.6, 0.3, 0.0]}


def _bo105_model(tmp_path, dampers):
    """The BO-105/BMR model file without air loads (the undamped modes the
    perturbation starts from) and with the given `dampers` list."""
    import yaml
    m = {"extends": str(ROOT / "config" / "bo105_bmr.yaml"), "aerodynamics": {"enabled": False},
         "dampers": dampers}
    p = tmp_path / f"bo105_{len(dampers)}_dampers.yaml"
    p.write_text(yaml.safe_dump(m))
    return build_system(load_config(p))


def _bo105_with_lag_damper(tmp_path, c):
    system, _, options = _bo105_model(tmp_path, [{**LAG_DAMPER, "damping": float(c)}])
    return system, solve_static(system, Inputs(rotor_speed=44.506), options)


def _damping_matrix_by_hand(system, sol, dampers):
    """The damping matrix (n, n) that linear axial dampers add at the state
    ``sol`` with zero rates, built from the model-file entries ``dampers``
    (``damping`` c, ``point_a``, ``point_b`` or ``hub_point``; points at a
    beam's start or end): each pulls its point a with the external force
    c n n^T (v_b - v_a), n the unit vector from the deformed point a to
    the deformed point b (or the hub point, v_b = 0), and pushes b with the
    opposite; so d r / d xdot gets -c n n^T on (a, a) and (b, b) and
    +c n n^T on (a, b) and (b, a), in the points' force rows and velocity
    columns, times the sign with which an external force enters the
    residual (read here from a point load on point a of the first damper)."""
    def point(ref):
        beam = ref["beam"]
        k = 0 if ref["at"] == "start" else system.layout(beam).beam.n_elements
        return (system.layout(beam).eq_rows[k][0:3], system.point_columns(PointRef(beam, k))[0:3],
                sol.beams[beam].points[k], PointRef(beam, k))     # deformed point, hub frame (azimuth 0)

    xd = np.zeros(system.n)
    r0 = system.residual(sol.x, xd, sol.inputs, sol.q_ref)[0]
    loads = list(system.point_loads)
    rows, _, _, ref = point(dampers[0]["point_a"])
    F = np.array([1.0, -2.0, 0.5])
    system.set_point_loads(loads + [PointLoad(ref.beam, ref.point, F)])
    sign = (system.residual(sol.x, xd, sol.inputs, sol.q_ref)[0] - r0)[rows] / F
    system.set_point_loads(loads)
    assert np.allclose(sign, sign[0], rtol=0, atol=1e-12) and abs(abs(sign[0]) - 1.0) < 1e-12
    D = np.zeros((system.n, system.n))
    for d in dampers:
        a = point(d["point_a"])
        b = point(d["point_b"]) if "point_b" in d else None
        x_b = np.asarray(d["hub_point"], dtype=float) if b is None else b[2]
        n = (x_b - a[2]) / np.linalg.norm(x_b - a[2])
        cnn = sign[0] * d["damping"] * np.outer(n, n)
        D[np.ix_(a[0], a[1])] -= cnn
        if b is not None:
            D[np.ix_(a[0], b[1])] += cnn
            D[np.ix_(b[0], a[1])] += cnn
            D[np.ix_(b[0], b[1])] -= cnn
    return D


@pytest.mark.validation
def test_bo105_lag_damper_raises_the_lag_mode_damping_as_perturbation_theory_predicts(tmp_path):
    """BO-105/BMR at 425 RPM with an axial lag damper from the clevis (blade
    root) to a hub point 0.3 m ahead and 0.3 m inboard.  The lag mode's
    damping ratio rises monotonically with c (0, 1000, 5000 N s/m), the other
    modes stay undamped (zeta < 1e-6 at c = 0), and at c = 1000 N s/m it equals
    the first-order eigenvalue perturbation of the undamped mode,
    ds/dc = -s psi^H (dJ_xdot/dc) phi / (psi^H J_xdot phi) (psi, phi the
    left/right eigenvectors; e.g. Lancaster, Lambda-matrices, Sec. 7.9),
    within 1 %, with dJ_xdot/dc = -n n^T at the blade root built by hand
    (``_damping_matrix_by_hand``), not taken from the model."""
    import scipy.sparse.linalg as spla
    zeta = {}
    for c in (0.0, 1000.0, 5000.0):
        system, sol = _bo105_with_lag_damper(tmp_path, c)
        modes = modal_analysis(system, sol, n_modes=3).modes
        lag = [m for m in modes if m.kind == "lag"][0]
        zeta[c] = lag.damping_ratio
        if c == 0.0:
            assert all(abs(m.damping_ratio) < 1e-6 for m in modes)
            s, phi, base = lag.eigenvalue, lag.vector, (system, sol)
    assert zeta[0.0] < zeta[1000.0] < zeta[5000.0]
    assert zeta[5000.0] > 0.005
    system, sol = base
    xd = np.zeros(system.n)
    _, vx, vxd = system.residual(sol.x, xd, sol.inputs, sol.q_ref, True)
    A = system.csc(vx.copy(), scaled=False)
    B = system.csc(vxd.copy(), scaled=False)
    dB = _damping_matrix_by_hand(system, sol, [{**LAG_DAMPER, "damping": 1.0}])
    lu = spla.splu((A + s * B).conj().T.tocsc().astype(complex))
    psi = np.random.default_rng(7).normal(size=system.n).astype(complex)
    for _ in range(3):                       # inverse iteration: the left null vector
        psi = lu.solve(psi)
        psi /= np.linalg.norm(psi)
    ds_dc = -s * (psi.conj() @ (dB @ phi)) / (psi.conj() @ (B @ phi))
    assert zeta[1000.0] == pytest.approx(-ds_dc.real / abs(s) * 1000.0, rel=0.01)


def test_damper_damping_matrix_is_c_n_n_transpose_at_its_points(tmp_path):
    """Two linear dampers in the BO-105/BMR model file (the lag damper from
    the blade root to the hub point (0.6, 0.3, 0) m, c = 1000 N s/m; one
    from the torque tube's inboard end to the flexbeam_1 tip, c = 300 N s/m;
    no springs), at the static state at 425 RPM with zero rates: the damping
    matrix d r / d xdot of the model with the dampers minus that of the
    model without them is the hand matrix of ``_damping_matrix_by_hand``
    (c n n^T blocks at the deformed points, zero everywhere else), to 1e-12
    of c.  No tension (K = 0, no rate): residual and d r / d x unchanged
    (exactly)."""
    dampers = [{**LAG_DAMPER, "damping": 1000.0},
               {"name": "tube_damper", "point_a": {"beam": "torque_tube", "at": "start"},
                "point_b": {"beam": "flexbeam_1", "at": "end"}, "damping": 300.0}]
    plain, _, options = _bo105_model(tmp_path, [])
    damped, _, _ = _bo105_model(tmp_path, dampers)
    sol = solve_static(plain, Inputs(rotor_speed=44.506), options)
    assert sol.report.converged and damped.n == plain.n
    xd = np.zeros(plain.n)

    def jacobians(system):
        r, vx, vxd = system.residual(sol.x, xd, sol.inputs, sol.q_ref, True)
        return r, system.csc(vx.copy(), scaled=False).toarray(), system.csc(vxd.copy(), scaled=False).toarray()

    r0, Jx0, Jd0 = jacobians(plain)
    r1, Jx1, Jd1 = jacobians(damped)
    assert np.array_equal(r1, r0) and np.array_equal(Jx1, Jx0)
    D = _damping_matrix_by_hand(plain, sol, dampers)
    tt, fb = sol.beams["torque_tube"].points[0], sol.beams["flexbeam_1"].points[-1]
    assert abs((fb - tt)[2]) > 1e-3 * np.linalg.norm(fb - tt)   # the deformed line is not the undeformed one
    assert np.abs((Jd1 - Jd0) - D).max() < 1e-12 * 1000.0, np.abs((Jd1 - Jd0) - D).max()


@pytest.mark.validation
def test_hinged_blade_with_lag_damper_has_the_hand_damping_ratio(tmp_path):
    """A model file: a practically rigid uniform blade (L = 1 m, mu = 2 kg/m,
    rotary inertia i = 1e-4 kg m about every section axis, 40 elements) on
    a lag hinge to the hub (axis z, torsional spring k_theta = 3 N m/rad),
    and a lag damper (K = 50 N/m, c = 4 N s/m) from the blade point at
    arm a = 0.5 m to the hub point (a, -0.4, 0): its line is normal to the
    arm, so a lag angle theta strokes it by a theta.  One degree of freedom,
    I theta'' + c a^2 theta' + (k_theta + K a^2) theta = 0: omega_n =
    sqrt(k / I), zeta = c a^2 / (2 sqrt(k I)), eigenvalue -zeta omega_n +
    i omega_n sqrt(1 - zeta^2).  I = mu L^3 / 3 + i L for the continuous
    blade (within 5e-4: the elements' one-point rule gives the midpoint sum
    of mu r^2, which is mu L d^2 / 12 smaller, d = L / 40); with that
    correction the modal eigenvalue agrees within 1e-5 (the blade's bending
    flexibility, (omega_n / omega_bending)^2 ~ 1e-7)."""
    import yaml
    L, N, mu, i_r = 1.0, 40, 2.0, 1e-4
    k_theta, K, c, a = 3.0, 50.0, 4.0, 0.5
    rigid = 1e10
    m = {"name": "hinged", "beams": [{
        "name": "blade", "geometry": {"keypoints": [[0.0, 0.0, 0.0], [L, 0.0, 0.0]], "elements": N},
        "section": {"EA": rigid, "GA2": rigid, "GA3": rigid, "GJ": 1e6, "EI_flap": 1e6, "EI_lag": 1e6,
                    "mass_per_length": mu, "i11": 2 * i_r, "i22": i_r, "i33": i_r},
        "start": "free"}],
        "hinges": [{"name": "lag_hinge", "slave": {"beam": "blade", "at": "start"}, "axis": [0, 0, 1],
                    "stiffness": k_theta}],
        "dampers": [{"name": "lag_damper", "point_a": {"beam": "blade", "s": a}, "hub_point": [a, -0.4, 0.0],
                     "stiffness": K, "damping": c}]}
    p = tmp_path / "hinged.yaml"
    p.write_text(yaml.safe_dump(m))
    system, inputs, options = build_system(load_config(p))
    sol = solve_static(system, inputs, options)
    mode = modal_analysis(system, sol, n_modes=1).modes[0]
    k = k_theta + K * a ** 2
    for I, rel in ((mu * L ** 3 / 3 + i_r * L, 5e-4), (mu * L ** 3 / 3 + i_r * L - mu * L * (L / N) ** 2 / 12, 1e-5)):
        wn = np.sqrt(k / I)
        zeta = c * a ** 2 / (2 * np.sqrt(k * I))
        assert mode.damping_ratio == pytest.approx(zeta, rel=rel)
        assert mode.eigenvalue.real == pytest.approx(-zeta * wn, rel=rel)
        assert mode.eigenvalue.imag == pytest.approx(wn * np.sqrt(1 - zeta ** 2), rel=rel)
    assert zeta > 0.15
