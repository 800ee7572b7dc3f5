"""Blade-element momentum inflow (`inflow: bemt`; mechanics/inflow.py): one
induced velocity per aerodynamic element from its annulus' momentum balance
with Prandtl's tip and root loss, solved with the structure.

References: J. G. Leishman, *Principles of Helicopter Aerodynamics* (2006)
Sec. 3.3 and 3.3.9: the annulus balance dC_T = 4 F lambda (lambda -
lambda_c) r dr, Prandtl's F = (2/pi) acos(exp(-f)), f = (N_b / 2)(1 - r) /
(r phi), phi = lambda / r, and the small-angle closed form lambda(r) =
sigma a / (16 F) (sqrt(1 + 32 F theta r / (sigma a)) - 1) iterated with F
(eq. 3.131); the root factor in the same form from the root cut-out r_0.
The references are computed here with numpy/scipy, never with the code
under test.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from testkit import assert_jacobians_match_fd
from test_aerodynamics import CD0, CHORD, OMEGA, R, RHO, SLOPE, _aero, _clamped_blade
from test_pitt_peters import _block_fd

from bearingless_ros.analyses.static import solve_static
from bearingless_ros.mechanics.aerodynamics import AeroBeam
from bearingless_ros.mechanics.system import Inputs

THETA0 = math.radians(8.0)
BLADES = 4
EPS = 0.01              # the model's inflow_epsilon (m/s)


def _bemt(theta=THETA0, tip=True, root=False, root_cut=0.0, **kw):
    a = _aero(theta, **kw)
    if root_cut:
        b = a.beams[0]
        a = dataclasses.replace(a, beams=(AeroBeam(b.beam, (root_cut, R), b.chord, b.twist, b.ac_offset,
                                                   b.airfoil),))
    return dataclasses.replace(a, inflow="bemt", tip_loss=tip, root_loss=root)


def _prandtl(f):
    return 2.0 / math.pi * np.arccos(np.exp(-f))


def _reference_annulus(r, dr, theta, vz, tip, x0):
    """The induced velocity v (m/s) of the annulus at radius r (m), width dr,
    by a root find of the momentum balance N_b dT = 4 pi rho F r dr v (V_z +
    v) against the exact strip thrust dT = (rho c / 2) U^2 (c_l cos phi -
    c_d0 sin phi) dr, U^2 = (Omega r)^2 + (V_z + v)^2, phi = atan((V_z + v)
    / (Omega r)), c_l = a (theta - phi), with F = F_tip F_root at the
    inflow angle (V_z + v) / (Omega r) (Leishman 3.3.9; eps^2 added under
    the roots as in the model, a 1e-6 effect)."""
    xr = r / R

    def loss(v):
        ph = math.sqrt((vz + v) ** 2 + EPS ** 2) / math.sqrt((OMEGA * r) ** 2 + EPS ** 2)
        F = 1.0
        if tip:
            F *= _prandtl(0.5 * BLADES * (1 - xr) / (xr * ph))
        if x0 is not None:
            F *= _prandtl(0.5 * BLADES * (xr - x0) / (xr * ph))
        return F

    def balance(v):
        w = vz + v
        phi = math.atan2(w, OMEGA * r)
        dT = 0.5 * RHO * CHORD * ((OMEGA * r) ** 2 + w ** 2) * (
            SLOPE * (theta - phi) * math.cos(phi) - CD0 * math.sin(phi)) * dr
        return BLADES * dT - 4 * math.pi * RHO * loss(v) * r * dr * v * math.sqrt(w ** 2 + EPS ** 2)
    lo = -0.9 * vz if vz > 0 else 1e-9         # in climb an inner annulus may push the air up (v < 0)
    return brentq(balance, lo, 60.0, xtol=1e-13, rtol=1e-14), balance


def _solve(aero, vz=0.0, elements=40):
    sys_ = _clamped_blade(aero, elements=elements)
    sol = solve_static(sys_, Inputs(rotor_speed=OMEGA, hub_velocity=(0.0, 0.0, vz)))
    assert sol.report.converged
    return sys_, sol, sys_.aero_state(sol.x, inputs=sol.inputs, q_ref=sol.q_ref)


# ----------------------------------------------------------------- Jacobian
@pytest.mark.parametrize("tip,root", [(False, False), (True, True)])
def test_bemt_jacobian_matches_finite_differences(rng, tip, root):
    """d r/d x and d r/d xdot of a 4-element blade with the blade-element
    momentum inflow (one unknown per element) at a random state and rates,
    induced velocities 20..30 m/s, climbing forward flight, twist, ac offset,
    c_m0, a root cut-out and (second case) the tip and root loss in the
    balance: equal to central differences (step 1e-6) to 1e-6 of the
    largest entry for the whole matrix and, for the inflow rows and columns
    alone, to 1e-6 of their own largest entry.  In the second case the
    losses change the inflow rows by more than 0.1 m/s (F ~ 0.85 at the
    outer element: the factor matters)."""
    aero = _bemt(0.1, tip=tip, root=root, root_cut=1.0, ac_offset=0.03, cm0=-0.02, twist_tip=-0.05)
    sec = dict(elements=5, EI=2e4, GJ=1e4, EA=1e7, GA=1e7, i22=0.1, i33=0.2)
    sys_ = _clamped_blade(aero, **sec)
    assert len(sys_.inflow_cols) == 4          # the 4 elements beyond the 1 m cut-out
    x = rng.normal(scale=0.02, size=sys_.n)
    x[sys_.inflow_cols] = rng.uniform(20.0, 30.0, size=4)
    xd = rng.normal(scale=0.5, size=sys_.n)
    inp = Inputs(rotor_speed=OMEGA, hub_velocity=(20.0, -5.0, 2.0), azimuth=0.4, collective=0.1)
    q = np.array([1.0, 0, 0, 0])
    if tip:
        plain = _clamped_blade(dataclasses.replace(aero, tip_loss=False, root_loss=False), **sec)
        diff = sys_.residual(x, xd, inp, q)[0] - plain.residual(x, xd, inp, q)[0]
        assert np.abs(diff[sys_.inflow_rows]).max() > 0.1
    assert_jacobians_match_fd(sys_, x, xd, inp, q)
    err, _, _ = _block_fd(sys_, x, xd, inp, q, sys_.inflow_rows, sys_.inflow_cols)
    assert err < 1e-6


# ----------------------------------------------------------------- hover and climb against per-annulus BEMT
@pytest.mark.parametrize("vz,root", [(0.0, False), (0.0, True), (6.0, True)])
@pytest.mark.validation
def test_bemt_matches_an_independent_per_annulus_solution(vz, root):
    """Hover (and axial climb at 6 m/s, lambda_c = 0.03), stiff untwisted
    blade at 8 deg, 4 blades, 40 elements, Prandtl tip loss (and root loss
    from a 0.5 m cut-out): every annulus' induced velocity v_e and C_T equal
    the per-annulus solution computed here (`_reference_annulus`, a root
    find per annulus at the element centres, their strip thrusts summed)
    within 0.5 % (measured ~1e-5: the stiff blade's deflection)."""
    cut = 0.5 if root else 0.0
    sys_, sol, st = _solve(_bemt(root=root, root_cut=cut), vz)
    n = 40
    dr = R / n
    centres = (np.arange(n) + 0.5) * dr
    on = centres >= cut
    x0 = (centres[on][0] - 0.5 * dr) / R if root else None
    v_ref, thrust = [], 0.0
    for r in centres[on]:
        v, _ = _reference_annulus(r, dr, THETA0, vz, True, x0)
        v_ref.append(v)
        w = vz + v
        phi = math.atan2(w, OMEGA * r)
        thrust += 0.5 * RHO * CHORD * ((OMEGA * r) ** 2 + w ** 2) * (
            SLOPE * (THETA0 - phi) * math.cos(phi) - CD0 * math.sin(phi)) * dr
    v_ref = np.array(v_ref)
    ct_ref = BLADES * thrust / (RHO * math.pi * R ** 2 * (OMEGA * R) ** 2)
    assert st.annulus_radius == pytest.approx(centres[on], rel=1e-12)
    np.testing.assert_allclose(st.annulus_inflow, v_ref, rtol=5e-3)
    assert st.thrust_coefficient == pytest.approx(ct_ref, rel=5e-3)
    assert st.rotor_thrust == pytest.approx(BLADES * st.thrust, rel=1e-12)


@pytest.mark.validation
def test_bemt_hover_matches_leishmans_closed_form():
    """Hover, tip loss, no drag: lambda(r) and C_T against Leishman's
    small-angle BEMT (eq. 3.131, lambda = sigma a / (16 F) (sqrt(1 + 32 F
    theta r / (sigma a)) - 1), F at phi = lambda / r, fixed-point iterated
    here; C_T = int (sigma a / 2)(theta r^2 - lambda r) dr at the element
    centres) within 2 % (the small angles: phi <= 0.16 rad, cos phi and
    U^2 = (Omega r)^2 (1 + phi^2) in the model), and the tip loss lowers
    C_T by more than 2 %."""
    sys_, sol, st = _solve(_bemt(cd0=0.0))
    _, _, st0 = _solve(_bemt(tip=False, cd0=0.0))
    sigma = BLADES * CHORD / (math.pi * R)
    n = 40
    x = (np.arange(n) + 0.5) / n
    F = np.ones(n)
    for _ in range(200):
        lam = sigma * SLOPE / (16 * F) * (np.sqrt(1 + 32 * F * THETA0 * x / (sigma * SLOPE)) - 1)
        F = _prandtl(0.5 * BLADES * (1 - x) / (x * (lam / x)))
    ct = (sigma * SLOPE / 2 * (THETA0 * x ** 2 - lam * x)).sum() / n
    lam_model = st.annulus_inflow / (OMEGA * R)
    assert np.abs(lam_model - lam).max() < 0.02 * lam.max()
    assert st.thrust_coefficient == pytest.approx(ct, rel=2e-2)
    assert st.thrust_coefficient < 0.98 * st0.thrust_coefficient


def test_bemt_without_losses_solves_each_annulus_alone():
    """Without tip or root loss the annuli are independent: each annulus'
    v_e solves its own balance (1e-6 of the reference root find), and the
    area-weighted mean (`induced_velocity`) lies within 5 % of the uniform
    momentum inflow of the same blade (the small-angle theories put them
    2.3 % apart: the untwisted blade loads its outer annuli more, and the
    annular inflow grows like sqrt(r) there)."""
    sys_, sol, st = _solve(_bemt(tip=False))
    n = 40
    dr = R / n
    centres = (np.arange(n) + 0.5) * dr
    v_ref = np.array([_reference_annulus(r, dr, THETA0, 0.0, False, None)[0] for r in centres])
    np.testing.assert_allclose(st.annulus_inflow, v_ref, rtol=1e-4)
    _, _, mom = _solve(_aero(THETA0))
    assert st.induced_velocity == pytest.approx(mom.induced_velocity, rel=0.05)
    w = centres * dr
    assert st.induced_velocity == pytest.approx((w * st.annulus_inflow).sum() / w.sum(), rel=1e-12)


# ----------------------------------------------------------------- configuration
def _bemt_file(d):
    """The hover blade file of test_aerodynamics with 40 elements and
    `inflow: bemt` with tip loss."""
    d["beams"][0]["geometry"]["elements"] = 40
    d["aerodynamics"].update(inflow="bemt", tip_loss=True)
    return d


def _write(tmp_path, edit=None):
    import yaml
    from test_aerodynamics import HOVER_YAML
    d = _bemt_file(yaml.safe_load(HOVER_YAML))
    if edit is not None:
        edit(d["aerodynamics"])
    p = tmp_path / "bemt.yaml"
    p.write_text(yaml.safe_dump(d))
    return p


def test_model_file_bemt_matches_the_api(tmp_path):
    """`inflow: bemt` in a model file builds the API's model: the same
    thrust and annulus inflows (1e-10)."""
    from bearingless_ros.configuration.model_config import build_system, load_config
    system, inputs, options = build_system(load_config(_write(tmp_path)))
    assert len(system.inflow_cols) == 40 and system.aerodynamics.inflow == "bemt"
    sol = solve_static(system, inputs, options)
    _, _, ref = _solve(_bemt())
    assert sol.aero.thrust == pytest.approx(ref.thrust, rel=1e-10)
    np.testing.assert_allclose(sol.aero.annulus_inflow, ref.annulus_inflow, rtol=1e-10)


@pytest.mark.parametrize("edit,field,words", [
    (lambda a: a.update(inflow="momentum", root_loss=True), "aerodynamics.root_loss", "needs `inflow: bemt`"),
    (lambda a: a.update(root_loss=1), "aerodynamics.root_loss", ""),
    (lambda a: a.update(radius=4.0), "aerodynamics.radius", "annulus inside the rotor radius"),
    (lambda a: a.update(inflow="bem"), "aerodynamics.inflow", "bemt"),
])
def test_bad_bemt_is_one_config_error(tmp_path, edit, field, words):
    """A root loss without `bemt`, a non-flag root loss, annuli beyond the
    rotor radius and an unknown model give one ConfigError line naming the
    file and the field."""
    from bearingless_ros.configuration.model_config import ConfigError, build_system, load_config
    with pytest.raises(ConfigError) as err:
        build_system(load_config(_write(tmp_path, edit)))
    msg = str(err.value)
    assert field in msg and "bemt.yaml" in msg and words in msg and "\n" not in msg
