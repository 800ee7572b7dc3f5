"""Regenerate docs/config.md from the configuration schema (``make docs``)."""
from pathlib import Path
import sys

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bearingless_ros.configuration.docs import config_reference  # noqa: E402

if __name__ == "__main__":
    (ROOT / "docs" / "config.md").write_text(config_reference())
    print("wrote docs/config.md")
