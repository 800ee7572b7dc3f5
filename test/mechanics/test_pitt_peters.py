"""Pitt-Peters dynamic inflow (issue 13; mechanics/aerodynamics.py): three
inflow states solved with the structure in every analysis.

References: D. M. Pitt & D. A. Peters, "Theoretical prediction of
dynamic-inflow derivatives", Vertica 5 (1981) (apparent mass M, wake-skew
matrix L, the longitudinal gradient 15 pi/32 tan(chi/2)); D. A. Peters &
N. HaQuang, "Dynamic inflow for practical applications", JAHS 33 (1988)
(mass-flow parameters V_T, V); W. Johnson, *Rotorcraft Aeromechanics* (2013)
Sec. 11.3; blade-element thrust derivative dC_T/dlambda = -sigma a / 4 of an
untwisted blade (Johnson, *Helicopter Theory*, Sec. 2.4).  States are in m/s
(``v = Omega R lambda``), loads ``c = (T, M_s / R, M_c / R) / (rho A)``.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from testkit import assert_jacobians_match_fd
from test_aerodynamics import CHORD, OMEGA, R, RHO, SLOPE, _aero, _clamped_blade

from bearingless_ros.analyses.dynamics import Integrator, TimeOptions
from bearingless_ros.analyses.modal import modal_analysis
from bearingless_ros.analyses.static import solve_static
from bearingless_ros.mechanics.system import Inputs

THETA0 = math.radians(8.0)
BLADES = 4
SIGMA = BLADES * CHORD / (math.pi * R)
# Pitt & Peters' apparent mass (written here, not imported, so that the tests check the kernel's)
PITT_PETERS_MASS = (8 / (3 * math.pi), 16 / (45 * math.pi), 16 / (45 * math.pi))


def _pp(theta=THETA0, moments="none", **kw):
    return dataclasses.replace(_aero(theta, **kw), inflow="pitt_peters", inflow_moments=moments)


def _reference_gain(vxy, vz, v0, eps, beta):
    """L (shaft-frame order 0, s, c) written out from Pitt & Peters /
    Peters & HaQuang in wind axes (psi_w from downstream, at shaft azimuth
    ``beta``), with the moments as thrust first moments, independently of
    the kernel: lambda_t = V_z + v_0, and chi with the module's small
    velocity eps in V_T: cos chi = lambda_t / V_T, tan(chi/2) = V_xy / (V_T +
    lambda_t) (at eps = 0 these are chi = atan2(V_xy, lambda_t))."""
    lam = vz + v0
    vt = math.sqrt(vxy ** 2 + lam ** 2 + eps ** 2)
    vm = (vxy ** 2 + eps ** 2 + lam * (lam + v0)) / vt
    cos_chi = lam / vt
    x = vxy / (vt + lam)
    k = 15 * math.pi / 64 * x
    lw = np.array([[0.5, 0.0, -k], [0.0, 4 / (1 + cos_chi), 0.0],
                   [k, 0.0, 4 * cos_chi / (1 + cos_chi)]])
    cb, sb = math.cos(beta), math.sin(beta)
    # wind components from shaft ones: s_w = s cos b - c sin b, c_w = c cos b + s sin b
    P = np.array([[1.0, 0, 0], [0, cb, -sb], [0, sb, cb]])
    return P.T @ lw @ P @ np.diag([1 / vt, 1 / vm, 1 / vm])


def _block_fd(sys_, x, xd, inp, q, rows, cols, eps=1e-6):
    """Largest relative error of the exact d r/d x and d r/d xdot in the
    ``rows`` x all and all x ``cols`` blocks against central differences,
    each block relative to its own largest entry."""
    _, vx, vxd = sys_.residual(x, xd, inp, q, True)
    Jx = sys_.csc(vx.copy(), scaled=False).toarray()
    Jxd = sys_.csc(vxd.copy(), scaled=False).toarray()
    fdx, fdxd = np.zeros_like(Jx), np.zeros_like(Jx)
    for c in range(sys_.n):
        e = np.zeros(sys_.n)
        e[c] = eps
        fdx[:, c] = (sys_.residual(x + e, xd, inp, q)[0] - sys_.residual(x - e, xd, inp, q)[0]) / (2 * eps)
        fdxd[:, c] = (sys_.residual(x, xd + e, inp, q)[0] - sys_.residual(x, xd - e, inp, q)[0]) / (2 * eps)
    err = 0.0
    for sl in ((rows, slice(None)), (slice(None), cols)):
        for J, F in ((Jx, fdx), (Jxd, fdxd)):
            scale = max(np.abs(J[sl]).max(), np.abs(F[sl]).max())
            if scale > 0:
                err = max(err, np.abs(J[sl] - F[sl]).max() / scale)
    return err, Jx, Jxd


# ----------------------------------------------------------------- Jacobian
@pytest.mark.parametrize("moments,tip", [("none", False), ("single_blade", True)])
def test_pitt_peters_jacobian_matches_finite_differences(rng, moments, tip):
    """d r/d x and d r/d xdot of a 4-element blade with Pitt-Peters inflow at
    a random state and rates (states v_0, v_s, v_c = 8, 1.5, -2 m/s and
    random rates), forward flight with climb and sideslip (the wake-skew
    matrix, its turn to the flight direction and its derivative by v_0),
    twist, ac offset, c_m0 and (second case) tip loss and the single-blade
    hub moments: equal to central differences (step 1e-6) to 1e-6 of the
    largest entry for the whole matrix (``assert_jacobians_match_fd``) and,
    for the inflow rows and columns alone, to 1e-6 of their own largest
    entry; the rates enter the inflow rows (apparent mass)."""
    aero = dataclasses.replace(_pp(0.1, moments, ac_offset=0.03, cm0=-0.02, twist_tip=-0.05), tip_loss=tip)
    sys_ = _clamped_blade(aero, elements=4, EI=2e4, GJ=1e4, EA=1e7, GA=1e7, i22=0.1, i33=0.2)
    assert len(sys_.inflow_cols) == 3
    x = rng.normal(scale=0.02, size=sys_.n)
    x[sys_.inflow_cols] = (8.0, 1.5, -2.0)
    xd = rng.normal(scale=0.5, size=sys_.n)
    inp = Inputs(rotor_speed=OMEGA, hub_velocity=(20.0, -5.0, 2.0), azimuth=0.4, collective=0.1)
    q = np.array([1.0, 0, 0, 0])
    r, _, _ = sys_.residual(x, xd, inp, q)
    assert np.abs(r[sys_.inflow_rows]).min() > 0.1
    assert_jacobians_match_fd(sys_, x, xd, inp, q)
    err, Jx, Jxd = _block_fd(sys_, x, xd, inp, q, sys_.inflow_rows, sys_.inflow_cols)
    assert err < 1e-6
    assert np.abs(np.diag(Jxd[np.ix_(sys_.inflow_rows, sys_.inflow_cols)])).min() > 1e-3


# ----------------------------------------------------------------- hover, steady
@pytest.fixture(scope="module")
def hover_pair():
    inp = Inputs(rotor_speed=OMEGA, azimuth=0.3)
    mom = _clamped_blade(_aero(THETA0))
    s_mom = solve_static(mom, inp)
    pp = _clamped_blade(_pp())
    s_pp = solve_static(pp, inp)
    assert s_mom.report.converged and s_pp.report.converged
    return (mom, s_mom, mom.aero_state(s_mom.x, inputs=s_mom.inputs, q_ref=s_mom.q_ref),
            pp, s_pp, pp.aero_state(s_pp.x, inputs=s_pp.inputs, q_ref=s_pp.q_ref))


@pytest.mark.validation
def test_hover_steady_pitt_peters_is_the_momentum_inflow(hover_pair):
    """Hover, stiff untwisted blade at 8 deg, 4 blades, hub moments left out
    (`inflow_moments: none`): the steady Pitt-Peters uniform state v_0
    equals the uniform momentum inflow of the same model to 1e-9 (steady row
    0 in hover is the momentum balance v_0 = T / (2 rho A V_T), Pitt & Peters
    L_00 = 1 / (2 V_T)), with it the thrust to 1e-9, and v_s = v_c = 0
    (1e-12 of v_0: axisymmetric, no wake skew)."""
    _, _, st_m, _, _, st_p = hover_pair
    v = st_p.inflow_states
    assert v[0] == pytest.approx(st_m.induced_velocity, rel=1e-9)
    assert st_p.thrust == pytest.approx(st_m.thrust, rel=1e-9)
    assert abs(v[1]) < 1e-12 * v[0] and abs(v[2]) < 1e-12 * v[0]
    assert st_p.induced_velocity == v[0]


@pytest.mark.validation
def test_hover_single_blade_moments_give_the_inflow_gradient_they_imply(hover_pair):
    """The same hover with the single-blade hub moments (`single_blade`):
    the steady states follow v = L c from the computed loads to 1e-9 (L
    written out independently, ``_reference_gain``), but they are not
    axisymmetric: one blade's steady thrust is a moment rotating with it,
    N_b T_b r_T (cos, sin) psi, that a rotor of identical blades does not
    have, so (v_s, v_c) points along the blade, (sin, cos) psi to 1e-6 (eps
    in V_T makes cos chi = v_0 / V_T differ from 1 by ~1e-7, and L_ss from
    L_cc by as much), and
    the blade sees a steady inflow gradient along itself.  Measured: |v_s,
    v_c| / v_0 = 1.77 and 54 % less thrust than with the momentum inflow
    (asserted: > 1 and > 30 %), why `none` is the default."""
    mom, s_mom, st_m, _, _, _ = hover_pair
    pp = _clamped_blade(_pp(moments="single_blade"))
    sol = solve_static(pp, s_mom.inputs)
    assert sol.report.converged
    st = pp.aero_state(sol.x, inputs=sol.inputs, q_ref=sol.q_ref)
    v, c = st.inflow_states, st.inflow_loads
    L = _reference_gain(0.0, 0.0, v[0], pp.aerodynamics.inflow_epsilon, 0.0)
    assert np.abs(v - L @ c).max() < 1e-9 * np.abs(v).max()
    psi = sol.inputs.azimuth
    g = math.hypot(v[1], v[2])
    assert abs(v[1] - g * math.sin(psi)) < 1e-6 * g and abs(v[2] - g * math.cos(psi)) < 1e-6 * g
    assert g / v[0] > 1.0
    assert st.thrust < 0.7 * st_m.thrust


# ----------------------------------------------------------------- forward flight, steady
@pytest.mark.parametrize("direction", [0.0, 2.2])
@pytest.mark.validation
def test_forward_flight_steady_states_follow_the_wake_skew_matrix(direction):
    """Steady forward flight, mu = 0.1 with a little climb, flight direction
    ``direction`` (rad, shaft frame), blade at azimuth 1.1 rad, hub moments
    left out: the longitudinal gradient points downstream (azimuth beta of
    -v_O) with Pitt & Peters' ratio (v_c cos beta + v_s sin beta) / v_0 =
    15 pi/32 tan(chi/2), chi = atan(V_xy / (V_z + v_0)), to 1e-6 (the
    regularising eps = 0.01 m/s in V_T changes it by ~1e-7), no lateral
    part (1e-9 of v_0), and with the single-blade moments the states equal
    L c of the independently written L (``_reference_gain``) to 1e-9."""
    speed = 0.1 * OMEGA * R
    vel = (speed * math.cos(direction), speed * math.sin(direction), 1.0)
    beta = math.atan2(-vel[1], -vel[0])
    inp = Inputs.from_shaft(OMEGA, 1.1, velocity=vel)
    for moments in ("none", "single_blade"):
        sys_ = _clamped_blade(_pp(moments=moments), elements=12)
        sol = solve_static(sys_, inp)
        assert sol.report.converged
        st = sys_.aero_state(sol.x, inputs=sol.inputs, q_ref=sol.q_ref)
        v, c = st.inflow_states, st.inflow_loads
        L = _reference_gain(speed, vel[2], v[0], sys_.aerodynamics.inflow_epsilon, beta)
        assert np.abs(v - L @ c).max() < 1e-9 * np.abs(v).max()
        if moments == "none":
            lon = v[2] * math.cos(beta) + v[1] * math.sin(beta)
            lat = v[1] * math.cos(beta) - v[2] * math.sin(beta)
            chi = math.atan2(speed, vel[2] + v[0])
            assert lon / v[0] == pytest.approx(15 * math.pi / 32 * math.tan(chi / 2), rel=1e-6)
            assert abs(lat) < 1e-9 * v[0]


# ----------------------------------------------------------------- dynamics: hover collective step
def _analytic_rate(v0):
    """Decay rate (1/s) of the uniform state in hover, linearised: R M_0 dv_0'
    + (4 v_0 + sigma a Omega R / 4) dv_0 = 0 (the dimensional form of M_0
    dlambda/dpsi + (4 lambda_0 + sigma a / 4) dlambda = 0: d(2 v_0 V_T)/dv_0 =
    4 v_0 and -dc_0/dv_0 = -N_b dT_b/dv_0 / (rho A) = sigma a Omega R / 4 of
    the untwisted blade with C_T = (sigma a / 2)(theta0 / 3 - lambda / 2))."""
    return (4 * v0 + SIGMA * SLOPE * OMEGA * R / 4) / (R * PITT_PETERS_MASS[0])


@pytest.mark.validation
def test_collective_step_inflow_relaxes_with_the_pitt_peters_time_constant():
    """Stiff untwisted blade in hover at 8 deg, steady; then the collective
    stepped to 8.5 deg (the aerodynamic pitch of the same structure) and a
    time run (generalized-alpha, rho_inf = 0.5, step tau / 25): v_0 relaxes
    to the new steady value exponentially, the time constant fitted to
    log |v_0 - v_0(inf)| over 1..4 tau equals 1 / ``_analytic_rate`` at the
    new steady v_0 within 3 %, and the end value (12 tau) the static
    solution's to 1e-6 (relative).  Measured: tau 0.06781 s against 0.06763 s
    (0.27 %).  With momentum inflow the state is algebraic and follows at
    once."""
    inp = Inputs(rotor_speed=OMEGA)
    low = _clamped_blade(_pp(), elements=10)
    s0 = solve_static(low, inp)
    high = _clamped_blade(_pp(THETA0 + math.radians(0.5)), elements=10)
    s1 = solve_static(high, inp)
    assert s0.report.converged and s1.report.converged
    c0 = high.inflow_col
    v_end = s1.x[c0]
    tau = 1.0 / _analytic_rate(v_end)
    dt = tau / 25
    integ = Integrator(high, s0.x, np.zeros(high.n), s0.q_ref, s0.inputs, options=TimeOptions(rho_inf=0.5))
    t, v = [], []
    for _ in range(300):
        integ.step(dt)
        t.append(integ.t)
        v.append(integ.x[c0])
    t, d = np.array(t), np.abs(np.array(v) - v_end)
    win = (t > tau) & (t < 4 * tau)
    slope = np.polyfit(t[win], np.log(d[win]), 1)[0]
    assert -1.0 / slope == pytest.approx(tau, rel=3e-2)
    assert v[-1] == pytest.approx(v_end, rel=1e-6)


# ----------------------------------------------------------------- modes
@pytest.mark.validation
def test_modal_analysis_has_the_pitt_peters_inflow_eigenvalues():
    """Modal analysis about the stiff blade's steady hover (8 deg, hub
    moments left out): the real eigenvalue nearest -``_analytic_rate``, whose
    eigenvector's inflow part is mostly v_0, equals it within 3 %; the
    cyclic states, which no load drives in hover (their rows carry only
    themselves), give the double real eigenvalue -1 / (L_ss R M_s) =
    -V_m / (2 R M_s) (L_ss = 4 / ((1 + cos chi) V_m), chi = 0; V_m = (eps^2 +
    2 v_0^2) / V_T, Peters & HaQuang's 2 lambda in hover) to 1e-6 (eps in V_T
    splits the pair by ~5e-7).  Measured: -14.381 1/s against -14.398
    (0.12 %)."""
    sys_ = _clamped_blade(_pp(), elements=10)
    sol = solve_static(sys_, Inputs(rotor_speed=OMEGA))
    assert sol.report.converged
    res = modal_analysis(sys_, sol, n_modes=6)
    v0 = sol.x[sys_.inflow_col]
    ref = -_analytic_rate(v0)
    k = int(np.argmin(np.abs(res.aperiodic - ref)))
    assert res.aperiodic[k] == pytest.approx(ref, rel=3e-2)
    part = np.abs(res.aperiodic_vectors[sys_.inflow_cols, k])
    assert part[0] == part.max() > 0
    eps = sys_.aerodynamics.inflow_epsilon
    vt = math.sqrt(v0 ** 2 + eps ** 2)
    vm = (eps ** 2 + 2 * v0 ** 2) / vt
    s_cyc = -(vm / 2) / (R * PITT_PETERS_MASS[1])
    assert np.sum(np.abs(res.aperiodic - s_cyc) < 1e-6 * abs(s_cyc)) == 2, (res.aperiodic, s_cyc)


# ----------------------------------------------------------------- model file
PP_YAML_EDIT = {"inflow": "pitt_peters", "inflow_moments": "single_blade"}


def test_model_file_pitt_peters_matches_the_api(tmp_path):
    """`aerodynamics: {inflow: pitt_peters, inflow_moments: single_blade}` in
    a model file builds three inflow unknowns and the same steady states as
    the Python API to 1e-10."""
    import yaml
    from test_aerodynamics import HOVER_YAML
    from bearingless_ros.configuration.model_config import build_system, load_config
    d = yaml.safe_load(HOVER_YAML)
    d["aerodynamics"].update(PP_YAML_EDIT)
    p = tmp_path / "pp.yaml"
    p.write_text(yaml.safe_dump(d))
    system, inputs, options = build_system(load_config(p))
    assert system.aerodynamics.inflow == "pitt_peters" and len(system.inflow_cols) == 3
    sol = solve_static(system, inputs, options)
    api = _clamped_blade(_pp(moments="single_blade"))
    ref = solve_static(api, inputs)
    np.testing.assert_allclose(sol.x[system.inflow_cols], ref.x[api.inflow_cols], rtol=1e-10)


def test_cli_static_bo105_with_pitt_peters_is_its_momentum_hover(tmp_path):
    """`static` on the shipped BO-105 at 425 RPM with `inflow: pitt_peters`
    (a file extending config/bo105_bmr.yaml; hub moments left out): it
    prints the three states, and the hover thrust and uniform inflow equal
    those of the shipped momentum inflow to 1e-9 (the steady uniform row in
    hover is the momentum balance; the elastic, twisted blade with its pitch
    link and the same Newton tolerance)."""
    import json
    import subprocess
    import sys
    import yaml
    from testkit import ROOT
    model = tmp_path / "pp.yaml"
    model.write_text(yaml.safe_dump({"extends": str(ROOT / "config" / "bo105_bmr.yaml"),
                                     "aerodynamics": {"inflow": "pitt_peters"}}))
    got = {}
    for name, cfg in (("pp", model), ("momentum", ROOT / "config" / "bo105_bmr.yaml")):
        out = tmp_path / f"{name}.json"
        proc = subprocess.run([sys.executable, "-m", "bearingless_ros", "static", str(cfg), "--rotor-speed", "44.506",
                               "--json", str(out)], capture_output=True, text=True, cwd=ROOT)
        assert proc.returncode == 0, proc.stderr
        assert ("Pitt-Peters inflow states: v_0" in proc.stdout) == (name == "pp"), proc.stdout
        got[name] = json.loads(out.read_text())["aerodynamics"]
    for k in ("rotor_thrust", "induced_velocity", "torque"):
        assert got["pp"][k] == pytest.approx(got["momentum"][k], rel=1e-9), k
