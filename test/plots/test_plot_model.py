"""The model figure (`plot-model`, bearingless_ros/plots/model.py): it runs on the shipped model,
labels every beam of the model and the frames and sign conventions, and the checked-in
docs/figures/model.svg shows the same set of labelled beams as a fresh run; a model with a hinge
and a damper gets them drawn and named."""

import numpy as np

from bearingless_ros import cli
from bearingless_ros.configuration.build import build_system
from bearingless_ros.configuration.model_config import load_config
from bearingless_ros.mechanics.connections import Damper, PointRef
from bearingless_ros.plots.model import SIGN_CONVENTIONS, model_labels, plot_model
from bearingless_ros.validation.models import hinged_blade

from testkit import ROOT
FIGURE = ROOT / "docs" / "figures" / "model.svg"
MODEL = ROOT / "config" / "bo105_bmr.yaml"
REGENERATE = "regenerate: .venv/bin/python -m bearingless_ros plot-model config/bo105_bmr.yaml -o docs/figures/model.svg"


def _beams():
    return {b.name for b in build_system(load_config(MODEL))[0].beams}


def test_plot_model_command_labels_every_beam_frame_and_sign(tmp_path, capsys):
    out = tmp_path / "model.svg"
    assert cli.main(["plot-model", str(MODEL), "-o", str(out)]) == 0
    assert "wrote" in capsys.readouterr().out
    labels = model_labels(out)
    beams = _beams()
    assert beams == {"flexbeam_1", "flexbeam_2", "torque_tube", "blade"}
    assert beams <= labels
    assert {"clevis", "e1", "e2", "e3", "flap up (+z)", "rotor_hub: y into the page"} <= labels
    assert any("rotor_shaft" in s for s in labels)
    text = out.read_text()
    assert all(s.replace(">", "&gt;") in text for s in SIGN_CONVENTIONS)
    assert out.stat().st_size < 300_000


def test_the_checked_in_figure_shows_the_models_beams(tmp_path):
    fresh = tmp_path / "model.svg"
    plot_model(build_system(load_config(MODEL))[0], fresh)
    beams = _beams()
    assert model_labels(FIGURE) & (beams | {"clevis"}) == model_labels(fresh) & (beams | {"clevis"}) == beams | {"clevis"}, \
        REGENERATE


def test_hinge_and_damper_are_drawn_and_named(tmp_path):
    system = hinged_blade(e=0.1, axis=(0.0, -1.0, 0.0), length=1.0, elements=6)
    system.dampers.append(Damper("lag_damper", PointRef("blade", 1), None, 0.0, 10.0, np.array([0.2, 0.1, 0.0])))
    out = tmp_path / "hinged.png"
    assert plot_model(system, out) == ["blade"]
    assert out.stat().st_size > 10_000
    svg = tmp_path / "hinged.svg"
    plot_model(system, svg)
    labels = model_labels(svg)
    assert "blade" in labels and "damper lag_damper" in labels
    assert any(s.startswith("hinge, axis (0.0, -1.0, 0.0)") for s in labels), labels
