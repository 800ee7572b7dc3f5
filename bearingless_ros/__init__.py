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
import hashlib as _hashlib
import os as _os
import sys as _sys
import tempfile as _tempfile
from pathlib import Path as _Path


def _configure_numba_cache() -> None:
    """Compiled kernels are cached on disk under a directory keyed by a hash
    of the package's compiled sources (the modules that define numba
    functions).  numba invalidates a cache entry only when the file defining
    the function changes, not when a function it calls (in another module)
    does; keying the whole cache on those sources makes any edit or upgrade
    start from a consistent cache.  ``NUMBA_CACHE_DIR``, if set, wins."""
    if "NUMBA_CACHE_DIR" in _os.environ:
        return
    root = _Path(__file__).resolve().parent
    digest = _hashlib.sha1()
    for f in sorted(root.rglob("*.py")):
        text = f.read_bytes()
        if b"from numba import" in text:
            digest.update(f.relative_to(root).as_posix().encode())
            digest.update(text)
    base = _Path(_os.environ.get("XDG_CACHE_HOME") or _Path.home() / ".cache")
    for parent in (base, _Path(_tempfile.gettempdir())):
        d = parent / "bearingless_ros" / "numba" / digest.hexdigest()[:16]
        try:
            d.mkdir(parents=True, exist_ok=True)
        except OSError:
            continue
        if _os.access(d, _os.W_OK):
            _os.environ["NUMBA_CACHE_DIR"] = str(d)
            if "numba" in _sys.modules:     # numba already imported: tell its config directly
                _sys.modules["numba"].config.CACHE_DIR = str(d)
            return


_configure_numba_cache()

from .analyses.results import BeamResult, JointLoad  # noqa: E402
from .analyses.static import StaticOptions, StaticSolution, solve_static  # noqa: E402
from .configuration.model_config import ConfigError, build_system, load_config  # noqa: E402
from .mechanics.system import Inputs, StructuralSystem  # noqa: E402

__all__ = [
    "BeamResult", "JointLoad", "StaticOptions", "StaticSolution", "solve_static",
    "ConfigError", "build_system", "load_config", "Inputs", "StructuralSystem",
]
__version__ = "0.1.0"
