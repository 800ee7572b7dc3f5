"""The node's publishers and raw input subscriptions, made from the topic
catalogue for its rotor, and the bytes that pass through them.

``Endpoints`` creates a publisher for every output channel and a raw (CDR
bytes) subscription for every input channel of ``topics.expand``, with the
QoS the catalogue gives each topic (``qos``: its depth from the node's
parameters), announces each channel to the recording with that QoS, and
lists them all for the graph audit (``endpoints``).  ``listened`` says
which outputs have a subscriber (``LISTENERS_S``); ``publish`` sends and
records the bytes of an output; ``drain`` takes every input waiting in the
subscriptions' queues, within a budget of wall time, and hands the bytes to
the handlers (``inputs.InputHandlers``), recording those that are the
topic's type.

The endpoints carry no rclpy event handlers (``graph_audit.NO_EVENTS``;
``GraphAudit.check_endpoints`` warns of incompatible ones instead).
"""
from __future__ import annotations

import importlib
import math
import time
from typing import Callable

import rclpy
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from .. import codec, topics
from ..recording import Qos
from .graph_audit import NO_EVENTS

__all__ = ["Endpoints", "message_class", "LISTENERS_S"]

#: wall s between two readings of the outputs' subscriber counts (``listened``): a reading costs about
#: 0.6 us a publisher (80 of them for four blades of bo105_rotor.yaml), so reading them at every publish
#: cycle would cost 50 us of each 10 ms; a subscriber gets a topic at most this much later than DDS
#: matched it (what it misses of a volatile topic before its match it would miss anyway)
LISTENERS_S = 0.05


def message_class(type_name: str):
    """The rclpy message class of ``pkg/msg/Type``."""
    pkg, _, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


class Endpoints:
    """Every publisher and input subscription of ``node`` (an rclpy ``Node``)
    for the rotor ``layout`` (``topics.RotorLayout``).

    ``params``: the node's parameters by name (the QoS depths);
    ``recorder``: the ``SplitRecorder`` or None; ``handler(ch)``: the
    callback of an input channel's bytes (True: they are the topic's type,
    record them); ``cost``: the publish cycle's costs (``messages``,
    ``recording``: s, summed); ``pacer``: the node's ``Pacer`` (the stamps'
    epoch); ``flood``: its ``FloodBudget`` (the budget of a drain between
    timer ticks, and the wall time drains take); ``sim_time()``: the
    simulated time of the last finished batch (s); ``publish_period``: s."""

    def __init__(self, node: Node, layout, *, params: dict, recorder, handler: Callable, cost: dict, pacer,
                 flood, sim_time: Callable[[], float], publish_period: float) -> None:
        self.node = node
        self.recorder = recorder
        self._params = params
        self._cost = cost
        self._pacer = pacer
        self._flood = flood
        self._sim_time = sim_time
        self._period = publish_period
        self._profiles: dict = {}        # topics.TopicQos -> QoSProfile (``qos``)
        self.pubs: dict = {}             # name -> (publisher, resolved name)
        self.endpoints: list = []        # (topic, type, publisher?) of every publisher and subscription
        self.inputs: list = []           # (subscription, on_bytes) of every input
        self.intake: Node | None = None  # the hidden node of the subscriptions only the drain takes
        self.overloads = 0               # drains that left inputs waiting (input_budget)
        self.between = 0.0               # wall s taking inputs between ticks (the node resets it)
        self._heard: dict = {}           # name -> an output has a subscriber (``listened``)
        self._heard_until = -math.inf    # the steady wall s until which ``_heard`` holds
        self.outputs = topics.expand(layout, topics.OUTPUTS)
        for ch in self.outputs:
            self._publisher(ch)
        for ch in topics.expand(layout, topics.INPUTS):
            # airload subscriptions are only taken by the timer's drain (``_subscription``, ``wake``)
            self._subscription(ch, handler(ch), wake=ch.topic is not topics.AIRLOADS)

    # ------------------------------------------------------------------ set-up
    def qos(self, q: topics.TopicQos) -> QoSProfile:
        """The profile of a catalogue QoS (KEEP_LAST, its depth parameter's value)."""
        profile = self._profiles.get(q)
        if profile is None:
            profile = self._profiles[q] = QoSProfile(
                history=HistoryPolicy.KEEP_LAST, depth=int(self._params[q.depth_parameter]),
                reliability=ReliabilityPolicy.RELIABLE if q.reliable else ReliabilityPolicy.BEST_EFFORT,
                durability=DurabilityPolicy.TRANSIENT_LOCAL if q.transient_local else DurabilityPolicy.VOLATILE)
        return profile

    def _recorded(self, ch: topics.Channel, full: str) -> None:
        """The recording's channel of a topic, with the QoS it is offered or taken with."""
        if self.recorder:
            q = ch.topic.qos
            self.recorder.topic(full, ch.topic.type_name, Qos(reliable=q.reliable, transient_local=q.transient_local,
                                                              depth=self.qos(q).depth))

    def _publisher(self, ch: topics.Channel) -> None:
        """A publisher of a catalogue topic without rclpy's per-endpoint event handlers."""
        pub = self.node.create_publisher(message_class(ch.topic.type_name), ch.name, self.qos(ch.topic.qos),
                                         event_callbacks=PublisherEventCallbacks(**NO_EVENTS))
        full = self.node.resolve_topic_name(ch.name)
        self.pubs[ch.name] = (pub, full)
        self.endpoints.append((full, ch.topic.type_name, True))
        self._recorded(ch, full)

    def _subscription(self, ch: topics.Channel, handler, wake: bool = True) -> None:
        """A raw (CDR bytes) input subscription of a catalogue topic: the
        bytes are recorded as they arrived and decoded by its ``decode``.
        ``drain`` takes everything that is waiting before each batch of
        steps (every timer tick); when a message arrives while the node
        idles between ticks, the executor hands it over and the same drain
        takes everything else waiting, so that a burst costs one executor
        round trip, not one per message, and the subscription's queue
        (``input_queue_depth``) is emptied as the messages come, not once
        per publish period.

        ``wake=False``: the subscription belongs to the hidden intake node
        that no executor waits on, so it is only taken by the drain of each
        timer tick (at most 2 ms later).  rclpy rebuilds the wait set of
        every subscription at every executor round trip (500 per second with
        the 2 ms tick): 16 more subscriptions in it cost 15 - 24 % of a core
        with no message arriving (docs/performance.md, "Airloads over
        topics"); in the intake node they cost 1 - 5 %."""
        full = self.node.resolve_topic_name(ch.name)
        self._recorded(ch, full)

        def on_bytes(data, stamp=None, full=full):
            # bytes that are not the topic's type are counted, not recorded (a reader of the file would fail on them)
            if handler(data) and self.recorder:
                self.record(full, data, self.input_stamp() if stamp is None else stamp)

        def on_arrival(data):
            w0 = time.monotonic()
            on_bytes(data)
            self.drain(self._flood.between_ticks(self._sim_time(), self._period))
            self.between += time.monotonic() - w0

        events = SubscriptionEventCallbacks(**NO_EVENTS)
        msg_type, qos = message_class(ch.topic.type_name), self.qos(ch.topic.qos)
        if wake:
            sub = self.node.create_subscription(msg_type, ch.name, on_arrival, qos, raw=True, event_callbacks=events)
        else:
            sub = self._intake_node().create_subscription(msg_type, full, on_arrival, qos, raw=True,
                                                          event_callbacks=events)
        self.endpoints.append((full, ch.topic.type_name, False))
        self.inputs.append((sub, on_bytes))

    def _intake_node(self) -> Node:
        """The hidden node (``_<name>_intake``, same namespace, not spun)
        holding the subscriptions that only the timer's drain takes; it takes
        the resolved topic names and no command-line arguments."""
        if self.intake is None:
            node = self.node
            self.intake = rclpy.create_node(f"_{node.get_name()}_intake", namespace=node.get_namespace(),
                                            context=node.context, use_global_arguments=False,
                                            enable_rosout=False, start_parameter_services=False)
        return self.intake

    def helpers(self) -> list:
        """The node's hidden helper nodes (``GraphAudit``: their endpoints are the node's own)."""
        return [n for n in (self.intake,) if n is not None]

    def destroy(self) -> None:
        """Destroy the intake node (the node's own endpoints go with the node)."""
        intake, self.intake = self.intake, None
        if intake is not None:
            intake.destroy_node()

    # ------------------------------------------------------------------ bytes
    def input_stamp(self) -> int:
        """The stamp (ns) of an input taken now: the time it takes effect from."""
        return codec.stamp_ns(self._pacer.epoch + self._sim_time())

    def listened(self) -> dict:
        """{name: True if the output has a subscriber}, the counts read
        again once ``LISTENERS_S`` of wall time has passed since the last
        reading."""
        now = time.monotonic()
        if now >= self._heard_until:
            self._heard = {name: pub.get_subscription_count() > 0 for name, (pub, _) in self.pubs.items()}
            self._heard_until = now + LISTENERS_S
        return self._heard

    def publish(self, name: str, data: bytes, stamp_ns: int, cost: dict | None = None, send: bool = True) -> None:
        """Publish CDR bytes (``codec``; ``send`` False: only record them)
        and record the same bytes at ``stamp_ns``; the time goes into the
        publish cycle's costs (``cycle_costs``) unless ``cost`` is given
        (another sink: /diagnostics is not part of the cycle)."""
        pub, full = self.pubs[name]
        w0 = time.perf_counter()
        if send:
            pub.publish(data)
        w1 = time.perf_counter()
        cost = self._cost if cost is None else cost
        cost["messages"] += w1 - w0
        if self.recorder:
            self.record(full, data, stamp_ns)
            cost["recording"] += time.perf_counter() - w1

    def record(self, full: str, data: bytes, stamp_ns: int) -> None:
        """Record (a recorder fault is handled inside ``SplitRecorder``:
        the file is finished as far as the disk lets it, recording pauses
        or stops, ``notify`` logs it)."""
        self.recorder.write(full, data, stamp_ns)

    def drain(self, budget: float = math.inf) -> int:
        """Take every input message waiting in the subscriptions' queues
        (they fill while the node steps), or as many as ``budget`` s of wall
        time allows, shared by the subscriptions (a flood beyond what the
        node can take in its pacing waits for the next batch; counted in
        ``input_overload_batches``); returns how many."""
        n = 0
        w0 = time.monotonic()
        stamp = self.input_stamp()                          # the time the inputs take effect from
        share = budget / len(self.inputs)
        over = False
        for sub, on_bytes in self.inputs:
            take = sub.handle.take_message
            typ = sub.msg_type
            end = time.monotonic() + share
            k = 0
            with sub.handle:
                while True:
                    taken = take(typ, True)
                    if taken is None:
                        break
                    on_bytes(taken[0], stamp)
                    k += 1
                    if not k & 31 and time.monotonic() > end:
                        over = True
                        break
            n += k
        self.overloads += over
        self._flood.spent(time.monotonic() - w0)
        return n
