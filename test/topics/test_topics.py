"""The topic catalogue (bearingless_ros/topics): declarations, expansion for
a rotor, names matched back, the generated docs, and that no topic name is
written outside it.

References: the node's interface as docs/ros.md states it (hand-written
lists of the topics of a small rotor below, in the order the node creates
and publishes them), the node's parameter defaults, and the package's own
source for the single-source check.  No ROS process.
"""
from __future__ import annotations

import ast
import re
from types import SimpleNamespace

import pytest

from bearingless_ros import topics
from bearingless_ros.topics import docs as topic_docs

from testkit import ROOT

PACKAGE = ROOT / "bearingless_ros"


def _layout(blades=2, aero=True, clock=False):
    """A hand-built rotor: beams ``fb`` and ``bl``, a clevis of ``fb`` (member) and ``bl`` (master), the
    hub clamping ``fb``, a pitch link ``pl`` and a damper ``dp``."""
    E = topics.Element
    return topics.RotorLayout(blades=blades, beams=(E("fb"), E("bl")),
                              clevis=(E("fb", "fb/tip/hub_aligned", "clevis"), E("bl", "bl/root/hub_aligned", "clevis")),
                              hub=(E("fb", "fb/root/hub_aligned"),), pitch_links=(E("pl", "bl/node_2/hub_aligned"),),
                              dampers=(E("dp", "fb/node_3/hub_aligned"),), aerodynamics=aero, clock=clock,
                              pitch_control=True)


def _per_blade(pre):
    return [f"{pre}beams/fb/poses", f"{pre}beams/fb/section_loads", f"{pre}beams/bl/poses",
            f"{pre}beams/bl/section_loads", f"{pre}clevis/fb/wrench", f"{pre}clevis/bl/wrench", f"{pre}hub/fb/wrench",
            f"{pre}pitch_link/pl/wrench", f"{pre}dampers/dp/wrench", f"{pre}dampers/dp/state", f"{pre}aero/wrench",
            f"{pre}aero/inflow"]


def test_expand_gives_the_node_topics_in_order():
    """Two blades with aerodynamics: each blade's topics (beam by beam, then the connections, then its
    air loads), then the rotor-level ones; the inputs: rotor-level, then per blade the load and each
    beam's airloads.  One blade: the bare names."""
    out = topics.expand(_layout(), topics.OUTPUTS)
    assert [ch.name for ch in out] == (_per_blade("blade_0/") + _per_blade("blade_1/")
                                       + ["aero/rotor", "hub/rotor_speed", "hub/swashplate", "markers", "/diagnostics"])
    assert [ch.name for ch in topics.expand(_layout(), topics.INPUTS)] == [
        "rotor_speed", "swashplate", "hub/twist", "hub/accel",
        "blade_0/load", "blade_0/loads", "blade_0/beams/fb/airloads", "blade_0/beams/bl/airloads",
        "blade_1/load", "blade_1/loads", "blade_1/beams/fb/airloads", "blade_1/beams/bl/airloads"]
    one = topics.expand(_layout(blades=1, aero=False, clock=True), topics.OUTPUTS)
    assert [ch.name for ch in one] == [n for n in _per_blade("") if not n.startswith("aero/")] + [
        "hub/rotor_speed", "hub/swashplate", "markers", "/diagnostics", "/clock"]
    # each connection's messages are in its node's frame, the rest in rotor_hub; the clevis member knows its clevis
    frames = {ch.name: (ch.frame, ch.group, ch.blade, ch.element) for ch in out}
    assert frames["blade_1/clevis/bl/wrench"] == ("bl/root/hub_aligned", "clevis", 1, "bl")
    assert frames["blade_0/dampers/dp/state"] == ("fb/node_3/hub_aligned", None, 0, "dp")
    assert frames["blade_0/beams/bl/poses"][0] == frames["aero/rotor"][0] == "rotor_hub"
    assert frames["markers"][2] is None


def test_layout_of_a_system():
    """``RotorLayout.of`` reads the system: clevis members then master, hub clamps, each connection's
    node frame (root / tip / node_k of its beam)."""
    beam = lambda n: SimpleNamespace(beam=SimpleNamespace(n_points=n))   # noqa: E731
    ref = lambda b, p: SimpleNamespace(beam=b, point=p)                   # noqa: E731
    system = SimpleNamespace(
        beams=[SimpleNamespace(name="fb"), SimpleNamespace(name="bl")], layout=lambda b: beam({"fb": 5, "bl": 9}[b]),
        clevises=[SimpleNamespace(name="clevis", members=(ref("fb", 4),), master=ref("bl", 0))],
        joints=[SimpleNamespace(role="hub", slave=ref("fb", 0)), SimpleNamespace(role="clevis", slave=ref("fb", 4))],
        pitch_links=[SimpleNamespace(name="pl", horn=ref("bl", 2))], dampers=[SimpleNamespace(name="dp", a=ref("fb", 3))],
        has_aerodynamics=True, aerodynamics=SimpleNamespace(inflow="pitt_peters"))
    lay = topics.RotorLayout.of(system, blades=2)
    assert lay.clevis == _layout().clevis and lay.hub == _layout().hub
    assert lay.pitch_links == _layout().pitch_links and lay.dampers == _layout().dampers
    assert lay.beams == _layout().beams and lay.pitt_peters and lay.aerodynamics and lay.pitch_control


@pytest.mark.parametrize("ns", ["", "/ns", "/a/b"])
def test_match_reads_back_every_expanded_name(ns):
    """Every concrete topic of a two-blade and a one-blade rotor, under a namespace, is matched back to
    its topic, namespace, blade and element (absolute topics belong to no namespace)."""
    for lay in (_layout(), _layout(blades=1, clock=True)):
        for ch in topics.expand(lay):
            full = ch.name if ch.topic.absolute else f"{ns}/{ch.name}"
            m = topics.match(full, ns)
            assert m is not None, full
            one_blade = lay.blades == 1
            assert (m.topic, m.blade, m.element) == (ch.topic, None if one_blade else ch.blade, ch.element), full
            assert m.namespace == (None if ch.topic.absolute else ns), full


def test_match_hand_cases():
    m = topics.match("/ns/hub/rotor_speed")
    assert (m.topic, m.namespace) == (topics.HUB_ROTOR_SPEED, "/ns")          # not rotor_speed under /ns/hub
    assert topics.match("/ns/hub/rotor_speed", "/ns/hub").topic is topics.ROTOR_SPEED
    m = topics.match("/blade_2/beams/blade/poses")                               # a blade prefix, not a namespace
    assert (m.topic, m.namespace, m.blade, m.element) == (topics.POSES, "", 2, "blade")
    assert topics.match("/blade_2/beams/blade/poses", "/blade_2") is None
    assert topics.match("/r/blade_10/clevis/flexbeam_1/wrench").blade == 10
    assert topics.match("/r/blade_01/load").namespace == "/r/blade_01"          # not a blade index
    m = topics.match("/r/blade_3/loads")                                          # the bulk loads, not load
    assert (m.topic, m.namespace, m.blade) == (topics.LOAD_CLOUD, "/r", 3)
    assert topics.match("/diagnostics", "/anything").topic is topics.DIAGNOSTICS
    for name in ("/ns/diagnostics", "/x/airloads", "/beams/a/b/poses", "/beams//poses", "/hub/twist/x", "hub/twist"):
        assert topics.match(name) is None, name


def test_declarations_are_complete():
    keys = [t.key for t in topics.TOPICS]
    assert len(set(keys)) == len(keys)
    names = [t.pattern for t in topics.TOPICS]
    assert len(set(names)) == len(names)
    tables = {t.name for t in topics.TABLES}
    for t in topics.TOPICS:
        assert t.type_name.count("/msg/") == 1, t.key
        assert (t.placeholder is None) == (t.element is None), t.key
        assert t.when in (None, "aerodynamics", "rotor_aero", "lead", "lead_pitch_control", "lead_clock",
                          "rotor_sums"), t.key
        assert t.doc and "\n" not in t.doc, t.key
        if t.direction == topics.OUTPUT:
            assert t.decode is None and t.qos is topics.OUTPUT_QOS, t.key
            assert (t.encode is None) == (t is topics.DIAGNOSTICS), t.key
        else:
            assert t.encode is None and t.decode is not None and t.qos is topics.INPUT_QOS, t.key
            assert t.rate is topics.INPUT_RATE, t.key
        if t.log is not None:
            assert set(t.log.tables) <= tables, t.key
    fed = {name for t in topics.TOPICS if t.log for name in t.log.tables}
    assert fed == tables
    for table in topics.TABLES:
        for key in re.findall(r"\{(\w+)\}", table.doc):
            assert key in topics.BY_KEY, (table.name, key)


def test_node_parameters_are_the_catalogue_defaults():
    """The rate groups' and QoS depths' parameters exist in the node with the defaults the catalogue
    (and the sweep runner's recordings) assume."""
    from bearingless_ros.ros.node import PARAMETERS
    from bearingless_ros.ros.parameters import default_detail_rate
    for group in topics.RATE_GROUPS:
        if group.parameter is not None:
            default = PARAMETERS[group.parameter][0]
            if group is topics.DETAIL_RATE:       # 0: the divisor of publish_rate nearest 10 Hz
                default = default_detail_rate(PARAMETERS["publish_rate"][0])
            assert default == group.default_hz, group.name
    for qos in (topics.OUTPUT_QOS, topics.INPUT_QOS):
        assert PARAMETERS[qos.depth_parameter][0] == qos.default_depth


def test_docs_topic_tables_are_generated():
    """docs/ros.md's Subscriptions and Publications tables are the catalogue's (tools/gen_config_docs.py);
    docs/logs.md lists the topics read."""
    text = (ROOT / "docs" / "ros.md").read_text()
    assert topic_docs.ros_reference(text) == text, "regenerate the topic tables: python tools/gen_config_docs.py"
    for name in topic_docs.SECTIONS:
        assert f"<!-- BEGIN generated: {name}" in text
    assert topic_docs.topics_read_table() in (ROOT / "docs" / "logs.md").read_text()
    with pytest.raises(ValueError, match="no generated section"):
        topic_docs.splice("no markers here", "publications", "")


# ------------------------------------------------------------------ one source for topic names
_WILD = "\x00"                    # an f-string's replacement field in a literal's skeleton
#: calls whose string arguments are topic names
_TOPIC_CALLS = {"_publisher", "_sub", "_publish", "create_publisher", "create_subscription", "topic", "write",
                "get_publishers_info_by_topic", "get_subscriptions_info_by_topic"}


def _samples():
    """``[(topic, concrete name)]`` of every topic under namespaces and blade prefixes, in catalogue
    order, then every ``/``-boundary suffix of those names (``/poses``, ``E/poses``, ...)."""
    full, tails = [], []
    for t in topics.TOPICS:
        names = []
        for pre in (("", "blade_1/") if t.per_blade else ("",)):
            name = t.name("E" if t.placeholder else None, pre)
            names += [name] if t.absolute else [name, f"/{name}", f"/ns/{name}"]
        for name in names:
            full.append((t, name))
            tails += [(t, name[i + k:]) for i, c in enumerate(name) if c == "/" for k in (0, 1)]
    return full + tails


_SAMPLES = _samples()
_LEAVES = {t: t.pattern.rsplit("/", 1)[-1] for t in topics.TOPICS}


def _literals(tree):
    """``(line, skeleton, in a topic call)`` of every string literal: a plain string as it is, an
    f-string with ``_WILD`` for each replacement field."""
    inner = {id(v) for n in ast.walk(tree) if isinstance(n, ast.JoinedStr) for v in n.values}
    in_call = set()
    for n in ast.walk(tree):
        if isinstance(n, ast.Call):
            f = n.func
            if (f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", None)) in _TOPIC_CALLS:
                in_call |= {id(a) for a in n.args}
    for n in ast.walk(tree):
        if isinstance(n, ast.JoinedStr) and id(n) not in inner:
            text = "".join(v.value if isinstance(v, ast.Constant) else _WILD for v in n.values)
            yield n.lineno, text, id(n) in in_call
        elif isinstance(n, ast.Constant) and isinstance(n.value, str) and id(n) not in inner:
            yield n.lineno, n.value, id(n) in in_call


def _names_a_topic(text: str, in_call: bool):
    """The topic a literal's skeleton names, or None: it must full-match a concrete name (or a
    ``/``-suffix of one), with the topic's last segment written in it.  A bare word (no ``/``, no
    field: ``rotor_speed``, ``load`` are also input kinds and keys) counts only as a topic call's
    argument."""
    static = text.replace(_WILD, "")
    if "/" not in static and _WILD not in text and not in_call:
        return None
    rx = re.compile("".join(".*" if c == _WILD else re.escape(c) for c in text), re.S)
    for topic, name in _SAMPLES:
        if _LEAVES[topic] in static and rx.fullmatch(name):
            return topic
    return None


def _offences(source: str) -> list:
    tree = ast.parse(source)
    return [(line, text.replace(_WILD, "{}"), t.key) for line, text, call in _literals(tree)
            if (t := _names_a_topic(text, call)) is not None]


def test_the_name_check_finds_topic_names_and_only_those():
    """The check itself: the ways the node, the reader and the sweeps wrote topic names before the
    catalogue are found (one per line below); words that are also topic names, probe names and prose
    are not."""
    bad = """
pub(f"{pre}beams/{b.name}/poses")
pub(f"{pre}clevis/{ref.beam}/wrench")
x = "/diagnostics"
self._publisher("markers", T, "t")
rec.topic("/hub/rotor_speed", "std_msgs/msg/Float64")
name = f"{ns}/swashplate"
s = t.endswith("/airloads")
r = f"{pre}load"
w = f"/beams/{name}/section_loads"
self._sub("rotor_speed", Float64, "std_msgs/msg/Float64", handler)
"""
    assert sorted(line for line, _, _ in _offences(bad)) == list(range(2, 12))
    assert [key for _, _, key in _offences('x = f"{pre}beams/{b}/poses"')] == ["poses"]
    good = """
received = {"rotor_speed": 0, "load": 0, "swashplate": 0, "airloads": 0}; kind = "markers"
names = [f"pitch_link/{p.name}/{k}", f"aero/{k}", "aero/thrust", f"received_{kind}", "rotor_speed_rad_s"]
desc = "largest accepted |linear| velocity on hub/twist (m/s)"; line = f"  load {pre}{frame} F {f!r} N"
doc = '``blade_prefix(k, n) + "beams/blade/poses"`` is the topic'; frame = "blade/tip/hub_aligned"
"""
    assert _offences(good) == []


@pytest.mark.slow
def test_topic_names_are_written_only_in_the_catalogue():
    """No module of the package outside ``topics/`` writes a topic name (or the tail of one) as a
    string literal: they ask the catalogue."""
    offences = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if path.parent.name == "topics":
            continue
        offences += [f"{path.relative_to(ROOT)}:{line}: {text!r} ({key})"
                     for line, text, key in _offences(path.read_text())]
    assert not offences, "topic names outside bearingless_ros/topics:\n" + "\n".join(offences)
