"""The node's parameters as a record (``ros.parameters``), without a node.

References by hand: the speed defaults of docs/ros.md (peak acceleration
pi/2 x nominal / spin-up time, largest command 1.5 x nominal), and the
parameters' own table (``PARAMETERS``), whose order the recording's
``node_parameters`` keeps."""
from __future__ import annotations

import dataclasses
import math

import pytest

pytest.importorskip("rcl_interfaces", reason="the ROS 2 Python wheels are part of the test venv (make test)")

from bearingless_ros.ros.parameters import PARAMETERS, NodeSettings, inflow_interval, rotor_speeds  # noqa: E402


def _settings(**given) -> NodeSettings:
    values = {name: default for name, (default, _) in PARAMETERS.items()}
    return NodeSettings(**{**values, **given}, use_sim_time=False, config_path="model.yaml")


def test_settings_hold_every_parameter_in_its_order():
    names = [f.name for f in dataclasses.fields(NodeSettings)]
    assert names[:len(PARAMETERS)] == list(PARAMETERS)
    s = _settings(time_step=0.001, duration=2.0)
    assert list(s.as_dict()) == list(PARAMETERS)
    assert s.as_dict()["time_step"] == 0.001 and s.as_dict()["duration"] == 2.0
    assert s.publish_period == 0.01                       # 1 / 100 Hz


def test_rotor_speeds_default_to_the_model_nominal_speed():
    rotor = {"nominal_speed": 40.0, "spin_up_time": 8.0}
    sp = rotor_speeds(_settings(), rotor)
    assert sp.acceleration == pytest.approx(0.5 * math.pi * 40.0 / 8.0, rel=1e-15)    # 7.854 rad/s^2
    assert sp.max_speed == 60.0 and sp.command == 40.0
    sp = rotor_speeds(_settings(rotor_acceleration=3.0, max_rotor_speed=50.0, rotor_speed_command=20.0), rotor)
    assert (sp.acceleration, sp.max_speed, sp.command) == (3.0, 50.0, 20.0)
    # a rotor at rest by design: 20 rad/s^2 and 100 rad/s
    sp = rotor_speeds(_settings(), {"nominal_speed": 0.0, "spin_up_time": 1.0})
    assert (sp.acceleration, sp.max_speed, sp.command) == (20.0, 100.0, 0.0)


def test_a_start_speed_above_the_largest_is_refused():
    rotor = {"nominal_speed": 40.0, "spin_up_time": 8.0}
    with pytest.raises(ValueError) as e:
        rotor_speeds(_settings(initial_rotor_speed=61.0), rotor)
    assert str(e.value) == ("parameter initial_rotor_speed 61 rad/s exceeds max_rotor_speed 60 rad/s "
                            "(1.5 x the model's nominal speed)")
    with pytest.raises(ValueError) as e:
        rotor_speeds(_settings(rotor_speed_command=51.0, max_rotor_speed=50.0), rotor)
    assert str(e.value) == "parameter rotor_speed_command 51 rad/s exceeds max_rotor_speed 50 rad/s"


def test_inflow_interval_overrides_the_model_file_only_for_a_rotor_inflow():
    """0 keeps the model file's interval; another value is the runtime's,
    refused (one line) for a model whose blades solve their own inflow."""
    rotor = {"inflow_coupling": "rotor"}
    assert inflow_interval(_settings(), rotor) == {}
    assert inflow_interval(_settings(inflow_interval=4), rotor) == {"inflow_interval": 4}
    for aero in (None, {"inflow_coupling": "blade"}):
        with pytest.raises(ValueError) as e:
            inflow_interval(_settings(inflow_interval=4), aero)
        assert str(e.value) == ("parameter inflow_interval 4 needs a model with aerodynamics.inflow_coupling: "
                                "rotor (its blades share one inflow)")
