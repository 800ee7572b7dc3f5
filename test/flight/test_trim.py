"""Trim (issue 28 item 4): swashplate controls that meet a thrust and a
zero-flapping (wind tunnel) or hub-moment target, with the periodic solve
inside.

References: W. Johnson, *Helicopter Theory* (Dover 1994) Secs. 2.4 (hover
thrust of an untwisted blade, uniform inflow) and 5.4 (first-harmonic
flapping and thrust of a rigid blade hinged on the axis in forward flight).
"""
from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from testkit import ROOT, straight_beam
from test_periodic import CHORD, MASS, OMEGA, R, RHO, RIGID, SLOPE

from bearingless_ros.analyses.periodic import FlightCondition, PeriodicOptions
from bearingless_ros.analyses.trim import TrimError, TrimOptions, TrimTarget, solve_trim
from bearingless_ros.mechanics.aerodynamics import AeroBeam, Aerodynamics, Airfoil
from bearingless_ros.mechanics.connections import Hinge, PitchLink, PointRef
from bearingless_ros.mechanics.system import StructuralSystem

CUFF, HORN = 0.05, 0.2       # m
SIGMA = 4 * CHORD / (math.pi * R)


def articulated_blade(inflow: str = "none", spring: float = 0.0, ac_offset: float = CHORD / 2,
                      stall: float = 1.5, elements: int = 10, coupling: str = "blade") -> StructuralSystem:
    """The rigid blade of test_periodic.hinged_blade with its pitch
    controlled: a massless rigid cuff (0..0.05 m) on a flap hinge at the
    shaft (optionally a spring), the blade (0.05 m..R, MASS kg/m) on a
    feathering hinge at the cuff's end, a pitch horn from the blade root to
    (0, 0.2, 0) on the flap axis (no pitch-flap coupling) and a rigid link
    (1e9 N/m) down to the swashplate: the blade's pitch is the command.  No
    twist, no drag, linear lift up to ``stall`` (rad); ``coupling``: the
    ``inflow_coupling``."""
    aero = Aerodynamics(RHO, (AeroBeam("blade", (0.0, R - CUFF), (CHORD, CHORD), (0.0, 0.0), (ac_offset, ac_offset),
                                       Airfoil(SLOPE, 0.0, 0.0, 0.0, stall)),), inflow=inflow, blades=4, radius=R,
                        inflow_coupling=coupling)
    cuff = straight_beam("cuff", length=CUFF, elements=1, mass=0.0, **RIGID)
    blade = straight_beam("blade", length=R - CUFF, elements=elements, start=(CUFF, 0.0, 0.0), mass=MASS, **RIGID)
    hinges = [Hinge("flap", PointRef("cuff", 0), None, axis=np.array([0.0, 1.0, 0.0]), stiffness=spring),
              Hinge("feather", PointRef("blade", 0), PointRef("cuff", 1), axis=np.array([1.0, 0.0, 0.0]))]
    link = PitchLink("pitch_link", PointRef("blade", 0), horn_arm=np.array([-CUFF, HORN, 0.0]),
                     swashplate_point=np.array([0.0, HORN, -0.3]), stiffness=1e9)
    return StructuralSystem([cuff, blade], hinges=hinges, pitch_links=[link], aerodynamics=aero)


def lock_number() -> float:
    return RHO * SLOPE * CHORD * R ** 4 / (MASS * (R ** 3 - CUFF ** 3) / 3.0)


def _assert_met(tr, opts: TrimOptions, thrust_scale: float = 1.0) -> None:
    """The trim's targets are met to the tolerances of ``opts``."""
    wanted, got = tr.wanted, tr.achieved
    assert abs(got[0] - wanted[0]) <= opts.thrust_tolerance * wanted[0]
    if tr.target.kind == "flapping":
        assert np.all(np.abs(got[1:] - wanted[1:]) <= opts.flapping_tolerance)
    else:
        assert np.all(np.abs(got[1:] - wanted[1:]) <= opts.moment_tolerance * thrust_scale * R)


# the first guess of the hover trims: a collective with thrust (the momentum inflow of one blade that carries
# the rotor's thrust is singular where that thrust changes sign, as cyclic at zero collective makes it)
START = FlightCondition(OMEGA, collective=math.radians(6.0))


@pytest.mark.validation
def test_hover_trim_collective_matches_blade_element_theory():
    """Hover, C_T = 0.005, uniform momentum inflow, untwisted blade, zero
    flapping: the trimmed collective equals theta0 = 6 C_T / (sigma a) +
    (3/2) lambda with lambda = sqrt(C_T / 2) (Johnson 2.4; both from
    momentum and blade-element theory, independent of the model) within
    1 % (measured ~0.3 %: the 10-strip quadrature and the blade's coning),
    the cyclic stays zero (1e-6 rad) and the targets are met to their
    tolerances."""
    ct = 0.005
    opts = TrimOptions(periodic=PeriodicOptions(steps_per_revolution=36))
    tr = solve_trim(articulated_blade(inflow="momentum"), START, TrimTarget(thrust_coefficient=ct), opts)
    _assert_met(tr, opts)
    theta0 = 6 * ct / (SIGMA * SLOPE) + 1.5 * math.sqrt(ct / 2)
    assert tr.controls[0] == pytest.approx(theta0, rel=1e-2)
    assert np.all(np.abs(tr.controls[1:]) < 1e-6)


def trim_closed_form(mu: float, ct: float, lam: float) -> np.ndarray:
    """Wind-tunnel trim (beta_1c = beta_1s = 0) of the rigid blade hinged on
    the axis at uniform inflow lambda, first-harmonic closed form (Johnson
    5.4): with no flapping the flap equation's 1P balance gives
    ``theta_1s = -(8/3) mu (theta0 - 3/4 lambda) / (1 + 3/2 mu^2)`` and
    ``theta_1c = (4/3) mu beta_0 / (1 + mu^2 / 2)``, the thrust
    ``C_T = (sigma a / 2) (theta0 (1/3 + mu^2/2) + mu theta_1s / 2 - lambda / 2)``
    and the coning ``beta_0 = gamma (theta0 (1 + mu^2) / 8 + mu theta_1s / 6
    - lambda / 6)``."""
    k = (8 / 3) * mu / (1 + 1.5 * mu ** 2)
    th0 = (2 * ct / (SIGMA * SLOPE) + lam / 2 - 0.375 * mu * k * lam) / (1 / 3 + mu ** 2 / 2 - mu * k / 2)
    th1s = -k * (th0 - 0.75 * lam)
    b0 = lock_number() * (th0 * (1 + mu ** 2) / 8 + mu * th1s / 6 - lam / 6)
    return np.array([th0, (4 / 3) * mu * b0 / (1 + mu ** 2 / 2), th1s])


@pytest.mark.slow
@pytest.mark.validation
def test_wind_tunnel_trim_in_forward_flight_meets_its_targets_and_the_closed_form():
    """mu = 0.1, uniform inflow lambda = 0.02 (inflow `none`, the hub
    climbing), C_T = 0.005, zero first-harmonic flapping, 180 steps per
    revolution: the targets are met to their tolerances (C_T 1e-4
    relative, flapping 1e-5 rad), and the controls equal the closed form
    (``trim_closed_form``) within 2 % (measured +0.4 %, +0.7 %, +0.8 %)."""
    mu, ct, lam = 0.1, 0.005, 0.02
    opts = TrimOptions(periodic=PeriodicOptions(steps_per_revolution=180))
    tr = solve_trim(articulated_blade(), FlightCondition.from_advance_ratio(OMEGA, mu, R, climb_ratio=lam),
                    TrimTarget(thrust_coefficient=ct), opts)
    _assert_met(tr, opts)
    assert np.allclose(tr.controls, trim_closed_form(mu, ct, lam), rtol=2e-2, atol=0)
    b0, b1c, b1s = tr.periodic.outputs.flapping
    assert abs(b1c) <= 1e-5 and abs(b1s) <= 1e-5 and b0 > 0


@pytest.mark.slow
def test_hub_moment_trim_meets_its_targets_through_the_flap_spring():
    """A flap spring (k = 2e4 N m/rad) makes hub moments: trim to C_T = 0.005
    and rotor hub moments (M_x, M_y) = (300, -200) N m at mu = 0.15 (the
    aerodynamic centre on the pitch axis: no aerodynamic pitching moment).
    The targets are met (moments to 1e-4 of thrust R), and the springs make
    them (hand: a spring moment k phi about each blade's hinge axis, turned
    into the shaft frame and summed over 4 blades, M_x = -2 k phi_1s, M_y =
    2 k phi_1c, phi the hinge angle) within 5 % (measured 1.3 % and 2.5 %:
    the rest is the coned blade's lag moment, which has a component about
    the hub's in-plane axes, -M_lag sin beta)."""
    k = 2e4
    opts = TrimOptions(periodic=PeriodicOptions(steps_per_revolution=72))
    tr = solve_trim(articulated_blade(spring=k, ac_offset=0.0),
                    FlightCondition.from_advance_ratio(OMEGA, 0.15, R, climb_ratio=0.02),
                    TrimTarget(thrust_coefficient=0.005, hub_moments=(300.0, -200.0)), opts)
    thrust = tr.periodic.outputs.summary()["rotor_thrust_N"]
    _assert_met(tr, opts, thrust)
    phi_1c, phi_1s = tr.periodic.harmonic("hinge/flap/angle", 1)
    assert -2 * k * phi_1s == pytest.approx(300.0, rel=5e-2)
    assert 2 * k * phi_1c == pytest.approx(-200.0, rel=5e-2)


@pytest.mark.slow
def test_thrust_beyond_stall_is_one_trim_error():
    """Hover with stall at 0.25 rad (the lift falls beyond it): C_T = 0.03 is
    out of reach; the trim ends in one ``TrimError`` line that says so."""
    opts = TrimOptions(periodic=PeriodicOptions(steps_per_revolution=36))
    with pytest.raises(TrimError, match="not reachable.*stalls") as err:
        solve_trim(articulated_blade(inflow="momentum", stall=0.25), START, TrimTarget(thrust_coefficient=0.03), opts)
    assert "\n" not in str(err.value)


def test_trim_needs_pitch_links():
    """A model without pitch links cannot be trimmed: one error line."""
    from test_periodic import hinged_blade
    with pytest.raises(TrimError, match="trim needs a model with pitch_links"):
        solve_trim(hinged_blade(0.05), FlightCondition(OMEGA), TrimTarget(thrust=1000.0))


# ----------------------------------------------------------------------------- command line
MODEL_YAML = f"""
name: articulated_blade
rotor: {{nominal_speed: {OMEGA}, blades: 4}}
beams:
  - name: cuff
    geometry: {{keypoints: [[0.0, 0.0, 0.0], [{CUFF}, 0.0, 0.0]], elements: 1}}
    section: {{EA: 1.0e12, GJ: 1.0e9, EI_flap: 1.0e9, EI_lag: 1.0e9}}
  - name: blade
    geometry: {{keypoints: [[{CUFF}, 0.0, 0.0], [{R}, 0.0, 0.0]], elements: 10}}
    section: {{EA: 1.0e12, GJ: 1.0e9, EI_flap: 1.0e9, EI_lag: 1.0e9, mass_per_length: {MASS}}}
hinges:
  - {{name: flap, slave: {{beam: cuff, at: start}}, axis: [0.0, 1.0, 0.0]}}
  - {{name: feather, slave: {{beam: blade, at: start}}, master: {{beam: cuff, at: end}}, axis: [1.0, 0.0, 0.0]}}
pitch_links:
  - name: pitch_link
    horn: {{beam: blade, at: start}}
    horn_arm: [{-CUFF}, {HORN}, 0.0]
    swashplate: {{radius: {HORN}, phase: 1.5707963267948966, height: -0.3}}
    stiffness: 1.0e9
aerodynamics:
  air_density: {RHO}
  inflow: STALL_INFLOW
  radius: {R}
  beams:
    - beam: blade
      stations: [{{s: 0.0, chord: {CHORD}, ac_offset: {CHORD / 2}}}, {{s: {R - CUFF}, chord: {CHORD},
                  ac_offset: {CHORD / 2}}}]
      airfoil: {{lift_slope: {SLOPE}, drag_coefficient: 0.0, stall_angle: STALL_ANGLE}}
"""


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "bearingless_ros", *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=600)


def _model(tmp_path, inflow="momentum", stall=1.5):
    p = tmp_path / "articulated.yaml"
    p.write_text(MODEL_YAML.replace("STALL_INFLOW", inflow).replace("STALL_ANGLE", str(stall)))
    return p


@pytest.mark.slow
def test_cli_trim_prints_the_summary_and_writes_json_and_figures(tmp_path):
    """`trim` on a model file (hover, C_T 0.005, 36 steps per revolution):
    exit 0, the summary table (target and achieved), the controls, the
    harmonics table; the JSON has the controls (the collective of blade
    element theory, as in the API test, 1 %) and the trimmed periodic state's
    series; three PNG figures."""
    model = _model(tmp_path)
    out = tmp_path / "trim.json"
    r = _cli("trim", str(model), "--thrust-coefficient", "0.005", "--collective", "6", "--steps-per-rev", "36",
             "--json", str(out),
             "--out", str(tmp_path / "fig"))
    assert r.returncode == 0, r.stderr
    assert "thrust_coefficient" in r.stdout and "controls: theta0" in r.stdout and "1P cos" in r.stdout
    data = json.loads(out.read_text())
    theta0 = 6 * 0.005 / (SIGMA * SLOPE) + 1.5 * math.sqrt(0.005 / 2)
    assert data["controls_rad"]["collective"] == pytest.approx(theta0, rel=1e-2)
    assert data["targets"][0]["achieved"] == pytest.approx(0.005, rel=1e-4)
    assert "flap/blade" in data["periodic"]["series"] and data["periodic"]["report"]["converged"]
    figs = sorted(p.name for p in (tmp_path / "fig").iterdir())
    assert figs == ["articulated_blade_trim_convergence.png", "articulated_blade_trim_harmonics.png",
                    "articulated_blade_trim_revolution.png"]


@pytest.mark.slow
def test_cli_periodic_writes_json_and_figures(tmp_path):
    """`periodic` at mu = 0.2 with cyclic (72 steps per revolution): exit 0,
    the convergence line and the harmonics; the JSON's flapping equals the
    harmonics of its own flap series (1e-12) and its report says converged."""
    model = _model(tmp_path, inflow="none")
    out = tmp_path / "p.json"
    r = _cli("periodic", str(model), "--advance-ratio", "0.2", "--climb-ratio", "0.02", "--collective", "5",
             "--cyclic-sin", "-2", "--steps-per-rev", "72", "--json", str(out), "--out", str(tmp_path / "fig"))
    assert r.returncode == 0, r.stderr
    assert "periodic solve converged" in r.stdout and "tip flapping of blade" in r.stdout
    data = json.loads(out.read_text())
    beta = np.array(data["series"]["flap/blade"])[:-1]
    psi = np.array(data["azimuth_rad"])[:-1]
    assert data["summary"]["beta_1c_rad"] == pytest.approx(2 * np.mean(beta * np.cos(psi)), abs=1e-12)
    assert data["report"]["converged"]
    assert len(list((tmp_path / "fig").glob("*.png"))) == 2


@pytest.mark.parametrize("args, code, words", [
    pytest.param(["trim", "MODEL", "--thrust-coefficient", "0.03", "--collective", "6"], 1, "not reachable",
                 marks=pytest.mark.slow),
    (["trim", "MODEL", "--thrust", "-5"], 2, "thrust must be > 0"),
    (["periodic", "MODEL", "--advance-ratio", "3"], 2, "--advance-ratio must be within 0..1"),
    (["periodic", "MODEL", "--harmonics", "20", "--steps-per-rev", "36"], 2, "--harmonics 20 needs"),
    (["periodic", str(ROOT / "config" / "table1_cantilever.yaml")], 2, "no aerodynamics block"),
])
def test_cli_faults_are_one_line_with_their_exit_code(tmp_path, args, code, words):
    """Targets out of reach (stall at 0.25 rad) exit 1, bad input exits 2,
    each with one stderr line and no traceback."""
    model = _model(tmp_path, stall=0.25)
    r = _cli(*[str(model) if a == "MODEL" else a for a in args], *(["--steps-per-rev", "36"] if "36" not in args
                                                                  else []))
    assert r.returncode == code, r.stdout + r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and words in lines[0] and "Traceback" not in r.stderr
