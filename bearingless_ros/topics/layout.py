"""The catalogue's name patterns for one rotor, and back from a name to its topic.

``RotorLayout`` says what a rotor has that topics run over (blades, beams,
clevis members, hub clamps, pitch links, dampers, built-in aerodynamics)
and which of its blades one node steps (``stepped``: a rotor split over
processes, each publishing its blades' topics under the whole rotor's
names; rotor-level sums come from ``rotor_sums``, the summing node);
``expand(layout)`` gives its concrete topics (``Channel``) in the
catalogue's order; ``match(name)`` finds the topic, namespace, blade and
element of a concrete (resolved) name, as the log reader needs.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import NamedTuple

from .naming import blade_prefix
from .catalogue import TOPICS
from .frames import HUB_FRAME, node_frame
from .spec import Topic

__all__ = ["Element", "RotorLayout", "Channel", "TopicMatch", "expand", "match", "matches"]


class Element(NamedTuple):
    """One thing a topic pattern runs over: its ``name`` (the pattern's
    placeholder), the ``frame`` id of its messages and, for a clevis member,
    the ``group`` (clevis) it belongs to."""

    name: str
    frame: str = HUB_FRAME
    group: str | None = None


@dataclass(frozen=True)
class RotorLayout:
    """What the topics of one rotor run over (``Topic.element``, ``Topic.when``)."""

    blades: int = 1
    beams: tuple[Element, ...] = ()
    clevis: tuple[Element, ...] = ()          # every clevis's members, then its master
    hub: tuple[Element, ...] = ()             # the beams clamped to the hub
    pitch_links: tuple[Element, ...] = ()     # frame: the horn's beam node
    dampers: tuple[Element, ...] = ()         # frame: the damper's first point
    aerodynamics: bool = False                # built-in aerodynamics
    pitt_peters: bool = False                 # ... with Pitt-Peters inflow (aero/inflow carries its states)
    clock: bool = False                       # the node publishes /clock
    pitch_control: bool = False               # pitch links: the swashplate's controls are published
    stepped: tuple[int, ...] | None = None    # the blades one node of a split rotor steps (None: all)
    rotor_sums: bool = False                  # the node summing the blades' outputs (``ros.rotor_sums``)

    @classmethod
    def of(cls, system, blades: int = 1, clock: bool = False, stepped=None,
           rotor_sums: bool = False) -> "RotorLayout":
        """The layout of a ``StructuralSystem`` (each blade's) on a rotor of
        ``blades`` blades, of which a node steps ``stepped`` (None: all);
        each connection's frame is its node's hub-aligned frame."""
        def frame(ref) -> str:
            return node_frame(ref.beam, ref.point, system.layout(ref.beam).beam.n_points, True)

        aero = bool(system.has_aerodynamics)
        return cls(
            blades=blades,
            beams=tuple(Element(b.name) for b in system.beams),
            clevis=tuple(Element(m.beam, frame(m), c.name) for c in system.clevises for m in (*c.members, c.master)),
            hub=tuple(Element(j.slave.beam, frame(j.slave)) for j in system.joints if j.role == "hub"),
            pitch_links=tuple(Element(pl.name, frame(pl.horn)) for pl in system.pitch_links),
            dampers=tuple(Element(dp.name, frame(dp.a)) for dp in system.dampers),
            aerodynamics=aero, pitt_peters=aero and system.aerodynamics.inflow == "pitt_peters",
            clock=clock, pitch_control=bool(system.pitch_links),
            stepped=None if stepped is None or len(stepped) == blades else tuple(stepped), rotor_sums=rotor_sums)

    @property
    def blade_indices(self) -> tuple[int, ...]:
        """The blades whose per-blade topics this layout has."""
        return tuple(range(self.blades)) if self.stepped is None else self.stepped

    @property
    def lead(self) -> bool:
        """The node that publishes the rotor-level state (rotor speed, pitch,
        /clock): the whole rotor's, or of a split rotor the one with blade 0."""
        return self.stepped is None or 0 in self.stepped

    @property
    def lead_pitch_control(self) -> bool:
        return self.pitch_control and self.lead

    @property
    def lead_clock(self) -> bool:
        return self.clock and self.lead

    @property
    def rotor_aero(self) -> bool:
        """``aero/rotor`` from the blades' air loads: a node of the whole
        rotor (of a split rotor the summing node publishes it)."""
        return self.aerodynamics and self.stepped is None

    def prefix(self, k: int) -> str:
        """Blade k's topic prefix (``blades.blade_prefix``)."""
        return blade_prefix(k, self.blades)


@dataclass(frozen=True)
class Channel:
    """One concrete topic of a rotor: ``topic`` expanded to ``name``
    (relative to the node's namespace, blade prefix included) for ``blade``
    (None: rotor-level) and ``element`` (the placeholder's value, None
    without one), whose messages carry header frame ``frame``."""

    topic: Topic
    name: str
    blade: int | None
    element: str | None = None
    frame: str = HUB_FRAME
    group: str | None = None
    layout: RotorLayout = field(default_factory=RotorLayout, compare=False, repr=False)


def _exists(topic: Topic, layout: RotorLayout) -> bool:
    return topic.when is None or bool(getattr(layout, topic.when))


def _runs(items, key):
    """Maximal runs of consecutive ``items`` with equal ``key(item)``."""
    run: list = []
    for it in items:
        if run and key(run[-1]) != key(it):
            yield run
            run = []
        run.append(it)
    if run:
        yield run


def _elements(topic: Topic, layout: RotorLayout) -> tuple:
    return (None,) if topic.element is None else getattr(layout, topic.element)


def expand(layout: RotorLayout, topics=TOPICS) -> list[Channel]:
    """The concrete topics of ``layout`` (of those in ``topics``), in the
    catalogue's order: a run of consecutive per-blade topics is expanded
    blade by blade (blade 0's topics of the run, then blade 1's, ...), and
    within a blade, consecutive topics over the same elements element by
    element (``beams/<b>/poses`` then ``beams/<b>/section_loads`` for each
    beam).  A topic whose ``when`` flag the layout lacks has none."""
    out: list[Channel] = []
    for run in _runs(topics, lambda t: t.per_blade):
        blades = layout.blade_indices if run[0].per_blade else (None,)
        for k in blades:
            prefix = "" if k is None else layout.prefix(k)
            for group in _runs(run, lambda t: t.element):
                for e in _elements(group[0], layout):
                    for t in group:
                        if not _exists(t, layout):
                            continue
                        name = t.name(None if e is None else e.name, prefix)
                        out.append(Channel(t, name, k, None if e is None else e.name,
                                           HUB_FRAME if e is None else e.frame, None if e is None else e.group,
                                           layout))
    return out


@dataclass(frozen=True)
class TopicMatch:
    """A concrete topic name taken apart: its ``topic``, the node
    ``namespace`` it is under (``""`` for the root; ``None`` for an absolute
    topic, which belongs to no namespace), the ``blade`` of its ``blade_<k>``
    prefix (None without one) and its ``element``."""

    topic: Topic
    namespace: str | None
    blade: int | None
    element: str | None


_BLADE = r"(?:/blade_(?P<blade>0|[1-9][0-9]*))?"


def _regex(topic: Topic) -> re.Pattern:
    """``<ns>[/blade_<k>]/<pattern>`` (a namespace segment ``blade_<k>``
    right before a per-blade pattern is read as the blade prefix); an
    absolute topic's name as it is."""
    body = re.escape(topic.pattern)
    if topic.placeholder is not None:
        body = body.replace(re.escape("{" + topic.placeholder + "}"), r"(?P<element>[^/]+)")
    if topic.absolute:
        return re.compile(f"^{body}$")
    return re.compile(rf"^(?P<ns>.*?){_BLADE if topic.per_blade else ''}/{body}$")


_REGEXES = tuple((t, _regex(t)) for t in TOPICS)


def matches(name: str):
    """Every reading of ``name`` as a catalogue topic (``TopicMatch``), in catalogue order."""
    for topic, rx in _REGEXES:
        m = rx.match(name)
        if m is None:
            continue
        groups = m.groupdict()
        blade = groups.get("blade")
        yield TopicMatch(topic, groups.get("ns") if not topic.absolute else None,
                         None if blade is None else int(blade), groups.get("element"))


def match(name: str, namespace: str | None = None) -> TopicMatch | None:
    """The catalogue topic of the resolved name ``name`` (the first reading
    in catalogue order: ``/ns/hub/rotor_speed`` is ``hub/rotor_speed`` under
    ``/ns``, not ``rotor_speed`` under ``/ns/hub``), or None; with
    ``namespace``, only a reading under that namespace (or an absolute topic)."""
    for m in matches(name):
        if namespace is None or m.namespace is None or m.namespace == namespace:
            return m
    return None
