"""ament_python package bearingless_ros (also installable with pip).

Installing (``colcon build``, ``setup.py install``/``develop``) ends by
compiling the numba kernels of the installed copy into the user's cache
(``python -m bearingless_ros compile``, 1 - 3 minutes on 2 cores when the
cache is cold), so that the first ``ros2 run`` starts warm.  Staged installs
(``--root``, e.g. building a wheel or a distribution package) skip it, and so
does any install with ``BEARINGLESS_ROS_NO_PRECOMPILE=1``.
"""
import os
import subprocess
import sys
import time
from glob import glob

from setuptools import Command, find_packages, setup
from setuptools.command.build_py import build_py
from setuptools.command.develop import develop
from setuptools.command.install import install

PACKAGE = "bearingless_ros"

# The shipped model, scenario, sweep and node-parameter files.  They are kept once, in config/ (the
# README, Makefile, tests and docs name that path); the build copies them into the package, so
# that every installed copy finds its own (bearingless_ros/configuration/shipped.py).
CONFIG_FILES = {folder: sorted(glob(f"{folder}/*.yaml")) for folder in ("config", "config/scenarios", "config/sweeps")}


def _precompile(import_dir: str) -> None:
    """Run the compile command on the copy of the package in ``import_dir``.
    A failure does not fail the install (the first run compiles instead)."""
    if os.environ.get("BEARINGLESS_ROS_NO_PRECOMPILE"):
        print(f"{PACKAGE}: BEARINGLESS_ROS_NO_PRECOMPILE is set: numba kernels not precompiled", file=sys.stderr)
        return
    # stderr, so that colcon shows it with its default event handlers
    print(f"{PACKAGE}: compiling numba kernels of {import_dir} (1 - 3 minutes on 2 cores when the cache is "
          "cold, a few seconds when warm) ...", file=sys.stderr, flush=True)
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (import_dir, env.get("PYTHONPATH")) if p)
    t0 = time.perf_counter()
    # cwd = import_dir: `-m` puts it first on sys.path, so the copy just installed is the one compiled
    run = subprocess.run([sys.executable, "-m", PACKAGE, "compile"], cwd=import_dir, env=env)
    if run.returncode == 0:
        print(f"{PACKAGE}: numba kernels ready ({time.perf_counter() - t0:.0f} s)", file=sys.stderr, flush=True)
    else:
        print(f"{PACKAGE}: precompiling the numba kernels failed (exit {run.returncode}); the first run will "
              "compile them", file=sys.stderr, flush=True)


class precompile_kernels(Command):
    """Last sub-command of ``install``: compile the installed copy's kernels."""

    description = "compile the numba kernels of the installed package into the user's cache"
    user_options = []

    def initialize_options(self):
        pass

    def finalize_options(self):
        pass

    def run(self):
        inst = self.get_finalized_command("install")
        if inst.root:
            print(f"{PACKAGE}: staged install (--root): numba kernels not precompiled", file=sys.stderr)
            return
        _precompile(os.path.abspath(inst.install_lib))

    def get_outputs(self):
        return []        # the cache lives in the user's cache directory, not in the install record

    def get_inputs(self):
        return []


class build_py_with_configs(build_py):
    """``build_py``, plus the shipped files copied into the package as
    ``bearingless_ros/data/config/...``: a wheel, ``pip install .`` and
    ``colcon build`` then carry them (a symlink in the tree would be packed
    as a file by some tools and dropped by others)."""

    def _config_copies(self) -> list[tuple[str, str]]:
        return [(src, os.path.join(self.build_lib, PACKAGE, "data", src))
                for files in CONFIG_FILES.values() for src in files]

    def run(self):
        super().run()
        for src, dst in self._config_copies():
            self.mkpath(os.path.dirname(dst))
            self.copy_file(src, dst, preserve_mode=False)

    def get_outputs(self, include_bytecode=1):
        return [*super().get_outputs(include_bytecode), *(dst for _, dst in self._config_copies())]


class install_and_precompile(install):
    """``install`` (colcon's ament_python build), ending with ``precompile_kernels``."""

    sub_commands = [*install.sub_commands, ("precompile_kernels", None)]


class develop_and_precompile(develop):
    """``develop`` (``colcon build --symlink-install``), then compile."""

    def run(self):
        super().run()
        if not self.uninstall:
            _precompile(os.path.dirname(os.path.abspath(__file__)))

setup(
    name=PACKAGE,
    version="0.1.0",
    description="Geometrically exact multibody model of a bearingless rotor, as a ROS 2 node",
    license="Apache-2.0",
    python_requires=">=3.10",
    packages=find_packages(include=[PACKAGE, f"{PACKAGE}.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        *((f"share/{PACKAGE}/{folder}", files) for folder, files in CONFIG_FILES.items()),
        (f"share/{PACKAGE}/launch", ["launch/rotor.launch.py"]),        # ros2 launch bearingless_ros rotor.launch.py
    ],
    install_requires=[
        "numpy>=1.24",
        "scipy>=1.10",
        "numba>=0.58",
        "PyYAML>=6.0",
        "matplotlib>=3.5",
    ],
    extras_require={
        # A real ROS 2 Jazzy install provides these; the PyPI wheels are for
        # machines without ROS.
        "ros": [
            "ros-jazzy-rclpy==7.1.6",
            "ros-jazzy-common-interfaces==5.3.6",
            "ros-jazzy-rmw-fastrtps-cpp",
        ],
        "test": ["pytest>=7", "pytest-timeout"],
        # design sweeps (bearingless-rotor sweep): the Dask cluster, the results table
        "sweeps": ["dask>=2024.1", "distributed>=2024.1", "pandas>=2.0", "pyarrow>=14", "mcap>=1.1"],
    },
    zip_safe=False,
    cmdclass={"build_py": build_py_with_configs, "install": install_and_precompile,
              "precompile_kernels": precompile_kernels, "develop": develop_and_precompile},
    entry_points={
        "console_scripts": [
            "bearingless-rotor = bearingless_ros.cli:main",
            "rotor_node = bearingless_ros.ros.node:main",
            "rotor_sums = bearingless_ros.ros.rotor_sums:main",
        ],
    },
)
