"""Mode labels (flap, lag, torsion, axial) and the numbering of the modes.

One rule names every mode: the motion that holds the largest share of its
kinetic energy, in each beam's section frame (``energy.kinetic_energy_shares``).
References, independent of that code:

- a straight cantilever with distinct flap, lag, torsion and axial
  stiffness, whose modes are the textbook ones of the uniform cantilever
  (e.g. Blevins, Formulas for Natural Frequency and Mode Shape): bending
  f_n = (beta_n L)^2 / (2 pi) sqrt(EI / (mu L^4)) with beta_1 L = 1.87510
  (the 3.516 of the first mode), 4.69409, 7.85476; torsion and extension
  f_n = (2 n - 1) / (4 L) sqrt(GJ / i11) and sqrt(EA / mu): the label of
  each computed mode is the family of the analytic frequency it has;
- for the BO-105/BMR file (unloaded) at 0 RPM, Rayleigh's quotient: with
  K phi = omega^2 M phi, scaling the sectional mass of one motion (the
  translational mass along e3 and the inertia about e2 for flap, ...) by
  (1 + eps) changes omega^2 by -eps omega^2 T_kind / T, so the shares are
  the frequencies' mass sensitivities (finite differences of the
  eigenvalues only);
- at 0 and 425 RPM, the same kinetic energy computed from the modes' point
  shapes (``Mode.shapes``, the point kinematics of the half-element
  extrapolation, not the element-centre rates) by the trapezoidal rule in
  the points' undeformed section frames.

And the ``modes`` command: mode 1..N in frequency order at every speed;
the table, CSV, JSON and fan plot give every mode the same label.
"""
from __future__ import annotations

import csv
import json
import re
import subprocess
import sys

import numpy as np
import pytest

from bearingless_ros.analyses.modal import mac, modal_analysis, speed_sweep
from bearingless_ros.analyses.static import solve_static
from bearingless_ros.configuration.model_config import build_system, load_config
from bearingless_ros.mechanics.connections import Joint, PointRef
from bearingless_ros.mechanics.system import Inputs, StructuralSystem
from bearingless_ros.plots.fan import plot_fan

from testkit import ROOT, straight_beam

BO105 = ROOT / "config" / "bo105_bmr.yaml"
RPM_TO_RAD_S = 2.0 * np.pi / 60.0
# section-frame components of the mass law (V1 V2 V3 Omega1 Omega2 Omega3) by the motion they carry
COMPONENTS = {"flap": (2, 4), "lag": (1, 5), "torsion": (3,), "axial": (0,)}


@pytest.mark.validation
def test_cantilever_labels_match_the_analytic_families():
    """A uniform cantilever (L = 1 m, mu = 1 kg/m, EI_flap = 1, EI_lag =
    16 N m^2, GJ = 7.2e-3 N m^2 with i11 = 2e-4 kg m, EA = 576 N): its eight
    lowest modes interleave all four families (flap 0.560, torsion 1.5, lag
    2.24, flap 3.51, torsion 4.5, axial 6.0, torsion 7.5, flap 9.82 Hz).
    Each computed mode is within 1 % of one analytic frequency (40
    elements) and its label is that frequency's family, with a share above
    0.99 (the families do not couple on a straight uniform beam)."""
    L, mu, ei_flap, ei_lag, i11, gj, ea = 1.0, 1.0, 1.0, 16.0, 2e-4, 7.2e-3, 576.0
    beam = straight_beam("beam", length=L, elements=40, EI=ei_flap, EI_lag=ei_lag, GJ=gj, EA=ea, mass=mu,
                         i22=i11 / 2, i33=i11 / 2)
    system = StructuralSystem([beam], [Joint("clamp", PointRef("beam", 0), role="hub")])
    bending = (1.87510, 4.69409, 7.85476)
    families = {"flap": [b ** 2 / (2 * np.pi) * np.sqrt(ei_flap / (mu * L ** 4)) for b in bending],
                "lag": [b ** 2 / (2 * np.pi) * np.sqrt(ei_lag / (mu * L ** 4)) for b in bending],
                "torsion": [(2 * n - 1) / (4 * L) * np.sqrt(gj / i11) for n in (1, 2, 3, 4)],
                "axial": [(2 * n - 1) / (4 * L) * np.sqrt(ea / mu) for n in (1, 2)]}
    analytic = sorted((f, kind) for kind, fs in families.items() for f in fs)
    modes = modal_analysis(system, solve_static(system, Inputs()), n_modes=8).modes
    assert [m.frequency_hz for m in modes] == sorted(m.frequency_hz for m in modes)
    got = []
    for m in modes:
        f, kind = min(analytic, key=lambda a: abs(a[0] - m.frequency_hz))
        assert m.frequency_hz == pytest.approx(f, rel=1e-2), (m.frequency_hz, f, kind)
        assert m.kind == kind and m.energy_shares[kind] > 0.99, (m.frequency_hz, kind, m.energy_shares)
        assert sum(m.energy_shares.values()) == pytest.approx(1.0, abs=1e-12)
        got.append(kind)
    assert got == ["flap", "torsion", "lag", "flap", "torsion", "axial", "torsion", "flap"]


def _bo105():
    system, _, options = build_system(load_config(BO105))
    system.set_point_loads([])                  # `modes --unloaded`
    return system, options


def test_bo105_shares_are_the_mass_sensitivities_at_0_rpm():
    """BO-105/BMR unloaded at 0 RPM (undamped, no airspeed): for each of
    the eight lowest modes and each motion, the share equals the relative
    drop of omega^2 when that motion's sectional mass is scaled by 1 + eps
    (central differences, eps = 1e-5, modes matched by MAC), to 1e-4; the
    label is the motion with the largest sensitivity.  The labels at 0 RPM:
    flap, lag, flap, torsion, flap, lag, flap, flap."""
    system, options = _bo105()
    assert np.allclose(system.mass, np.einsum("nii->ni", system.mass)[:, :, None] * np.eye(6)), \
        "the reference scales diagonal sectional masses"
    steady = solve_static(system, Inputs(), options)
    base = modal_analysis(system, steady, n_modes=8).modes
    mass0 = system.mass.copy()
    eps = 1e-5
    sens = {}
    try:
        for kind, comps in COMPONENTS.items():
            omega2 = []
            for factor in (1 + eps, 1 - eps):
                system.mass[:] = mass0
                for c in comps:
                    system.mass[:, c, c] = mass0[:, c, c] * factor
                modes = modal_analysis(system, steady, n_modes=10).modes
                omega2.append([max(modes, key=lambda o: mac(o.shape_vector(), m.shape_vector())).frequency_hz ** 2
                               for m in base])
            sens[kind] = -(np.array(omega2[0]) - np.array(omega2[1])) / (2 * eps) / np.array(
                [m.frequency_hz ** 2 for m in base])
    finally:
        system.mass[:] = mass0
    for i, m in enumerate(base):
        for kind in COMPONENTS:
            assert m.energy_shares[kind] == pytest.approx(sens[kind][i], abs=1e-4), (m.frequency_hz, kind)
        assert m.kind == max(COMPONENTS, key=lambda k: sens[k][i])
    assert [m.kind for m in base] == ["flap", "lag", "flap", "torsion", "flap", "lag", "flap", "flap"]


def _point_shape_shares(system, mode) -> dict:
    """Kinetic-energy shares of ``mode`` from its point shapes: per beam
    point, displacement and rotation amplitudes turned into the point's
    undeformed section frame, weighted by the sectional mass (mean of the
    adjacent elements') and the trapezoidal rule along the beam."""
    energy = np.zeros(6)
    for lay in system.layouts:
        b = lay.beam
        shape = mode.shapes[b.name]
        frames = b.mesh.point_frames                               # C^{ab}: b to a
        y = np.concatenate([np.einsum("nji,nj->ni", frames, shape[:, :3]),
                            np.einsum("nji,nj->ni", frames, shape[:, 3:])], axis=1)
        m = system.mass[lay.elem_slice]
        m_points = np.concatenate([m[:1], 0.5 * (m[:-1] + m[1:]), m[-1:]])
        ds = np.diff(b.mesh.s_points)
        w = np.zeros(len(ds) + 1)
        w[:-1] += 0.5 * ds
        w[1:] += 0.5 * ds
        energy += (w[:, None] * (np.conj(y) * np.einsum("nij,nj->ni", m_points, y)).real).sum(axis=0)
    shares = {kind: energy[list(comps)].sum() for kind, comps in COMPONENTS.items()}
    total = sum(shares.values())
    return {kind: v / total for kind, v in shares.items()}


def test_bo105_labels_at_0_and_425_rpm_match_the_point_shapes():
    """BO-105/BMR unloaded (its built-in aerodynamics on: at 425 RPM the
    modes are aeroelastic, flap and lag coupled) at 0 and 425 RPM: each of
    the eight lowest modes' shares equal the point-shape reference to 0.01
    (points against element centres, undeformed against deformed frames:
    the blade cones ~2 deg), and the label is the reference's largest share.
    At 425 RPM the lowest mode (5.80 Hz) is lag, 54 % of its kinetic energy
    in lag, the next (6.68 Hz) flap."""
    system, options = _bo105()
    res = speed_sweep(system, np.array([0.0, 425.0]) * RPM_TO_RAD_S, n_modes=8, options=options, track=False)
    for r in res:
        for m in r.modes:
            ref = _point_shape_shares(system, m)
            for kind in COMPONENTS:
                assert m.energy_shares[kind] == pytest.approx(ref[kind], abs=0.01), (r.rotor_speed, m.frequency_hz)
            assert m.kind == max(ref, key=ref.get), (r.rotor_speed, m.frequency_hz, ref)
    at425 = res[1].modes
    assert at425[0].frequency_hz == pytest.approx(5.798, abs=2e-3) and at425[0].kind == "lag"
    assert at425[1].frequency_hz == pytest.approx(6.684, abs=2e-3) and at425[1].kind == "flap"
    assert [m.kind for m in at425] == ["lag", "flap", "flap", "flap", "flap", "lag", "flap", "torsion"]


def test_modes_command_numbers_by_frequency_and_labels_alike_everywhere(tmp_path):
    """`modes config/bo105_bmr.yaml --rpm 0,225,425 --unloaded`: at every
    speed the table's mode 1..8 are in frequency order (at 425 RPM mode 1
    is the 5.80 Hz lag mode), and each (speed, mode) has one label and share
    in the table, the CSV, the JSON (which also holds the tracked branch)
    and the fan plot's markers (read back from the plot: a branch whose
    label changes between speeds is drawn in each point's own colour)."""
    run = subprocess.run([sys.executable, "-m", "bearingless_ros", "modes", str(BO105), "--rpm", "0,225,425",
                          "--unloaded", "--out", str(tmp_path)], cwd=ROOT, capture_output=True, text=True,
                         timeout=600)
    assert run.returncode == 0, run.stderr
    assert "mode 1..N: the modes in frequency order at each speed (mode 1 = lowest)" in run.stdout
    table = {}
    for line in run.stdout.splitlines():
        m = re.match(r"^\s*(\d+\.\d)\s+(.*)$", line)
        if m and "%" in line:
            cells = re.findall(r"(\d+\.\d+) (flap|lag |tors|axia)\s+(\d+)%", m.group(2))
            table[float(m.group(1))] = [(float(f), k.strip(), int(p)) for f, k, p in cells]
    assert sorted(table) == [0.0, 225.0, 425.0] and all(len(v) == 8 for v in table.values()), run.stdout
    data = json.loads((tmp_path / "bo105_bmr_modes.json").read_text())
    rows = data["modes"]
    assert "mode" in data["columns"] and "branch" in data["columns"]
    with open(tmp_path / "bo105_bmr_modes.csv") as fh:
        csv_rows = list(csv.DictReader(fh))
    assert len(rows) == len(csv_rows) == 24
    for r, c in zip(rows, csv_rows):
        assert (c["mode"], c["branch"], c["kind"]) == (str(r["mode"]), str(r["branch"]), r["kind"])
        assert float(c["frequency_hz"]) == pytest.approx(r["frequency_hz"], rel=1e-8)
    for rpm, cells in table.items():
        at = sorted((r for r in rows if round(r["rpm"], 1) == rpm), key=lambda r: r["mode"])
        assert [r["mode"] for r in at] == list(range(1, 9))
        freqs = [r["frequency_hz"] for r in at]
        assert freqs == sorted(freqs)
        for (f, kind, pct), r in zip(cells, at):
            assert f == pytest.approx(r["frequency_hz"], abs=5e-4) and r["kind"].startswith(kind)
            assert pct == round(100 * r[r["kind"] + "_share"])
            assert r[r["kind"] + "_share"] == max(r[k + "_share"] for k in COMPONENTS)
    at425 = sorted((r for r in rows if round(r["rpm"]) == 425), key=lambda r: r["mode"])
    assert at425[0]["kind"] == "lag" and at425[0]["frequency_hz"] == pytest.approx(5.798, abs=2e-3)
    # a branch that changes label (the 0-RPM lag mode is mostly flap motion at 225 RPM): the test means something
    assert any(len({r["kind"] for r in rows if r["branch"] == b}) > 1 for b in {r["branch"] for r in rows})
    drawn = plot_fan(rows, tmp_path / "fan.png")
    marks = {(round(x, 6), round(y, 9)): kind for kind, pts in drawn.items() for x, y in pts}
    assert len(marks) == len(rows)
    for r in rows:
        assert marks[(round(r["rpm"], 6), round(r["frequency_hz"], 9))] == r["kind"]
