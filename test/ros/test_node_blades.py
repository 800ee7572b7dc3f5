"""The N-blade node (issue 9), with real DDS and a separate node process.

Reference: blade 0's own published state turned by psi_k = 2 pi k / N about
hub z (computed here with numpy), for blades that carry the same blade-frame
loads; tolerance 1e-9 m.  A load sent to one blade's topic must reach that
blade only; the recording must hold every blade and ``log info`` list them.
"""
from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from testkit import ROOT
from test_ros_node import Peer, _DOMAINS, _finish, start_node

pytestmark = pytest.mark.ros
rclpy = pytest.importorskip("rclpy")

from geometry_msgs.msg import PoseArray, WrenchStamped  # noqa: E402
from std_msgs.msg import Float64  # noqa: E402

THREE = ROOT / "test" / "data" / "small_rotor_3.yaml"


def _rz(psi: float) -> np.ndarray:
    c, s = math.cos(psi), math.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _stamp(m) -> int:
    return m.header.stamp.sec * 10**9 + m.header.stamp.nanosec


@pytest.mark.slow
def test_three_blades_publish_rotated_states_and_loads_stay_on_their_blade(tmp_path):
    """Blades 0 and 1 carry the same (the model's) tip load in their blade
    frames; blade 2 gets a different one over its own topic.  At every common stamp blade 1's node positions equal
    blade 0's turned by 120 deg (1e-9 m) and its quaternions the turned ones;
    blade 2 differs (its load reached it, and only it)."""
    domain = next(_DOMAINS)
    rec = tmp_path / "three.mcap"
    # 5 s: DDS discovery of the peer's pose subscriptions can take ~2 s on a loaded machine (what is
    # published before they match is not delivered), and > 100 common stamps are asked for below
    proc = start_node(domain, f"config_file:={THREE}", "pacing:=1.0", "duration:=5.0", "time_step:=0.001",
                      "initial_rotor_speed:=20.0", "rotor_speed_command:=20.0", f"record_path:={rec}")
    peer = Peer(domain)
    try:
        for k in range(3):
            peer.sub(f"/blade_{k}/beams/blade/poses", PoseArray)
            peer.sub(f"/blade_{k}/clevis/flexbeam_1/wrench", WrenchStamped)
            peer.pub(f"/blade_{k}/load", WrenchStamped)
        peer.sub("/hub/rotor_speed", Float64)
        peer.wait_for_node(proc, "/blade_2/load")
        for k in range(3):
            assert peer.wait_for_subscribers(f"/blade_{k}/load")
        peer.wait_until_node_hears(proc)                 # the load below is sent once
        # blades 0 and 1 keep the model's own tip load (each in its blade frame); only blade 2 gets a
        # new one (two topics' messages can reach the node in different batches, so sending the same
        # load to blades 0 and 1 would not make them step with the same inputs)
        w = WrenchStamped()
        w.header.frame_id = "blade/tip"                   # follower: blade-frame components
        w.wrench.force.z = -45.0
        peer.pubs["/blade_2/load"].publish(w)
        assert peer.spin(60.0, lambda: proc.poll() is not None)
    finally:
        peer.close()
        code, out, err = _finish(proc)
    assert code == 0, err
    poses = {k: {_stamp(m): m for m in peer.msgs[f"/blade_{k}/beams/blade/poses"]} for k in range(3)}
    common = sorted(set(poses[0]) & set(poses[1]) & set(poses[2]))
    assert len(common) > 100, {k: len(v) for k, v in poses.items()}
    assert len(peer.msgs["/hub/rotor_speed"]) > 100      # rotor-level topic, no prefix
    R = _rz(2 * math.pi / 3)
    qz = np.array([math.cos(math.pi / 3), 0.0, 0.0, math.sin(math.pi / 3)])     # (w, x, y, z) of Rz(120 deg)

    def arrays(m):
        p = np.array([[q.position.x, q.position.y, q.position.z] for q in m.poses])
        o = np.array([[q.orientation.w, q.orientation.x, q.orientation.y, q.orientation.z] for q in m.poses])
        return p, o

    moved = 0
    for s in common:
        p0, o0 = arrays(poses[0][s])
        p1, o1 = arrays(poses[1][s])
        p2, _ = arrays(poses[2][s])
        assert np.abs(p1 - p0 @ R.T).max() < 1e-9
        w0, v0 = o0[:, :1], o0[:, 1:]
        turned = np.hstack([qz[0] * w0 - v0 @ qz[1:, None],
                            qz[0] * v0 + w0 * qz[1:] + np.cross(np.broadcast_to(qz[1:], v0.shape), v0)])
        assert np.abs(np.abs(np.sum(turned * o1, axis=1)) - 1.0).max() < 1e-9      # same rotation (q ~ -q)
        moved += np.abs(p2 - p0 @ _rz(4 * math.pi / 3).T).max() > 1e-4
    assert moved > len(common) // 2          # blade 2's own load made it differ
    assert "load blade_2/blade/tip F [0.0, 0.0, -45.0]" in out
    assert "load blade_1/blade/tip F" not in out              # nothing was sent to blade 1
    info = subprocess.run([sys.executable, "-m", "bearingless_ros", "log", "info", str(rec)], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert info.returncode == 0, info.stderr
    for k in range(3):
        assert f"blade_{k}" in info.stdout
