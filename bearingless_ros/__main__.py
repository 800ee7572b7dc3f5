"""``python -m bearingless_ros`` = the ``bearingless-rotor`` command."""
import sys

from .cli import main

sys.exit(main())
