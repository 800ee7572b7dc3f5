"""ROS 2 packaging: package.xml is valid for catkin_pkg (else colcon silently
builds a plain Python package), and a colcon build installs the executables
under lib/bearingless_ros where `ros2 run` looks, resolvable through the
ament index (get_package_prefix).  The build compiles the installed copy's
numba kernels, so that the installed node starts warm."""
import os
import shutil
import subprocess
import sys
from pathlib import Path

from catkin_pkg.package import parse_package

from conftest import ROOT


def test_package_xml_is_valid_ament_python():
    pkg = parse_package(str(ROOT / "package.xml"))
    pkg.validate()
    assert pkg.name == "bearingless_ros" and pkg.package_format == 3
    assert pkg.get_build_type() == "ament_python"
    deps = {d.name for d in pkg.exec_depends}
    assert {"rclpy", "geometry_msgs", "sensor_msgs", "std_msgs", "diagnostic_msgs"} <= deps
    assert "python3-pytest" in {d.name for d in pkg.test_depends}
    assert (ROOT / "resource" / "bearingless_ros").exists()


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
    exe = _resolve(tmp_path, "bearingless-rotor", path_env)
    assert exe == prefix / "lib" / "bearingless_ros" / "bearingless-rotor"
    assert os.access(exe, os.X_OK)
    run = subprocess.run([str(exe), "--help"], capture_output=True, text=True)
    assert run.returncode == 0 and "static" in run.stdout
    # the node: resolved the way `ros2 run bearingless_ros rotor_node` does, and it starts and runs
    node = _resolve(tmp_path, "rotor_node", path_env)
    assert node == prefix / "lib" / "bearingless_ros" / "rotor_node" and os.access(node, os.X_OK)
    env = {**os.environ, "ROS_DOMAIN_ID": str(40 + os.getpid() % 50), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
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
