"""``python -m bearingless_ros`` = the ``bearingless-rotor`` command."""
import sys

from .cli import main

# guarded: worker processes started with multiprocessing's spawn (the sweep
# runner's local Dask cluster) import this module again as ``__mp_main__``
if __name__ == "__main__":
    sys.exit(main())
