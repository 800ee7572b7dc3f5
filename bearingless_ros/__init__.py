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
from . import compile_cache as _compile_cache

# before any kernel module is imported: where the compiled kernels are cached
# (shared by every copy of the same sources) and the cold-cache notice
_compile_cache.configure()

from .analyses.results import BeamResult, JointLoad  # noqa: E402
from .analyses.static import StaticOptions, StaticSolution, solve_static  # noqa: E402
from .configuration.model_config import ConfigError, build_system, load_config  # noqa: E402
from .mechanics.system import Inputs, StructuralSystem  # noqa: E402

__all__ = [
    "BeamResult", "JointLoad", "StaticOptions", "StaticSolution", "solve_static",
    "ConfigError", "build_system", "load_config", "Inputs", "StructuralSystem",
]
__version__ = "0.1.0"
