"""ROS 2 packaging: package.xml is valid for catkin_pkg (else colcon silently
builds a plain Python package), and a colcon build installs the executables
under lib/bearingless_ros where `ros2 run` looks, resolvable through the
ament index (get_package_prefix).  The build compiles the installed copy's
numba kernels, so that the installed node starts warm.  Every installed copy
(colcon, a wheel in a fresh venv) finds the shipped files of its own."""
import json
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest
from catkin_pkg.package import parse_package

from testkit import ROOT
from test_ros_node import _DOMAINS

# what an installed copy says about its shipped files (run with cwd outside the source tree)
_SHIPPED_PROBE = """import json
import bearingless_ros
from bearingless_ros.configuration.shipped import default_model_file, shipped_config_dir
from bearingless_ros.ros.node import default_config
print(json.dumps({"package": bearingless_ros.__file__, "dir": str(shipped_config_dir()),
                  "default": str(default_model_file()), "node_default": default_config()}))
"""

# a shipped model that extends another (relative to its file) and every shipped scenario, read there
_EXTENDS_AND_SCENARIOS = """import json
from bearingless_ros.configuration.model_config import build_system, load_config
from bearingless_ros.configuration.scenario import load_scenario
from bearingless_ros.configuration.shipped import shipped_config_dir
folder = shipped_config_dir()
cfg = load_config(folder / "bo105_bmr_snubber.yaml")
system = build_system(cfg)[0]
print(json.dumps([cfg.name, [load_scenario(p, system).name for p in sorted((folder / "scenarios").glob("*.yaml"))]]))
"""


def _shipped(run_python: list[str], cwd: Path, env: dict) -> dict:
    out = subprocess.run([*run_python, "-c", _SHIPPED_PROBE], cwd=cwd, capture_output=True, text=True, env=env)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])


def _same_files_as_config(folder: Path) -> None:
    """``folder`` holds every shipped file of the source tree's config/, byte for byte."""
    shipped = sorted(p.relative_to(ROOT / "config") for p in (ROOT / "config").rglob("*.yaml"))
    assert shipped and sorted(p.relative_to(folder) for p in folder.rglob("*.yaml")) == shipped
    for rel in shipped:
        assert (folder / rel).read_bytes() == (ROOT / "config" / rel).read_bytes(), rel


def test_package_xml_is_valid_ament_python():
    pkg = parse_package(str(ROOT / "package.xml"))
    pkg.validate()
    assert pkg.name == "bearingless_ros" and pkg.package_format == 3
    assert pkg.get_build_type() == "ament_python"
    deps = {d.name for d in pkg.exec_depends}
    assert {"rclpy", "geometry_msgs", "sensor_msgs", "std_msgs", "diagnostic_msgs"} <= deps
    assert "python3-pytest" in {d.name for d in pkg.test_depends}
    assert (ROOT / "resource" / "bearingless_ros").exists()


def test_source_tree_reads_its_config_folder():
    """A checkout (and an editable install, which runs it): the shipped files
    are the tree's own config/, the node's default model among them."""
    from bearingless_ros.configuration.shipped import default_model_file, shipped_config_dir
    from bearingless_ros.ros.node import default_config

    assert shipped_config_dir() == ROOT / "config"
    assert Path(default_config()) == default_model_file() == ROOT / "config" / "bo105_bmr.yaml"


def _copy_package(dst: Path) -> None:
    files = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    for f in files:
        (dst / f).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / f, dst / f)


def _resolve(ws: Path, exe: str, path_env: str) -> Path:
    """``lib/bearingless_ros/<exe>`` found the way ``ros2 run`` finds it:
    through the ament index after sourcing the workspace."""
    script = (f". install/setup.sh && python -c \"import os; from ament_index_python.packages import "
              f"get_package_prefix; print(os.path.join(get_package_prefix('bearingless_ros'), 'lib', "
              f"'bearingless_ros', '{exe}'))\"")
    out = subprocess.run(["bash", "-c", script], cwd=ws, capture_output=True, text=True,
                         env={**os.environ, "PATH": path_env})
    assert out.returncode == 0, out.stderr
    return Path(out.stdout.strip().splitlines()[-1])


@pytest.mark.slow
@pytest.mark.ros
def test_colcon_build_installs_executable_in_ament_layout(tmp_path):
    colcon = Path(sys.executable).parent / "colcon"
    src = tmp_path / "src" / "bearingless_ros"
    src.mkdir(parents=True)
    _copy_package(src)
    # an empty kernel cache: whatever the installed node finds there, the build put there
    cache = tmp_path / "numba_cache"
    proc = subprocess.run([str(colcon), "build", "--event-handlers", "console_direct+"], cwd=tmp_path,
                          capture_output=True, text=True,
                          env={**os.environ, "PATH": f"{colcon.parent}:{os.environ['PATH']}",
                               "NUMBA_CACHE_DIR": str(cache)})
    assert proc.returncode == 0, proc.stdout + proc.stderr
    said = proc.stdout + proc.stderr                     # the install step says what it compiles
    assert "compiling numba kernels of" in said and "numba kernels ready" in said, said[-3000:]
    assert list(cache.rglob("*.nbi")), "the build wrote no compiled kernels"
    prefix = tmp_path / "install" / "bearingless_ros"
    assert (prefix / "share" / "ament_index" / "resource_index" / "packages" / "bearingless_ros").exists()
    assert (prefix / "share" / "bearingless_ros" / "package.xml").exists()
    assert (prefix / "share" / "bearingless_ros" / "config" / "table1_cantilever.yaml").exists()
    path_env = f"{colcon.parent}:{os.environ['PATH']}"
    # the installed copy's default model is its own, not the source tree's (cwd outside it)
    site = _shipped(["bash", "-c", '. install/setup.sh && exec python "$@"', "python"], tmp_path,
                    {**os.environ, "PATH": path_env})
    assert Path(site["package"]).is_relative_to(prefix), site
    assert Path(site["default"]) == Path(site["node_default"]) == Path(site["dir"]) / "bo105_bmr.yaml"
    assert Path(site["dir"]).is_relative_to(prefix), site
    _same_files_as_config(Path(site["dir"]))
    exe = _resolve(tmp_path, "bearingless-rotor", path_env)
    assert exe == prefix / "lib" / "bearingless_ros" / "bearingless-rotor"
    assert os.access(exe, os.X_OK)
    run = subprocess.run([str(exe), "--help"], capture_output=True, text=True)
    assert run.returncode == 0 and "static" in run.stdout
    # the node: resolved the way `ros2 run bearingless_ros rotor_node` does, and it starts and runs
    node = _resolve(tmp_path, "rotor_node", path_env)
    assert node == prefix / "lib" / "bearingless_ros" / "rotor_node" and os.access(node, os.X_OK)
    env = {**os.environ, "ROS_DOMAIN_ID": str(next(_DOMAINS)), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
           "ROS_PYTHON_CHECK_FIELDS": "1", "NUMBA_CACHE_DIR": str(cache)}
    n_cached = len(list(cache.rglob("*.nbc")))
    cfg = prefix / "share" / "bearingless_ros" / "config" / "three_beam.yaml"
    run = subprocess.run(["bash", "-c", f". install/setup.sh && {node} --ros-args -p config_file:={cfg} "
                                        "-p duration:=0.01 -p pacing:=0.0 -p time_step:=0.001"],
                         cwd=tmp_path, capture_output=True, text=True, env=env, timeout=600)
    assert run.returncode == 0, run.stderr
    assert "simulated 0.01 s of 'three_beam'" in run.stdout
    # warm: the installed node compiled nothing (no cold-cache notice, no new cache entries)
    assert "compiling numba kernels" not in run.stderr, run.stderr
    assert len(list(cache.rglob("*.nbc"))) == n_cached


@pytest.mark.slow
@pytest.mark.ros
def test_wheel_in_a_fresh_venv_runs_the_node_on_its_shipped_model(tmp_path):
    """`pip install` of the wheel into a new venv: the installed package (not
    the source tree: cwd elsewhere, no PYTHONPATH) carries the shipped files,
    and `rotor_node` without config_file runs the shipped BO-105/BMR model.
    The venv borrows this interpreter's site-packages for the dependencies
    (a .pth written after the install, so pip sees only the new venv)."""
    src = tmp_path / "src"
    src.mkdir()
    _copy_package(src)
    build = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "--no-index",
                            "-w", str(tmp_path / "dist"), str(src)], capture_output=True, text=True)
    assert build.returncode == 0, build.stdout + build.stderr
    (wheel,) = (tmp_path / "dist").glob("bearingless_ros-*.whl")
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    py = venv / "bin" / "python"
    inst = subprocess.run([sys.executable, "-m", "pip", "--python", str(py), "install", "--no-deps", "--no-index",
                           str(wheel)], capture_output=True, text=True)
    assert inst.returncode == 0, inst.stdout + inst.stderr
    site = Path(subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                               capture_output=True, text=True, check=True).stdout.strip())
    deps = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}
    (site / "project_dependencies.pth").write_text("".join(f"{d}\n" for d in sorted(deps)))
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    found = _shipped([str(py)], elsewhere, env)
    assert Path(found["package"]).is_relative_to(site), found
    assert Path(found["default"]) == Path(found["node_default"]) == site / "bearingless_ros" / "data" / "config" / \
        "bo105_bmr.yaml"
    _same_files_as_config(Path(found["dir"]))
    # extends (relative to the file) and the scenarios, from the installed folder
    check = subprocess.run([str(py), "-c", _EXTENDS_AND_SCENARIOS], cwd=elsewhere, capture_output=True, text=True,
                           env=env)
    assert check.returncode == 0, check.stderr
    model, scenarios = json.loads(check.stdout.strip().splitlines()[-1])
    assert model == "bo105_bmr_snubber" and len(scenarios) == len(list((ROOT / "config" / "scenarios").glob("*.yaml")))
    node = venv / "bin" / "rotor_node"
    env.update({"ROS_DOMAIN_ID": str(next(_DOMAINS)), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"})
    run = subprocess.run([str(node), "--ros-args", "-p", "duration:=0.01", "-p", "pacing:=0.0"], cwd=elsewhere,
                         capture_output=True, text=True, env=env, timeout=600)
    assert run.returncode == 0, run.stderr
    assert "s of 'bo105_bmr' at" in run.stdout and found["default"] in run.stdout + run.stderr, run.stdout
