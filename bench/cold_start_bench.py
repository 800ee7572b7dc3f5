"""Cold start benchmark (issue 9, part 5): compile time and time to the first pose.

1. ``python -m bearingless_ros compile`` with an empty ``NUMBA_CACHE_DIR``
   (cold: every kernel compiles) and again (warm), wall and CPU time.
   Skipped with ``--no-cold`` (it takes about a minute).
2. Time from launching the rotor node (config/bo105_bmr.yaml, paced at real
   time) to the first PoseArray on ``beams/blade/poses`` received by this
   process, with the cache warm, ``--repeat`` times.  With ``--workspace WS``
   the node is the colcon-installed ``WS/install/bearingless_ros/lib/
   bearingless_ros/rotor_node`` started through ``WS/install/setup.sh`` (as
   ``ros2 run`` does); otherwise ``python -m bearingless_ros.ros.node`` from
   this tree.  The node publishes the initial steady state at the end of its
   start-up, so the figure is start-up plus one DDS delivery.

    python bench/cold_start_bench.py [--no-cold] [--repeat 5] [--workspace /tmp/ws] [--cache DIR]
"""
from __future__ import annotations

import argparse
import os
import random
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _compile(env: dict) -> tuple[float, float, str]:
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    run = subprocess.run([sys.executable, "-m", "bearingless_ros", "compile"], cwd=ROOT, env=env,
                         capture_output=True, text=True)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if run.returncode != 0:
        raise SystemExit(f"compile failed: {run.stderr}")
    return wall, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime), run.stdout.strip().splitlines()[-1]


def _first_pose(env: dict, workspace: Path | None) -> float:
    import rclpy
    from geometry_msgs.msg import PoseArray
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    domain = random.randint(120, 200)
    env = {**env, "ROS_DOMAIN_ID": str(domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    ctx = rclpy.Context()
    rclpy.init(args=[], context=ctx, domain_id=domain)
    node = rclpy.create_node("cold_start_bench", context=ctx)
    got: list[float] = []
    node.create_subscription(PoseArray, "/beams/blade/poses", lambda m: got.append(time.perf_counter()),
                             QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
    ex = rclpy.executors.SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    args = "--ros-args -p pacing:=1.0 -p duration:=2.0"
    if workspace is not None:
        exe = workspace / "install" / "bearingless_ros" / "lib" / "bearingless_ros" / "rotor_node"
        cmd = ["bash", "-c", f". {workspace}/install/setup.sh && exec {exe} {args}"]
    else:
        cmd = [sys.executable, "-m", "bearingless_ros.ros.node", *args.split()]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        while not got and proc.poll() is None and time.perf_counter() - t0 < 300:
            ex.spin_once(timeout_sec=0.01)
    finally:
        proc.terminate()
        err = proc.communicate(timeout=30)[1]
        node.destroy_node()
        rclpy.shutdown(context=ctx)
    if not got:
        raise SystemExit(f"no pose received; node said: {err[-2000:]}")
    if "compiling numba kernels" in err:
        print("  (the node compiled kernels: the cache was cold)")
    return got[0] - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--no-cold", action="store_true", help="skip the cold compile")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--workspace", type=Path, default=None, help="colcon workspace with bearingless_ros built")
    ap.add_argument("--cache", default=None, help="NUMBA_CACHE_DIR for the node runs (default: the user's)")
    a = ap.parse_args()
    env = dict(os.environ)
    if a.cache:
        env["NUMBA_CACHE_DIR"] = a.cache
    print(f"machine: {os.cpu_count()} cores; load average {os.getloadavg()[0]:.2f}")
    if not a.no_cold:
        with tempfile.TemporaryDirectory() as d:
            cold_env = {**env, "NUMBA_CACHE_DIR": d}
            wall, cpu, last = _compile(cold_env)
            print(f"compile, cold cache: {wall:.1f} s wall, {cpu:.1f} s CPU  [{last}]")
            wall, cpu, last = _compile(cold_env)
            print(f"compile, warm cache: {wall:.1f} s wall, {cpu:.1f} s CPU  [{last}]")
    firsts = [_first_pose(env, a.workspace) for _ in range(a.repeat)]
    src = f"colcon install in {a.workspace}" if a.workspace else "source tree"
    print(f"node ({src}) launch to first pose received, warm cache: "
          + ", ".join(f"{t:.2f}" for t in firsts) + f" s (median {sorted(firsts)[len(firsts) // 2]:.2f} s)")


if __name__ == "__main__":
    main()
