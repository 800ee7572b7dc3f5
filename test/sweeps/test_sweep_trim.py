"""Sweeps of analysis type ``trim`` (issue 28): every case trimmed, its row
the trimmed controls, targets, periodicity error and harmonics; a case the
trim cannot meet is a failed row and the sweep goes on.

References: the targets (C_T to the trim's 1e-4, zero flapping to 1e-5
rad); the row's harmonic columns against the case's own result.json (the
trimmed periodic state's cosine and sine harmonics: the columns are their
amplitudes); the rigid hinged blade's closed-form trend (Johnson 5.4:
-theta1s grows with mu, theta1c > 0).
"""
from __future__ import annotations

import json
import math

import pytest

from testkit import ROOT

pd = pytest.importorskip("pandas")
pytest.importorskip("distributed", reason="the sweep runner needs dask and distributed (requirements/top.txt)")

from bearingless_ros.sweeps import load_sweep, make_report, run_sweep  # noqa: E402
from bearingless_ros.sweeps.spec import SweepError  # noqa: E402

SHIPPED = ROOT / "config" / "sweeps" / "trim_study.yaml"


def _run(sweep_file, out):
    run = run_sweep(load_sweep(sweep_file), out, workers=1, progress=False, say=lambda line: None)
    return run, pd.read_parquet(out / "cases.parquet")


@pytest.mark.slow
def test_the_shipped_trim_study_trims_every_case(tmp_path):
    """config/sweeps/trim_study.yaml (three advance ratios, C_T 0.005,
    wind-tunnel trim, 36 steps per revolution): every case ok, its row meets
    the targets (C_T 1e-4 relative, beta_1c and beta_1s 1e-5 rad), its
    periodicity error is below the periodic solve's 1e-8, the cyclic grows
    with mu as the rigid blade's closed form says (theta1c > 0, theta1s < 0,
    |theta1s| increasing), and the mean and 1P..4P columns are the
    amplitudes of the case's result.json harmonics (1e-12)."""
    out = tmp_path / "trim"
    _, df = _run(SHIPPED, out)
    assert list(df.status) == ["ok"] * 3 and list(df.analysis) == ["trim"] * 3, df.error.tolist()
    df = df.sort_values("set:analysis.advance_ratio")
    assert df.thrust_coefficient.tolist() == pytest.approx([0.005] * 3, rel=1e-4)
    assert df.beta_1c_rad.abs().max() <= 1e-5 and df.beta_1s_rad.abs().max() <= 1e-5
    assert (df.periodicity_error < 1e-8).all() and df.converged.all()
    assert (df.theta1c_rad > 0).all() and (df.theta1s_rad < 0).all()
    assert df.theta1s_rad.is_monotonic_decreasing
    row = df.iloc[1]
    res = json.loads((out / row.result_file).read_text())
    assert res["controls_rad"]["collective"] == row.theta0_rad
    h = res["periodic"]["harmonics"]
    for name, stem in (("tip/blade/z", "tip_blade_uz_m"), ("rotor/fz", "rotor_fz_N"), ("flap/blade", "flap_blade_rad"),
                       ("pitch_link/pitch_link/tension", "pitch_link_pitch_link_tension_N"),
                       ("hub_load/my", "hub_load_my_Nm")):
        cos, sin = h[name]["cos"], h[name]["sin"]
        assert row[f"{stem}_mean"] == pytest.approx(cos[0], rel=1e-12, abs=1e-300)
        for n in range(1, 5):
            assert row[f"{stem}_{n}p"] == pytest.approx(math.hypot(cos[n], sin[n]), rel=1e-12, abs=1e-300), (name, n)
    assert f"{stem}_5p" not in df.columns                      # harmonics: 4 (the default)
    rep = make_report(out, tmp_path / "report")             # the trim's figures: controls, flapping, tip
    names = sorted(p.name for p in rep.figures)
    assert any("controls" in n for n in names) and any("flapping" in n for n in names), names


@pytest.mark.slow
def test_a_case_that_cannot_be_trimmed_is_a_failed_row_and_the_sweep_goes_on(tmp_path):
    """Beyond stall (C_T 0.03 in hover, the airfoil stalls at 0.25 rad): that
    case fails with the trim's one line; the hover case at C_T 0.005 beside
    it is ok."""
    f = tmp_path / "sweep.yaml"
    f.write_text(f"model: {ROOT / 'config' / 'articulated_rotor.yaml'}\n"
                 "analysis: {type: trim, thrust_coefficient: 0.005, collective: 0.1, steps_per_revolution: 36}\n"
                 "cases:\n  - name: hover\n  - name: beyond_stall\n    set: {analysis.thrust_coefficient: 0.03}\n")
    _, df = _run(f, tmp_path / "out")
    by = df.set_index("case")
    assert by.status["hover"] == "ok" and by.status["beyond_stall"] == "failed"
    err = by.error["beyond_stall"]
    assert err.startswith("trim failed: ") and "not reachable" in err and "\n" not in err, err
    assert by.thrust_coefficient["hover"] == pytest.approx(0.005, rel=1e-4)
    assert math.isnan(by.theta0_rad["beyond_stall"])        # a failed row has no trimmed controls


@pytest.mark.parametrize("analysis, words", [
    ("{type: trim}", "needs exactly one of thrust (N) and thrust_coefficient"),
    ("{type: trim, thrust: 1000.0, thrust_coefficient: 0.005}", "needs exactly one of"),
    ("{type: trim, thrust: 1000.0, flapping: [0.0, 0.0], hub_moments: [1.0, 2.0]}", "flapping or hub_moments"),
    ("{type: trim, thrust: 1000.0, steps_per_revolution: 16, harmonics: 8}", "8P needs more than 16"),
    ("{type: static, advance_ratio: 0.2}", "only used by analysis type trim"),
    ("{type: trim, thrust: 1000.0, dt: 0.001}", "only used by analysis type simulate"),
])
def test_trim_settings_that_cannot_work_are_one_sweep_error(tmp_path, analysis, words):
    f = tmp_path / "sweep.yaml"
    f.write_text(f"model: {ROOT / 'config' / 'articulated_rotor.yaml'}\nanalysis: {analysis}\n"
                 "cases: [{name: one}]\n")
    with pytest.raises(SweepError) as err:
        load_sweep(f, build=False)
    assert words in str(err.value) and "\n" not in str(err.value), str(err.value)


def test_a_trim_setting_does_not_change_the_keys_of_other_analyses():
    """The keys of static, modes and simulate cases hash their analysis
    without the trim settings: a sweep directory from before them resumes."""
    from bearingless_ros.sweeps.spec import ANALYSIS, case_key
    a = ANALYSIS.validate({"type": "static"}, "f", "analysis")
    plain = {k: v for k, v in a.items() if k not in ("thrust", "thrust_coefficient", "flapping", "hub_moments",
                                                     "advance_ratio", "climb_ratio", "rotor_speed", "collective",
                                                     "cyclic_cos", "cyclic_sin", "steps_per_revolution",
                                                     "max_iterations")}
    import hashlib
    blob = json.dumps({"model": "m", "scenario": None, "analysis": plain}, sort_keys=True)
    assert case_key("m", None, a) == hashlib.sha256(blob.encode()).hexdigest()


@pytest.mark.slow
def test_a_trim_sweep_with_the_rotor_inflow_in_forward_flight_meets_its_targets(tmp_path):
    """`aerodynamics.inflow_coupling: rotor` set on a case at mu = 0.2 (the
    periodic solves iterate the rotor's inflow, analyses/periodic_inflow.py):
    the case is ok and meets the targets (C_T 1e-4 relative, flapping 1e-5
    rad) as the per-blade case beside it does; its controls differ from
    that case's (the rotor's inflow is not N_b times one blade's at each
    azimuth: more than 1e-4 rad in some control)."""
    f = tmp_path / "sweep.yaml"
    f.write_text(f"model: {ROOT / 'config' / 'articulated_rotor.yaml'}\n"
                 "analysis: {type: trim, thrust_coefficient: 0.005, collective: 0.1, advance_ratio: 0.2, "
                 "steps_per_revolution: 36}\n"
                 "cases:\n  - name: blade\n  - name: rotor\n    set: {aerodynamics.inflow_coupling: rotor}\n")
    _, df = _run(f, tmp_path / "out")
    by = df.set_index("case")
    assert list(by.status) == ["ok", "ok"], by.error.tolist()
    assert by.thrust_coefficient.tolist() == pytest.approx([0.005] * 2, rel=1e-4)
    assert by.beta_1c_rad.abs().max() <= 1e-5 and by.beta_1s_rad.abs().max() <= 1e-5
    d = [abs(by[c]["rotor"] - by[c]["blade"]) for c in ("theta0_rad", "theta1c_rad", "theta1s_rad")]
    assert max(d) > 1e-4, d
