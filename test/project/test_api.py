"""The package's public API (bearingless_ros/__init__.py): every name it
lists resolves, and a co-simulation script (docs/tutorials/cosimulation.md)
finds the steppers, the load type and the result readers there."""
from __future__ import annotations

import bearingless_ros as br


def test_every_listed_name_resolves():
    missing = [name for name in br.__all__ if getattr(br, name, None) is None]
    assert not missing, missing


def test_the_cosimulation_names_are_exported_from_their_modules():
    from bearingless_ros.analyses import dynamics, results, time_options
    from bearingless_ros.mechanics import beam
    from bearingless_ros.rotor import runtime, snapshot
    expected = {"Integrator": dynamics.Integrator, "TimeOptions": time_options.TimeOptions,
                "IntegrationError": time_options.IntegrationError, "PointLoad": beam.PointLoad,
                "beam_results": results.beam_results, "clevis_loads": results.clevis_loads,
                "hub_reactions": results.hub_reactions, "ConnectionLoad": results.ConnectionLoad,
                "RotorRuntime": runtime.RotorRuntime, "Snapshot": snapshot.Snapshot}
    assert {name: getattr(br, name) for name in expected} == expected
    assert set(expected) <= set(br.__all__) and set(expected) <= set(dir(br))
