"""Pacing under an input flood (issue 14): the node's lag with and without it.

The rotor node (its own process, real DDS on localhost) on
config/bo105_bmr.yaml (one blade) at 425 RPM from the steady state,
``pacing`` 1.0, 100 Hz state topics, recording on.  This process floods
``load`` and ``rotor_speed`` with ``--rate`` messages per second each for
``--seconds`` (default the issue's 10 kHz for 10 s), the message mix of
test/ros/test_node_abuse.py (valid ones, values at and beyond the limits,
subnormals, malformed bytes, past/future stamps).  The same run without
the flood (one valid message per topic per 10 ms) is the baseline, on the
same machine just before.  Reported per run: the node's worst lag during
the flood window (sampled from /diagnostics at 10 Hz) and overall, late
publish cycles, input batches that hit ``input_budget``, messages sent /
received / rejected, and the node's memory growth over the flood.
Goal (issue 14): lag within one publish period (10 ms).

    python bench/abuse_bench.py [--rate 10000] [--seconds 10]
"""
from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

import common
import numpy as np

sys.path.insert(0, str(common.ROOT / "test"))
from test_node_abuse import MAX_FORCE, MAX_MOMENT, _load_pool, _speed_pool  # noqa: E402
from test_ros_node import Peer, _finish, start_node  # noqa: E402

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import WrenchStamped  # noqa: E402
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from std_msgs.msg import Float64  # noqa: E402

CFG = common.ROOT / "config" / "bo105_bmr.yaml"
OMEGA = 44.506
DT = 2 * np.pi / OMEGA / 360


def _rss_mb(pid: int) -> float:
    with open(f"/proc/{pid}/status") as fh:
        for line in fh:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return math.nan


def _diag(msg) -> dict:
    return {kv.key: kv.value for kv in msg.status[0].values}


def run(rate: float, seconds: float, domain: int) -> dict:
    rec = Path(tempfile.mkdtemp()) / "abuse.mcap"
    proc = start_node(domain, f"config_file:={CFG}", f"initial_rotor_speed:={OMEGA}", f"rotor_speed_command:={OMEGA}",
                      "pacing:=1.0", f"duration:={seconds + 8.0}", f"time_step:={DT}", f"record_path:={rec}",
                      "diagnostics_rate:=10.0", f"max_load_force:={MAX_FORCE}", f"max_load_moment:={MAX_MOMENT}",
                      f"max_rotor_speed:={1.5 * OMEGA}", env={"ROS_PYTHON_CHECK_FIELDS": "0"})
    peer = Peer(domain)
    rng = np.random.default_rng(14)
    # speeds around the nominal one (the test's pool is for the small rotor's 20 rad/s)
    speeds = [(r, d) for r, d in _speed_pool(rng) if r != "accepted"]
    from rclpy.serialization import serialize_message
    speeds += [("accepted", serialize_message(Float64(data=float(OMEGA + rng.uniform(-0.3, 0.3)))))
               for _ in range(40)]
    loads = _load_pool(rng)
    sent = {"load": 0, "rotor_speed": 0}
    lag_in_flood = []
    try:
        qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        pl = peer.node.create_publisher(WrenchStamped, "/load", qos)
        ps = peer.node.create_publisher(Float64, "/rotor_speed", qos)
        peer.pubs["/load"] = pl
        peer.sub("/diagnostics", DiagnosticArray)
        peer.wait_for_node(proc, "/load", timeout=300.0)
        peer.spin(60.0, lambda: len(peer.msgs["/diagnostics"]) > 10)
        peer.spin(2.0)
        n0 = len(peer.msgs["/diagnostics"])
        rss0 = _rss_mb(proc.pid)
        per = max(1, int(rate / 100))
        t0 = time.monotonic()
        frame = k = 0
        while frame < 100 * seconds:
            for _ in range(per):
                pl.publish(loads[k % len(loads)][1])
                ps.publish(speeds[k % len(speeds)][1])
                k += 1
            sent["load"] += per
            sent["rotor_speed"] += per
            frame += 1
            while True:
                peer.executor.spin_once(timeout_sec=max(0.0, t0 + 0.01 * frame - time.monotonic()))
                if time.monotonic() >= t0 + 0.01 * frame:
                    break
        span = time.monotonic() - t0
        rss1 = _rss_mb(proc.pid)
        lag_in_flood = [float(_diag(d)["lag_s"]) for d in peer.msgs["/diagnostics"][n0:]]
        peer.spin(seconds + 60.0, lambda: proc.poll() is not None)
    finally:
        peer.close()
        code, out, err = _finish(proc)
    last = _diag(peer.msgs["/diagnostics"][-1])
    return {"node_exit_code": code, "send_rate_per_topic_hz": sent["load"] / span,
            "max_lag_in_flood_s": max(lag_in_flood) if lag_in_flood else math.nan,
            "median_lag_in_flood_s": float(np.median(lag_in_flood)) if lag_in_flood else math.nan,
            "max_lag_s": float(last["max_lag_s"]), "late_publish_cycles": int(last["late_publish_cycles"]),
            "worst_late_cycle": last.get("worst_late_cycle", ""),
            "input_overload_batches": int(last["input_overload_batches"]),
            "loads_sent": sent["load"], "loads_received": int(last["received_load"]),
            "speeds_sent": sent["rotor_speed"], "speeds_received": int(last["received_rotor_speed"]),
            "rejected_inputs": int(last["rejected_inputs"]), "rss_growth_in_flood_MB": rss1 - rss0,
            "cycle_costs": next((ln.strip() for ln in out.splitlines() if "per publish cycle" in ln), "")}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rate", type=float, default=10000.0, help="messages per second per topic (default 10000)")
    ap.add_argument("--seconds", type=float, default=10.0, help="length of the flood (default 10 s)")
    ap.add_argument("--flood-only", action="store_true", help="skip the 100 Hz baseline run")
    args = ap.parse_args(argv)
    print(common.machine().replace(", 1 core", "") + "; node and this process share the machine's cores")
    base = {"node_exit_code": 0}
    if not args.flood_only:
        print("baseline (100 Hz per topic):")
        base = run(100.0, args.seconds, 95)
        common.print_values(base)
    print(f"flood ({args.rate:g} Hz per topic for {args.seconds:g} s):")
    flood = run(args.rate, args.seconds, 96)
    common.print_values(flood)
    ok = flood["max_lag_in_flood_s"] <= 0.01
    print(f"  goal: lag within one publish period (10 ms) during the flood: {'met' if ok else 'NOT met'}")
    return 0 if base["node_exit_code"] == flood["node_exit_code"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
