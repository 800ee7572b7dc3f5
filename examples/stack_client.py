"""A minimal simulation-stack client of the rotor node (docs/tutorials/stack.md).

Sends a rotor speed command (``rotor_speed``, rad/s) and a point load
(``load``: a ``WrenchStamped`` whose frame id names the beam node and the
axes of the wrench), and reads the node's outputs: the beam's poses
(``beams/<beam>/poses``, ``rotor_hub``, m) and the load the blade carries at
the clevis (``clevis/<beam>/wrench``, N and N m in the frame its header
names).  It prints the tip and the clevis wrench before the load, and again
``--duration`` s of simulated time later.

Like a stack in lock-step with the node, it publishes its inputs once for
every poses message it receives: a load holds until the next one on the same
target replaces it, so sending the same values again changes nothing, and
the first messages that DDS may drop before the node has matched this
client's publishers are sent again at the next frame.

    .venv/bin/python examples/stack_client.py --force 0 0 -2000 --speed 44.506
    .venv/bin/python examples/stack_client.py --help

ROS arguments go after ``--ros-args`` (``-r __ns:=/rotor`` for a node in a
namespace).  Exit code 0 when it saw the run through, 1 when the node did not
answer within ``--timeout`` s of wall time.
"""
from __future__ import annotations

import argparse
import sys
import time

import rclpy
from geometry_msgs.msg import PoseArray, WrenchStamped
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64


def _stamp(header) -> float:
    """A header stamp in s (the node stamps its outputs with simulated time
    plus the start epoch, or with the stack's clock under ``use_sim_time``)."""
    return header.stamp.sec + 1e-9 * header.stamp.nanosec


def _vec(v) -> str:
    return "[" + ", ".join(f"{c:+.4e}" for c in (v.x, v.y, v.z)) + "]"


def _line(tag: str, t0: float, poses: PoseArray, wrench: WrenchStamped) -> str:
    tip = poses.poses[-1].position
    return (f"{tag} t = {_stamp(poses.header) - t0:6.3f} s  tip {_vec(tip)} m ({poses.header.frame_id})  "
            f"clevis F {_vec(wrench.wrench.force)} N  M {_vec(wrench.wrench.torque)} N m "
            f"({wrench.header.frame_id})")


class StackClient:
    """Publishes the inputs, keeps the latest outputs, and knows when it has
    seen ``duration`` s of simulated time since its first input."""

    def __init__(self, node, beam: str, clevis: str, target: str, force, moment, speed: float | None,
                 duration: float) -> None:
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)   # the node's inputs are reliable
        self.load_pub = node.create_publisher(WrenchStamped, "load", qos)
        self.speed_pub = node.create_publisher(Float64, "rotor_speed", qos)
        node.create_subscription(PoseArray, f"beams/{beam}/poses", self._on_poses, qos)
        node.create_subscription(WrenchStamped, f"clevis/{clevis}/wrench", self._on_wrench, qos)
        self.load = WrenchStamped()
        self.load.header.frame_id = target
        f, m = self.load.wrench.force, self.load.wrench.torque
        f.x, f.y, f.z = (float(v) for v in force)
        m.x, m.y, m.z = (float(v) for v in moment)
        self.speed = speed
        self.duration = duration
        self.wrench: WrenchStamped | None = None
        self.before: tuple[PoseArray, WrenchStamped] | None = None
        self.after: tuple[PoseArray, WrenchStamped] | None = None
        self._poses: PoseArray | None = None
        self._last_frame: float | None = None

    def _on_wrench(self, msg: WrenchStamped) -> None:
        self.wrench = msg
        self._update()

    def _on_poses(self, msg: PoseArray) -> None:
        self._poses = msg
        self._update()

    def _update(self) -> None:
        """Once the poses and the clevis wrench of one time have both arrived
        (one publication of the node): the first such pair is the state
        before any input of this client; each pair is a frame, at which the
        inputs are sent; the pair ``duration`` s after the first ends the
        run."""
        if self._poses is None or self.wrench is None or self.after is not None:
            return
        t = _stamp(self._poses.header)
        if _stamp(self.wrench.header) != t or t == self._last_frame:
            return
        self._last_frame = t
        if self.before is None:
            self.before = (self._poses, self.wrench)
        elif t - _stamp(self.before[0].header) >= self.duration - 1e-9:
            self.after = (self._poses, self.wrench)
            return
        self.load_pub.publish(self.load)
        if self.speed is not None:
            self.speed_pub.publish(Float64(data=float(self.speed)))

    @property
    def done(self) -> bool:
        return self.after is not None


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv if argv is None else argv
    ros_args = rclpy.utilities.remove_ros_args(argv)
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--target", default="blade/tip/hub_aligned",
                   help="frame id of the load: <beam>/<node> (follower, section axes) or "
                        "<beam>/<node>/hub_aligned (rotor_hub axes); default %(default)s")
    p.add_argument("--force", type=float, nargs=3, default=(0.0, 0.0, -2000.0), metavar=("FX", "FY", "FZ"),
                   help="load force, N (default 0 0 -2000)")
    p.add_argument("--moment", type=float, nargs=3, default=(0.0, 0.0, 0.0), metavar=("MX", "MY", "MZ"),
                   help="load moment, N m (default 0 0 0)")
    p.add_argument("--speed", type=float, default=None, help="rotor speed command, rad/s (default: none sent)")
    p.add_argument("--beam", default="blade", help="beam whose poses are read (default %(default)s)")
    p.add_argument("--clevis", default="blade", help="beam whose clevis wrench is read (default %(default)s)")
    p.add_argument("--duration", type=float, default=1.0,
                   help="simulated time to watch after the first input, s (default %(default)s)")
    p.add_argument("--timeout", type=float, default=60.0, help="wall time to wait for the node, s")
    args = p.parse_args(ros_args[1:])

    rclpy.init(args=argv)
    node = rclpy.create_node("stack_client")
    client = StackClient(node, args.beam, args.clevis, args.target, args.force, args.moment, args.speed,
                         args.duration)
    executor = rclpy.executors.SingleThreadedExecutor()
    executor.add_node(node)
    try:
        end = time.monotonic() + args.timeout
        while not client.done and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        if not client.done:
            what = "no outputs" if client.before is None else "not enough simulated time"
            print(f"stack_client: {what} from the node within {args.timeout:g} s "
                  f"(is it running, on this ROS_DOMAIN_ID?)", file=sys.stderr)
            return 1
        t0 = _stamp(client.before[0].header)
        print(_line("before:", t0, *client.before))
        print(_line("after: ", t0, *client.after))
        a, b = client.before[0].poses[-1].position, client.after[0].poses[-1].position
        f = client.load.wrench.force
        print(f"tip moved [{b.x - a.x:+.4e}, {b.y - a.y:+.4e}, {b.z - a.z:+.4e}] m in {args.duration:g} s "
              f"under F [{f.x:+.4e}, {f.y:+.4e}, {f.z:+.4e}] N on {args.target}")
        return 0
    except KeyboardInterrupt:
        return 130
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
