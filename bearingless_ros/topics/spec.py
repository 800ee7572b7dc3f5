"""The records a topic is declared with (``catalogue.py``, ``tables.py``).

A ``Topic`` is one input or output of the rotor node: its name pattern
(relative to the node's namespace, with a ``{placeholder}`` for the layout
element it runs over and, with ``per_blade``, the ``blade_<k>/`` prefix of
an N > 1 rotor), message type, QoS, rate group, the encoder that writes its
CDR bytes from a rotor state, the decoder of an input, what the log reader
makes of it and the line that documents it.  Everything that names a topic
asks its ``Topic``: the node's publishers and subscriptions, the recorder's
channels, the log reader, the sweep runner and the docs' topic tables.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

__all__ = ["RateGroup", "TopicQos", "LogSeries", "LogTable", "Topic", "OUTPUT", "INPUT"]

OUTPUT, INPUT = "output", "input"       # Topic.direction


@dataclass(frozen=True)
class RateGroup:
    """Topics published at one rate: the node parameter that sets it (Hz of
    simulated time; None for inputs, which come as they are sent), its
    default and how docs/ros.md states it."""

    name: str
    parameter: str | None
    default_hz: float | None
    doc: str


@dataclass(frozen=True)
class TopicQos:
    """QoS of a topic's publisher or subscription: KEEP_LAST with the depth
    of node parameter ``depth_parameter`` (default ``default_depth``),
    RELIABLE or BEST_EFFORT, VOLATILE or TRANSIENT_LOCAL."""

    depth_parameter: str
    default_depth: int
    reliable: bool = True
    transient_local: bool = False


@dataclass(frozen=True)
class LogSeries:
    """What the log reader (``logs.RunLog.load``) makes of a topic: the
    ``RunData`` attribute ``field`` holds a ``Series`` of ``values(msg)``
    (a decoded message to a float or a tuple of floats: ``codec`` accessors)
    with ``columns`` and ``unit``; ``keyed`` ``"element"``: a dict keyed
    ``[blade_<k>/]<element>``, ``"blade"``: a dict keyed by the blade index,
    None: one series.  ``frames``: the ``RunData`` attribute that gets each
    message's header frame id; ``every``: thinned by ``load(every=k)``.
    ``tables``: the log tables (``tables.py``) it feeds, for the docs."""

    field: str
    values: Callable | None
    columns: tuple[str, ...] = ()
    unit: str = ""
    keyed: str | None = None
    frames: str | None = None
    every: bool = False
    tables: tuple[str, ...] = ()


@dataclass(frozen=True)
class LogTable:
    """One table of ``log export`` / ``RunData.to_frame`` (docs/logs.md):
    ``doc`` with ``{key}`` standing for the name pattern of topic ``key``,
    and the columns ``(name with unit, meaning)``."""

    name: str
    doc: str
    columns: tuple[tuple[str, str], ...]


@dataclass(frozen=True)
class Topic:
    """One input or output of the rotor node (module docstring).

    key : the catalogue's name for it (``poses``; an input's is the kind
        the node counts it under, ``received_<key>`` on /diagnostics)
    pattern : name relative to the node's namespace, ``{element}`` where
        the layout element's name goes (``beams/{beam}/poses``); a leading
        ``/`` makes it absolute (``/diagnostics``)
    type_name : ``pkg/msg/Type``
    direction : ``OUTPUT`` (published) or ``INPUT`` (subscribed)
    rate : the rate group it is published at (``rates.INPUT_RATE`` for inputs)
    doc : its meaning, the docs/ros.md table's text
    per_blade : one per blade, under ``blade_<k>/`` with N > 1 blades
    element : the layout elements it runs over (``RotorLayout``: ``beams``,
        ``clevis``, ``hub``, ``pitch_links``, ``dampers``), None: one
    when : the ``RotorLayout`` flag it exists under (``aerodynamics``,
        ``pitch_control``, ``clock``), None: always
    encode : ``encode(state, channel, stamp_ns) -> bytes`` from a rotor
        state (``encoders.RotorState``); None for an input and for a topic
        the node writes from its own figures (/diagnostics)
    decode : an input's CDR bytes to values (a ``codec`` ``read_*``)
    log : what the log reader makes of it (None: not read into series)
    frame : the frame of its values, as the README's topic table writes it
        (``—`` for none)
    units : the SI units of its values, as that table writes them
    """

    key: str
    pattern: str
    type_name: str
    direction: str
    rate: RateGroup
    qos: TopicQos
    doc: str
    per_blade: bool = False
    element: str | None = None
    when: str | None = None
    encode: Callable | None = None
    decode: Callable | None = None
    log: LogSeries | None = None
    frame: str = "—"
    units: str = "—"

    @property
    def absolute(self) -> bool:
        return self.pattern.startswith("/")

    @property
    def placeholder(self) -> str | None:
        """The ``{...}`` field of the pattern (``beam``, ``name``), or None."""
        start = self.pattern.find("{")
        return None if start < 0 else self.pattern[start + 1:self.pattern.index("}", start)]

    def name(self, element: str | None = None, prefix: str = "") -> str:
        """The concrete relative name for ``element`` under blade ``prefix``
        (``blades.blade_prefix``: ``""`` or ``blade_<k>/``)."""
        field = self.placeholder
        return prefix + (self.pattern if field is None else self.pattern.replace("{" + field + "}", element))

    def display(self, prefix: bool = True) -> str:
        """The pattern as the docs write it: ``[blade_<k>/]beams/<beam>/poses``
        (``prefix`` False: without the blade prefix)."""
        field = self.placeholder
        text = self.pattern if field is None else self.pattern.replace("{" + field + "}", f"<{field}>")
        return ("[blade_<k>/]" if prefix and self.per_blade else "") + text

    @property
    def short_type(self) -> str:
        """``pkg/Type`` (the docs' form of ``pkg/msg/Type``)."""
        return self.type_name.replace("/msg/", "/")
