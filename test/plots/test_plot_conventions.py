"""The figures of `log plot` and `log compare` follow one convention with the
topics and tables (issue 29; bearingless_ros/plots/logs.py): rotor speed in
rad/s and pitch in rad on the axes (RPM and degrees only on a second axis),
the frame of every wrench in its figure's title, a pitch figure only when the
run has pitch, and one colour per beam for both runs of a comparison.

The runs are made here, series by series (no node, no solver), so that each
figure is checked against what was put in."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from bearingless_ros.plots import logs as plots  # noqa: E402


class _Series(SimpleNamespace):
    def __len__(self):
        return len(self.time)


def _series(values, n=20):
    t = np.linspace(0.0, 1.0, n)
    return _Series(time=t, values=np.asarray(values, float) * np.ones((n, 1)) if np.ndim(values) else
                   np.full(n, float(values)))


def _run(beams=("blade", "flexbeam_1"), pitch=0.0, commands=0, scale=1.0):
    return SimpleNamespace(
        tip_displacement={b: _series([0.0, 0.0, scale * (k + 1)]) for k, b in enumerate(beams)},
        clevis={b: _series([scale * (k + 1)] * 6) for k, b in enumerate(beams)},
        rotor_speed=_series(44.506),
        rotor_speed_command=_series(44.506, n=commands) if commands else None,
        pitch=_series([pitch, 0.0, 0.0]),
        pitch_command=_series([pitch, 0.0, 0.0], n=commands) if commands else None)


def _lines_by_label(fig):
    return {line.get_label(): line for ax in fig.axes for line in ax.get_lines()}


def test_rotor_speed_and_pitch_axes_are_si():
    """The rotor speed figure plots rad/s (the hub/rotor_speed values as
    sent), labelled so, with RPM on the second axis; the pitch figure rad."""
    run = _run(pitch=0.1)
    fig = plots._speed_figure([("", run)], "speed")
    main = fig.axes[0]
    assert main.get_ylabel() == "rotor speed (rad/s)"
    assert np.allclose(main.get_lines()[0].get_ydata(), 44.506)
    assert [ax.get_ylabel() for ax in main.child_axes] == ["RPM"]
    fig = plots._pitch_figure(run, "pitch")
    assert fig.axes[0].get_ylabel() == "pitch (rad)"
    assert np.allclose(fig.axes[0].get_lines()[0].get_ydata(), 0.1)
    assert [ax.get_ylabel() for ax in fig.axes[0].child_axes] == ["pitch (deg)"]


@pytest.mark.parametrize("kind, frame", [("clevis", "rotor_hub axes"), ("hub", "rotor_hub axes"),
                                         ("pitch_link", "rotor_hub axes")])
def test_every_wrench_figure_names_its_frame(kind, frame):
    run = _run()
    setattr(run, kind, run.clevis)
    fig = plots._wrench_figure([("", run)], kind, "loads")
    assert frame in fig._suptitle.get_text(), fig._suptitle.get_text()


def test_a_pitch_figure_only_with_pitch():
    """Zero pitch controls and no swashplate command: no pitch figure; a
    pitch that leaves zero, or a command received: a pitch figure."""
    assert not plots.has_pitch(_run(pitch=0.0))
    assert plots.has_pitch(_run(pitch=0.05))
    assert plots.has_pitch(_run(pitch=0.0, commands=3))
    assert not plots.has_pitch(SimpleNamespace(pitch=None, pitch_command=None))


def test_compare_keeps_one_colour_per_beam():
    """Both runs of a comparison draw a beam in the same colour (run B
    dashed), in the tip and the clevis figures; two beams differ."""
    a, b = _run(), _run(scale=2.0)
    for fig in (plots._tip_figure([("A", a), ("B", b)], "tip"),
                plots._wrench_figure([("A", a), ("B", b)], "clevis", "clevis")):
        lines = _lines_by_label(fig)
        for beam in ("blade", "flexbeam_1"):
            la, lb = lines[f"{beam} (A)"], lines[f"{beam} (B)"]
            assert la.get_color() == lb.get_color(), beam
            assert la.get_linestyle() == "-" and lb.get_linestyle() == "--"
        assert lines["blade (A)"].get_color() != lines["flexbeam_1 (A)"].get_color()


@pytest.mark.parametrize("column, unit", [("mode_1_hz", "Hz"), ("lag_1_hz", "Hz"), ("mode_2_damping", "damping ratio"),
                                          ("clevis_blade_fz_N_1p", "N"), ("clevis_blade_mx_Nm_rms", "N m"),
                                          ("tip_blade_uz_m_max", "m"), ("rotor_speed_mean_rad_s", "rad/s"),
                                          ("aero_induced_velocity_m_per_s_mean", "m/s"), ("aero_power_W", "W")])
def test_sweep_report_panels_name_the_unit_of_their_column(column, unit):
    from bearingless_ros.sweeps.report import column_unit
    assert column_unit(column) == unit


@pytest.mark.parametrize("label, axis", [
    ("rotor.rotor_speed", "rotor.rotor_speed (rad/s)"),
    ("snubbers[0].stiffness_translation[0]", "snubbers[0].stiffness_translation[0] (N/m)"),
    ("beams[name=blade].point_loads[0].force[2]", "beams[name=blade].point_loads[0].force[2] (N)"),
    ("scenario.loads[0].force[2]", "scenario.loads[0].force[2] (N)"),
    ("analysis.dt", "analysis.dt (s)"),
    ("solver.load_steps", "solver.load_steps")])
def test_sweep_report_x_axes_carry_the_unit_of_the_field(label, axis):
    """The unit comes from the file format's schema (docs/config.md)."""
    from bearingless_ros.sweeps.report import parameter_label
    assert parameter_label(label) == axis
