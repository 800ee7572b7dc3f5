"""Real-time benchmark of the whole rotor (issue 9), the way a stack runs it.

The rotor node (its own process, real DDS on localhost) on
config/bo105_rotor.yaml (4 BO-105/BMR blades) at 425 RPM from the steady
state, ``pacing`` 1.0, all state topics at 100 Hz, recording on.  This
process is the stack: it subscribes to every blade's pose and clevis
topics and sends 20 load targets per blade at 100 Hz (one ``load`` message
per target per 10 ms frame on each ``blade_<k>/load``; a slowly varying
force on every blade node and the flexbeam tips).  To load the machine the
way a compiled stack would, not the way Python message building would, it
writes the load messages' CDR bytes directly (``ros/codec.py``, checked byte
for byte against rclpy's serialisation) and counts the state messages as
raw bytes.  With ``--bulk`` it sends the same loads as one ``loads``
PointCloud2 per blade per frame instead (docs/ros.md, "Loads in bulk"; the
node counts them per load, so the figures compare).

Layouts (``--layouts 1,2``, the default: both, in turn): the whole rotor
in one node process, and the blades split over P node processes with the
summing node, as ``bearingless-rotor rotor --processes P`` starts them
(``ros.launcher.commands``; a shared ``start_time``).  ``--loads
target,bulk`` runs each layout with each kind of loads.

Reported, one table row per run: blades, processes, the real-time factor
and maximum lag of the slowest node process (/diagnostics), late publish
cycles (all processes), state messages received per topic per second here
(the minimum over the topics), load messages sent against received /
applied by the nodes and lost, the CPU left idle on the machine's cores
over the run (/proc/stat), the CPU cores of the node processes and of this
stack.  Goal (issue 27): RTF >= 0.999, lag within one publish period in
>= 99.9 % of cycles, >= 99 Hz per topic, no load lost, >= 25 % CPU left.

    python bench/realtime_bench.py [--duration 60] [--layouts 1,2] [--loads target,bulk] [--param NAME:=VALUE]
    python bench/realtime_bench.py --duration 20 --compare default --compare 'time_step:=7.843e-4' [--repeat 3]

Each run is preceded by a speed probe of the machine (``common.speed_probe``,
us per blade-step): the VM's speed moves by up to ~1.5x within minutes, so
``--compare`` runs its variants in turns in one window and prints them side
by side.
"""
from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import common
import numpy as np
import yaml

sys.path.insert(0, str(common.ROOT / "test"))
from test_ros_node import _DOMAINS, _STARTED, Peer, _env, _finish, start_node  # noqa: E402

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import PoseArray, WrenchStamped  # noqa: E402
from sensor_msgs.msg import PointCloud2  # noqa: E402
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from bearingless_ros import codec  # noqa: E402

OMEGA = 44.506
DT = 2 * np.pi / OMEGA / 360
#: wall s from the start of a split rotor's processes to its simulated time 0 (their start_time)
START_DELAY_S = 10.0


def _cpu() -> tuple[float, float]:
    """(idle, total) jiffies of all cores."""
    f = Path("/proc/stat").read_text().splitlines()[0].split()[1:]
    v = [float(x) for x in f]
    return v[3] + v[4], sum(v[:8])


def _proc_cpu(pid: int) -> float:
    """CPU seconds (user + system) a process has used so far (/proc/<pid>/stat)."""
    try:
        f = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return float("nan")
    return (float(f[11]) + float(f[12])) / os.sysconf("SC_CLK_TCK")


def _targets() -> list[str]:
    """20 load targets of one blade: blade nodes 1..16 (hub-aligned), flexbeam tips, torque-tube tip."""
    return ([f"blade/node_{k}/hub_aligned" for k in range(5, 21)]
            + ["flexbeam_1/tip/hub_aligned", "flexbeam_2/tip/hub_aligned", "torque_tube/tip/hub_aligned",
               "blade/node_4/hub_aligned"])


def _hub_joints(cfg) -> list[dict]:
    """The model's beams clamped to the hub (``start: clamped``), as the topics name them."""
    return [{"beam": b["name"]} for b in cfg.data["beams"] if b.get("start") == "clamped"]


def _diag_by_node(msgs) -> dict:
    """{status name: {key: value}} of the last /diagnostics of each node."""
    out = {}
    for m in msgs:
        for st in m.status:
            out[st.name] = {kv.key: kv.value for kv in st.values}
    return out


def _start(domain: int, processes: int, params: list[str]) -> list[subprocess.Popen]:
    """The rotor's node processes (and with ``processes`` > 1 the summing node), as
    ``bearingless-rotor rotor`` starts them (``ros.launcher.commands``), with shared ``start_time``."""
    if processes == 1:
        return [start_node(domain, *params, env={"ROS_PYTHON_CHECK_FIELDS": "0"})]
    from bearingless_ros.configuration.model_config import load_config
    from bearingless_ros.ros.launcher import commands, node_parameters
    values = node_parameters(None, params)
    fd, params_file = tempfile.mkstemp(suffix=".yaml")
    with os.fdopen(fd, "w") as f:
        yaml.safe_dump({"/**": {"ros__parameters": values}}, f)
    n = load_config(values["config_file"]).n_blades
    procs = []
    for _, _, argv in commands(n, processes, params_file, values, start_time=time.time() + START_DELAY_S):
        procs.append(subprocess.Popen(argv, env={**_env(domain), "ROS_PYTHON_CHECK_FIELDS": "0"}, cwd=common.ROOT,
                                      stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True))
        _STARTED.append(procs[-1])
    return procs


def run(config: Path, duration: float, domain: int | None = None, n_targets: int = 20, node_params: tuple = (),
        bulk: bool = False, processes: int = 1) -> dict:
    from bearingless_ros.configuration.model_config import load_config
    if domain is None:
        domain = next(_DOMAINS)                # a domain no other run on this machine holds
    cfg = load_config(config)
    n_blades = int(cfg.data["rotor"].get("blades", 1))
    beams = [b["name"] for b in cfg.data["beams"]]
    rec = Path(tempfile.mkdtemp()) / "realtime.mcap"
    procs = _start(domain, processes, [f"config_file:={config}", f"initial_rotor_speed:={OMEGA}",
                                       f"rotor_speed_command:={OMEGA}", "pacing:=1.0", f"duration:={duration}",
                                       "publish_rate:=100.0", f"record_path:={rec}", f"time_step:={DT}",
                                       *node_params])
    nodes = procs[:processes]              # (then rotor_sums)
    peer = Peer(domain)
    counts: dict[str, int] = {}
    first: dict[str, float] = {}
    prefix = [("" if n_blades == 1 else f"/blade_{k}") for k in range(n_blades)]
    topics = [f"{p}/beams/{b}/poses" for p in prefix for b in beams]
    topics += [f"{p}/clevis/{b}/wrench" for p in prefix for b in beams]
    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    subs = []
    for tp in topics:
        counts[tp] = 0
        mtype = PoseArray if tp.endswith("poses") else WrenchStamped

        def cb(data, tp=tp):
            if counts[tp] == 0:
                first[tp] = time.monotonic()
            counts[tp] += 1
        subs.append((tp, peer.node.create_subscription(mtype, tp, cb, qos, raw=True)))
    peer.sub("/diagnostics", DiagnosticArray)
    # a split rotor: when each blade's hub reaction of a stamp and the summed hub load arrive here
    # (the stack takes them every <= 2 ms: the latency of the sums to that resolution)
    arrivals: dict[str, dict[int, float]] = {}
    timed = []
    if processes > 1:
        hub_beam = next(j["beam"] for j in _hub_joints(cfg))
        for tp in [f"{p}/hub/{hub_beam}/wrench" for p in prefix] + ["/hub/wrench"]:
            arrivals[tp] = {}
            timed.append((tp, peer.node.create_subscription(WrenchStamped, tp, lambda m: None, qos, raw=True)))
    send_qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    topic = "loads" if bulk else "load"
    pubs = [peer.node.create_publisher(PointCloud2 if bulk else WrenchStamped, f"{p}/{topic}", send_qos)
            for p in prefix]
    targets = _targets()[:n_targets]
    index = np.arange(len(targets))
    sent = 0
    try:
        for k, pub in enumerate(pubs):         # every blade's node has subscribed
            peer.pubs[f"{topic}{k}"] = pub
            peer.wait_for_node(nodes[k * processes // n_blades], f"{topic}{k}", timeout=300.0)
        peer.spin(60.0, lambda: all(counts[tp] > 0 for tp in topics))
        peer.spin(30.0, lambda: len(_diag_by_node(peer.msgs["/diagnostics"])) >= processes)
        sim0 = min(float(d["simulated_time_s"]) for d in _diag_by_node(peer.msgs["/diagnostics"]).values())
        c0 = dict(counts)
        idle0, tot0 = _cpu()
        node_cpu0, stack_cpu0 = sum(_proc_cpu(p.pid) for p in procs), _proc_cpu(os.getpid())
        t_start = time.monotonic()
        frame = 0
        zero = (0.0, 0.0, 0.0)
        while all(p.poll() is None for p in nodes) and time.monotonic() - t_start < duration + 30.0:
            t_frame = t_start + 0.01 * frame
            stamp = codec.stamp_ns(0.01 * frame)
            for k, pub in enumerate(pubs):
                if bulk:                         # the same loads, one cloud per blade
                    w = np.zeros((len(targets), 6))
                    w[:, 2] = 5.0 * np.sin(0.5 * frame * 0.01 + index + k)
                    pub.publish(codec.load_cloud(stamp, targets, index, w))
                    sent += len(targets)
                    continue
                for i, tgt in enumerate(targets):
                    fz = float(5.0 * np.sin(0.5 * frame * 0.01 + i + k))
                    pub.publish(codec.wrench_stamped(stamp, tgt, (0.0, 0.0, fz), zero))
                    sent += 1
            frame += 1
            while True:
                # the stack reads its topics the way a compiled stack would: take
                # what is waiting (raw bytes, no executor and wait set per message)
                for tp, sub in subs:
                    with sub.handle:
                        while sub.handle.take_message(sub.msg_type, True) is not None:
                            counts[tp] += 1
                for tp, sub in timed:
                    with sub.handle:
                        while (taken := sub.handle.take_message(sub.msg_type, True)) is not None:
                            arrivals[tp][codec.read_wrench_stamped(taken[0])[0]] = time.monotonic()
                now = time.monotonic()
                if now >= t_frame + 0.01:
                    break
                time.sleep(min(0.002, t_frame + 0.01 - now))
            if sim0 + time.monotonic() - t_start >= duration - 1.0:
                break                                   # stop sending a second before the node's end
        t_send_end = time.monotonic()
        c1 = dict(counts)
        idle1, tot1 = _cpu()
        node_cpu1, stack_cpu1 = sum(_proc_cpu(p.pid) for p in procs), _proc_cpu(os.getpid())
        peer.spin(duration + 60.0, lambda: all(p.poll() is not None for p in nodes))
    finally:
        peer.close()
        ended = [_finish(p) for p in procs]
    totals = [0, 0, 0, 0, 0]
    found = 0
    for code, out, err in ended[:processes]:
        m = re.search(r"inputs: (\d+) loads received: (\d+) applied, "
                      r"(\d+) superseded.*?, (\d+) pending, (\d+) rejected;", out)
        if m:
            found += 1
            totals = [a + int(b) for a, b in zip(totals, m.groups())]
    diags = list(_diag_by_node(peer.msgs["/diagnostics"]).values())
    worst = lambda key: max((float(d.get(key, "nan")) for d in diags), default=float("nan"))   # noqa: E731
    span = t_send_end - t_start
    sums = arrivals.pop("/hub/wrench", {})
    late = [t - max(a[s] for a in arrivals.values()) for s, t in sums.items() if all(s in a for a in arrivals.values())]
    rates = {tp: (c1[tp] - c0[tp]) / span for tp in topics}       # while the stack was sending
    row = {
        "blades": n_blades, "processes": processes, "topics_subscribed": len(topics),
        "load_targets_per_blade": len(targets), "bulk": bulk,
        "node_exit_code": max(abs(e[0]) for e in ended),
        "loads_sent": sent, "loads_received_by_node": totals[0] if found == processes else -1,
        "loads_applied": totals[1] if found == processes else -1, "loads_superseded": totals[2],
        "loads_rejected": totals[4],
        "lag_end_s": worst("lag_s"), "max_lag_s": worst("max_lag_s"),
        "late_publish_cycles": int(sum(int(d.get("late_publish_cycles", 0)) for d in diags)),
        "worst_late_cycle": " | ".join(d.get("worst_late_cycle", "") for d in diags),
        "real_time_factor": min((float(d.get("real_time_factor", "nan")) for d in diags), default=float("nan")),
        "stepping_real_time_factor": min((float(d.get("stepping_real_time_factor", "nan")) for d in diags),
                                         default=float("nan")),
        "publish_cycles": int(duration * 100),
        "min_rate_per_topic_hz": float(min(rates.values())), "median_rate_per_topic_hz": float(np.median(list(rates.values()))),
        "cpu_idle_fraction": float((idle1 - idle0) / (tot1 - tot0)) if tot1 > tot0 else float("nan"),
        "node_cpu_cores": float((node_cpu1 - node_cpu0) / span),
        "stack_cpu_cores": float((stack_cpu1 - stack_cpu0) / span),
        "send_span_s": float(span),
        "sums_published": len(sums),
        "sums_latency_median_ms": float(np.median(late) * 1e3) if late else float("nan"),
        "sums_latency_max_ms": float(np.max(late) * 1e3) if late else float("nan"),
        "cycle_costs": " | ".join(next((ln.strip() for ln in e[1].splitlines() if "per publish cycle" in ln), "")
                                  for e in ended[:processes]),
    }
    for code, out, err in ended:
        if code != 0:
            print(err[-3000:], file=sys.stderr)
    return row


#: the columns of the one table: (heading, row key or function of the row)
_TABLE = (
    ("blades", "blades"), ("processes", "processes"), ("loads", lambda r: "bulk" if r["bulk"] else "per target"),
    ("RTF", lambda r: f"{r['real_time_factor']:.3f}"),
    ("rate min (Hz)", lambda r: f"{r['min_rate_per_topic_hz']:.1f}"),
    ("max lag (ms)", lambda r: f"{r['max_lag_s'] * 1e3:.1f}"),
    ("late cycles", lambda r: f"{r['late_publish_cycles']} of {r['publish_cycles'] * r['processes']}"),
    ("loads sent / received / applied / lost", lambda r: f"{r['loads_sent']} / {r['loads_received_by_node']} / "
     f"{r['loads_applied']} / {r['loads_sent'] - r['loads_received_by_node']}"),
    ("CPU idle", lambda r: f"{100 * r['cpu_idle_fraction']:.1f} %"),
    ("node / stack cores", lambda r: f"{r['node_cpu_cores']:.2f} / {r['stack_cpu_cores']:.2f}"),
    ("probe (us)", lambda r: f"{r['probe_us_per_step']:.0f}"),
)


def print_table(rows: list[dict]) -> None:
    """The runs as one markdown table (docs/performance.md takes it as it is)."""
    cells = [[str(v(r) if callable(v) else r[v]) for _, v in _TABLE] for r in rows]
    print("| " + " | ".join(h for h, _ in _TABLE) + " |")
    print("|" + "---|" * len(_TABLE))
    for c in cells:
        print("| " + " | ".join(c) + " |")


def layouts(config: Path, duration: float, n_targets: int, processes: list[int], loads: list[bool],
            node_params: tuple = ()) -> list[dict]:
    """Each layout (node processes) with each kind of loads, once each in turn, each run after a
    speed probe; the rows of ``print_table``."""
    rows = []
    for bulk in loads:
        for p in processes:
            probe = common.speed_probe()
            row = run(config, duration, n_targets=n_targets, node_params=node_params, bulk=bulk, processes=p)
            row["probe_us_per_step"] = probe
            rows.append(row)
            print(f"{p} process(es), {'bulk' if bulk else 'per-target'} loads: RTF {row['real_time_factor']:.3f}, "
                  f"{row['min_rate_per_topic_hz']:.1f} Hz min, probe {probe:.0f} us; node: {row['cycle_costs']}"
                  + (f"; rotor_sums: {row['sums_published']} sums, after the last blade's hub reaction "
                     f"{row['sums_latency_median_ms']:.1f} ms median, {row['sums_latency_max_ms']:.1f} ms max"
                     if p > 1 else ""), flush=True)
    return rows


#: the figures ``--compare`` sets side by side
_COMPARED = ("real_time_factor", "stepping_real_time_factor", "min_rate_per_topic_hz", "max_lag_s",
             "late_publish_cycles", "cpu_idle_fraction", "node_cpu_cores", "stack_cpu_cores", "probe_us_per_step")


def _params(text: str) -> tuple:
    """``NAME:=VALUE`` items of one ``--compare`` variant (spaces or commas between; ``default``: none)."""
    items = tuple(t for t in text.replace(",", " ").split() if t != "default")
    for t in items:
        if ":=" not in t:
            raise SystemExit(f"realtime_bench: --compare: {t!r} is not NAME:=VALUE")
    return items


def compare(config: Path, duration: float, n_targets: int, variants: list[str], repeat: int,
            bulk: bool = False) -> None:
    """Run each variant ``repeat`` times, taking turns (every other round
    backwards), each run after a speed probe of the machine
    (``common.speed_probe``); print every run, then each figure's median
    [min .. max] per variant side by side.  On this VM the same run moves
    by up to ~1.5x from minute to minute: only variants measured in turns
    in the same window are compared."""
    runs: dict[str, list[dict]] = {v: [] for v in variants}
    for r in range(repeat):
        order = variants if r % 2 == 0 else variants[::-1]
        for v in order:
            probe = common.speed_probe()
            row = run(config, duration, n_targets=n_targets, node_params=_params(v), bulk=bulk)
            row["probe_us_per_step"] = probe
            runs[v].append(row)
            lost = row["loads_sent"] - row["loads_received_by_node"]
            print(f"round {r + 1} [{v}]: RTF {row['real_time_factor']:.3f}, {row['min_rate_per_topic_hz']:.1f} Hz "
                  f"per topic (min), idle {100 * row['cpu_idle_fraction']:.1f} %, node {row['node_cpu_cores']:.2f} / "
                  f"stack {row['stack_cpu_cores']:.2f} cores, loads {row['loads_sent']} sent, {lost} not received, "
                  f"max lag {row['max_lag_s'] * 1e3:.1f} ms, probe {probe:.1f} us/step", flush=True)
    width = max(26, max(len(v) for v in variants) + 2)
    print(f"medians [min .. max] of {repeat} runs each ({duration:g} s, in turns):")
    print(f"  {'':<28}" + "".join(f"{v:>{width}}" for v in variants))
    for key in _COMPARED:
        print(f"  {key:<28}" + "".join(f"{common.spread([float(row[key]) for row in runs[v]]):>{width}}"
                                       for v in variants))


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=60.0, help="simulated (= wall) seconds")
    ap.add_argument("--config", type=Path, default=common.ROOT / "config" / "bo105_rotor.yaml")
    ap.add_argument("--targets", type=int, default=20, help="load targets per blade (1..20)")
    ap.add_argument("--param", action="append", default=[], metavar="NAME:=VALUE",
                    help="another node parameter (e.g. overlap_stepping:=false), repeatable")
    ap.add_argument("--layouts", default="1,2", metavar="P,...",
                    help="node processes of each layout, run in turn (default 1,2: one process, then the blades "
                         "split over two as bearingless-rotor rotor --processes 2 starts them)")
    ap.add_argument("--processes", type=int, default=None, help="one layout only (= --layouts P)")
    ap.add_argument("--loads", default="target", metavar="KIND,...",
                    help="target (one `load` message per target), bulk (one `loads` cloud per blade per frame) "
                         "or target,bulk: each layout with each, in turn")
    ap.add_argument("--compare", action="append", default=[], metavar="'NAME:=VALUE ...'",
                    help="a variant of node parameters ('default': none), repeatable: the variants run in turns "
                         "(--repeat times each) and their figures are printed side by side")
    ap.add_argument("--repeat", type=int, default=3, help="runs of each --compare variant (default 3)")
    ap.add_argument("--bulk", action="store_true", help="= --loads bulk")
    a = ap.parse_args()
    print(common.machine().replace(", 1 core", ", 2 cores (node and stack share them)"))
    n_targets = max(1, min(20, a.targets))
    if a.compare:
        if a.param:
            raise SystemExit("realtime_bench: give the parameters of each variant in its --compare, not --param")
        compare(a.config, a.duration, n_targets, a.compare, max(1, a.repeat), bulk=a.bulk)
        sys.exit(0)
    kinds = ["bulk"] if a.bulk else [k.strip() for k in a.loads.split(",")]
    if set(kinds) - {"target", "bulk"}:
        raise SystemExit(f"realtime_bench: --loads takes target, bulk or both, got {a.loads!r}")
    procs = [a.processes] if a.processes else [int(v) for v in a.layouts.split(",")]
    rows = layouts(a.config, a.duration, n_targets, procs, [k == "bulk" for k in kinds], tuple(a.param))
    print(f"\n{a.duration:g} s each, pacing 1.0, recording on; the stack subscribes to every pose and clevis topic "
          f"and sends {n_targets} load targets per blade at 100 Hz; RTF and lag: the slowest node process; node "
          "cores: every node process (and rotor_sums); probe: time_bench --probe before the run")
    print_table(rows)
    for r in rows:
        print(f"worst late cycle ({r['processes']} process(es), {'bulk' if r['bulk'] else 'per target'}): "
              f"{r['worst_late_cycle'] or 'none'}")
