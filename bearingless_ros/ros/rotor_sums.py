"""The ``rotor_sums`` executable: the rotor-level sums of a rotor split over
processes, from one place.

    python -m bearingless_ros.ros.rotor_sums --ros-args -p config_file:=config/bo105_rotor.yaml

Each node of a split rotor (``blades``) publishes its own blades' topics;
a sum over every blade cannot come from any of them.  This node subscribes
to every blade's hub reactions (``hub/<beam>/wrench``) and, with built-in
aerodynamics, air-load resultants (``aero/wrench``) and the rotor speed
(``hub/rotor_speed``), and once every blade's messages of one kind and
stamp have arrived publishes with that stamp:

* ``hub/wrench``: sum_k sum_b (F_kb, M_kb + r_kb x F_kb), the hub
  reactions about the hub centre, ``rotor_hub`` components, with r_kb the
  clamped root of beam b of blade k (its undeformed point turned by psi_k:
  a clamped root does not move in the hub frame);
* ``aero/rotor``: (thrust, torque, power) as the node of the whole rotor
  publishes it (``topics.encoders.aero_rotor``): the mean over the blades
  of ``aerodynamics.blades`` times each blade's thrust ``F_z`` and torque
  ``-M_z``, the power that torque times the last ``hub/rotor_speed`` received.

Latency: a sum goes out as the last blade's message of its stamp arrives,
i.e. when the slower node has published that stamp, plus one delivery
(docs/ros.md, "One rotor across processes").  A stamp some blade never
completes (a node stopped) is dropped once ``KEEP`` later stamps are
pending.  Lifecycle, signals and exit codes as ``rotor_node``
(``lifecycle.run_node``).
"""
from __future__ import annotations

import math
import sys

from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

from .. import codec, topics
from ..configuration.model_config import load_config
from ..configuration.build import build_system
from ..rotor.arrangement import azimuth_matrix, blade_azimuth
from .endpoints import message_class
from .lifecycle import run_node
from .parameters import _str, default_config

__all__ = ["RotorSums", "RotorSumsNode", "main"]

#: stamps waiting for a blade's message before the oldest is dropped
KEEP = 200


def _cross(r, f) -> tuple:
    return (r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0])


class _ByStamp:
    """The messages of a set of channels by stamp, until every channel's of
    a stamp is in; a stamp left behind by a later complete one, or the
    oldest beyond ``KEEP`` pending, is dropped."""

    def __init__(self, names) -> None:
        self.names = set(names)
        self._pending: dict[int, dict] = {}
        self.dropped = 0

    def add(self, name: str, stamp: int, value) -> dict | None:
        got = self._pending.setdefault(stamp, {})
        got[name] = value
        if len(got) < len(self.names):
            if len(self._pending) > KEEP:
                del self._pending[min(self._pending)]
                self.dropped += 1
            return None
        del self._pending[stamp]
        for old in [s for s in self._pending if s < stamp]:      # older stamps cannot complete any more
            del self._pending[old]
            self.dropped += 1
        return got


class RotorSums:
    """The sums over a rotor's blades by stamp (no ROS).

    ``hub``: the hub-reaction channels (``topics.Channel`` of ``HUB_WRENCH``,
    every blade's), ``roots``: {channel name: r (3,) m, the clamped root in
    ``rotor_hub``}; ``aero``: the ``AERO_WRENCH`` channels (empty without
    built-in aerodynamics); ``nb``: ``aerodynamics.blades`` (a blade's
    rotor thrust is nb times its own, ``AeroState.rotor_thrust``).  The two
    sums complete on their own: the hub reactions are state topics (every
    publish slot), the air loads detail topics (``detail_rate``)."""

    def __init__(self, hub: list, roots: dict, aero: list, nb: int = 1) -> None:
        self._hub = [ch.name for ch in hub]
        self._aero = [ch.name for ch in aero]
        self._roots = roots
        self._nb = int(nb)
        self._hubs, self._airs = _ByStamp(self._hub), _ByStamp(self._aero)
        self.rotor_speed = math.nan         # rad/s, the last hub/rotor_speed
        self.published = 0                  # hub sums published
        self.published_aero = 0             # air-load sums published

    @property
    def dropped(self) -> int:
        """Stamps dropped incomplete, of either sum."""
        return self._hubs.dropped + self._airs.dropped

    def add(self, name: str, stamp: int, force, moment) -> tuple:
        """Take a blade's wrench of channel ``name`` at ``stamp`` (ns); returns
        ``(hub_total, aero_rotor)``, each None until every blade's message of
        its kind and stamp is in: (force N, moment N m) and (thrust N,
        torque N m, power W)."""
        if name in self._hubs.names:
            got = self._hubs.add(name, stamp, (force, moment))
            if got is None:
                return None, None
            self.published += 1
            return self.hub_total(got), None
        got = self._airs.add(name, stamp, (force, moment))
        if got is None:
            return None, None
        self.published_aero += 1
        return None, self.aero_rotor(got)

    def hub_total(self, got: dict) -> tuple:
        f, m = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
        for name in self._hub:
            force, moment = got[name]
            arm = _cross(self._roots[name], force)
            for j in range(3):
                f[j] += force[j]
                m[j] += moment[j] + arm[j]
        return tuple(f), tuple(m)

    def aero_rotor(self, got: dict) -> tuple:
        """The sums of ``encoders.aero_rotor`` in its order: mean over blades
        of (nb T_k, nb Q_k, nb Q_k Omega)."""
        rotor = [0.0, 0.0, 0.0]
        n = len(self._aero)
        for name in self._aero:
            force, moment = got[name]
            nb_t = self._nb * force[2]
            nb_q = self._nb * -moment[2]
            for j, v in enumerate((nb_t, nb_q, nb_q * self.rotor_speed)):
                rotor[j] += v / n
        return tuple(rotor)


def hub_roots(system, n_blades: int) -> dict:
    """{``hub/<beam>/wrench`` name: its clamped root in ``rotor_hub``} of every blade."""
    layout = topics.RotorLayout.of(system, n_blades)
    points = {j.slave.beam: j.slave.point for j in system.joints if j.role == "hub"}
    roots = {}
    for ch in topics.expand(layout, (topics.HUB_WRENCH,)):
        x = system.layout(ch.element).beam.mesh.x_points[points[ch.element]]
        roots[ch.name] = tuple(float(v) for v in azimuth_matrix(blade_azimuth(ch.blade, n_blades)) @ x)
    return roots


class RotorSumsNode(Node):
    """ROS 2 node publishing ``RotorSums`` (module docstring)."""

    def __init__(self, stop=None, **kwargs) -> None:
        super().__init__("rotor_sums", **kwargs)
        self.declare_parameter("config_file", "", _str("model YAML of the split rotor (docs/config.md); empty = "
                                                       "the shipped config/bo105_bmr.yaml"))
        path = self.get_parameter("config_file").value or default_config()
        cfg = load_config(path)
        system = build_system(cfg)[0]
        n = cfg.n_blades
        layout = topics.RotorLayout.of(system, n, rotor_sums=True)
        hub = topics.expand(layout, (topics.HUB_WRENCH,))
        aero = topics.expand(layout, (topics.AERO_WRENCH,))
        nb = system.aerodynamics.blades if system.has_aerodynamics else n
        self.sums = RotorSums(hub, hub_roots(system, n), aero, nb=nb)
        self.done = False
        qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE)
        out = {t: topics.expand(layout, (t,)) for t in (topics.HUB_TOTAL, topics.AERO_ROTOR)}
        self._total = out[topics.HUB_TOTAL][0]
        self._aero = out[topics.AERO_ROTOR][0] if aero else None
        self._pubs = {ch.name: self.create_publisher(message_class(ch.topic.type_name), ch.name, qos)
                      for ch in (self._total, self._aero) if ch is not None}
        for ch in hub + aero:
            self.create_subscription(message_class(ch.topic.type_name), ch.name,
                                     lambda data, name=ch.name: self._on_wrench(name, data), qos, raw=True)
        if aero:
            speed = topics.HUB_ROTOR_SPEED.name()
            self.create_subscription(message_class(topics.HUB_ROTOR_SPEED.type_name), speed, self._on_speed, qos,
                                     raw=True)
        self.get_logger().info(f"summing the hub reactions of {n} blade(s) of {cfg.name!r} ({len(hub)} topics)"
                               + (" and their air loads" if aero else ""))

    def _on_speed(self, data: bytes) -> None:
        self.sums.rotor_speed = codec.read_float64(data)

    def _on_wrench(self, name: str, data: bytes) -> None:
        try:
            stamp, _, force, moment = codec.read_wrench_stamped(data)
        except codec.WireError:
            return
        total, rotor = self.sums.add(name, stamp, force, moment)
        if total is not None:
            self._pubs[self._total.name].publish(codec.wrench_stamped(stamp, self._total.frame, *total))
        if rotor is not None:
            self._pubs[self._aero.name].publish(codec.vector3_stamped(stamp, self._aero.frame, rotor))

    def close(self) -> None:
        pass

    def summary(self) -> str:
        return (f"rotor_sums: {self.sums.published} hub sums and {self.sums.published_aero} air-load sums "
                f"published, {self.sums.dropped} stamps dropped incomplete")


def main(args: list[str] | None = None) -> int:
    """Entry point of ``rotor_sums`` (``lifecycle.run_node``: SIGINT, SIGTERM
    end it cleanly; exit status 0, or 2 for what it refuses)."""
    return run_node(RotorSumsNode, args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
