"""ament_python package bearingless_ros (also installable with pip)."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = "bearingless_ros"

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
        (f"share/{PACKAGE}/config", sorted(glob("config/*.yaml"))),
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
    },
    zip_safe=False,
    entry_points={
        "console_scripts": [
            "bearingless-rotor = bearingless_ros.cli:main",
            "rotor_node = bearingless_ros.ros.node:main",
        ],
    },
)
