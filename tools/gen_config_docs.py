"""Regenerate docs/config.md, docs/cli.md, docs/logs.md and docs/sweeps.md from the schemas, the command
line and the table definitions, and the topic tables of docs/ros.md and the README from the topic catalogue."""
from pathlib import Path
import sys

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

try:                # the docs' `python` is the project venv's: say so to an interpreter without it
    import numba  # noqa: F401, E402
    import numpy  # noqa: F401, E402
    import yaml  # noqa: F401, E402
except ImportError as exc:
    sys.exit(f"gen_config_docs.py: no {exc.name} in {sys.executable}; run it with the project venv: "
             ".venv/bin/python tools/gen_config_docs.py (make venv)")

from bearingless_ros.cli_docs import cli_reference  # noqa: E402
from bearingless_ros.configuration.docs import config_reference  # noqa: E402
from bearingless_ros.logs.docs import logs_reference  # noqa: E402
from bearingless_ros.sweeps.docs import sweeps_reference  # noqa: E402
from bearingless_ros.topics.docs import readme_reference, ros_reference  # noqa: E402

if __name__ == "__main__":
    (ROOT / "docs" / "config.md").write_text(config_reference())
    (ROOT / "docs" / "cli.md").write_text(cli_reference())
    (ROOT / "docs" / "logs.md").write_text(logs_reference())
    (ROOT / "docs" / "sweeps.md").write_text(sweeps_reference())
    ros = ROOT / "docs" / "ros.md"
    ros.write_text(ros_reference(ros.read_text()))
    readme = ROOT / "README.md"
    readme.write_text(readme_reference(readme.read_text()))
    print("wrote docs/config.md, docs/cli.md, docs/logs.md, docs/sweeps.md and the topic tables of docs/ros.md and the README")
