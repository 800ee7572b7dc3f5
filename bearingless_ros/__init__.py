"""bearingless_ros: geometrically exact multibody model of a bearingless rotor.

The mechanics (``mechanics``), analyses (``analyses``) and configuration
(``configuration``) know nothing of ROS; the ROS node and the MCAP tools are
thin adapters around this API::

    import bearingless_ros as br
    cfg = br.load_config("config/table1_cantilever.yaml")
    system, inputs, options = br.build_system(cfg)
    sol = br.solve_static(system, inputs, options)
    sol.beams["beam"].points        # (N+1, 3) deformed positions, m
"""
from .ros import startup as _startup  # ros/__init__ imports nothing: no rclpy yet

_startup.quiet_start()      # the node's process: a signal while importing ends it quietly

from .compile import cache as _compile_cache  # noqa: E402

# before any kernel module is imported: where the compiled kernels are cached
# (shared by every copy of the same sources) and the cold-cache notice
_compile_cache.configure()

# the API's names are imported on first use (PEP 562): importing the package
# (as every entry point does first, the node's included) costs no kernel
# module, so a program can take its signals before the heavy imports
_API = {
    "BeamResult": ".analyses.results", "JointLoad": ".analyses.results",
    "StaticOptions": ".analyses.static", "StaticSolution": ".analyses.static", "solve_static": ".analyses.static",
    "ConfigError": ".configuration.schema", "build_system": ".configuration.build",
    "load_config": ".configuration.model_config",
    "shipped_config_dir": ".configuration.shipped",
    "Inputs": ".mechanics.system", "StructuralSystem": ".mechanics.system",
    # co-simulation (docs/tutorials/cosimulation.md): the steppers, the load type and the result readers
    "Integrator": ".analyses.dynamics", "TimeOptions": ".analyses.time_options",
    "IntegrationError": ".analyses.time_options", "PointLoad": ".mechanics.beam",
    "beam_results": ".analyses.results", "clevis_loads": ".analyses.results", "hub_reactions": ".analyses.results",
    "ConnectionLoad": ".analyses.results",
    "RotorRuntime": ".rotor.runtime", "Snapshot": ".rotor.snapshot",
}
__all__ = list(_API)


def __getattr__(name: str):
    module = _API.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_API))


__version__ = "0.1.0"
