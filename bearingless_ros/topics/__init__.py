"""The rotor node's topics, each declared once: name pattern, type, QoS, rate
group, encoder, decoder, log series and tables, doc line.

    from bearingless_ros import topics
    layout = topics.RotorLayout.of(system, blades=4)
    for ch in topics.expand(layout):          # every concrete topic, in order
        ch.name, ch.topic.type_name, ch.topic.qos
    topics.match("/rotor/blade_2/clevis/flexbeam_1/wrench")   # -> CLEVIS_WRENCH, "/rotor", 2, "flexbeam_1"

- ``spec``: the records (``Topic``, ``RateGroup``, ``TopicQos``, ``LogSeries``, ``LogTable``);
- ``catalogue``: the declarations (``TOPICS``: ``OUTPUTS`` then ``INPUTS``);
- ``layout``: patterns expanded for a rotor (``expand``) and names matched back (``match``);
- ``encoders``: the CDR bytes of each output from a rotor state (through ``codec``);
- ``frames``: the frame ids; ``tables``: the log tables; ``docs``: the docs' topic tables.

The node (``ros/node.py``), the recorder's channels, the log reader
(``logs/``), the sweep runner's recordings (``sweeps/case.py``) and the
topic tables of docs/ros.md and docs/logs.md are driven by it; no topic
name is written anywhere else (test_topics.py checks).
"""
from .catalogue import (AERO_INFLOW, AERO_ROTOR, AERO_WRENCH, AIRLOADS, BY_KEY, CLEVIS_WRENCH, CLOCK, DAMPER_STATE,
                        DAMPER_WRENCH, DETAIL_RATE, DIAGNOSTICS, DIAGNOSTICS_RATE, HUB_ACCEL, HUB_ROTOR_SPEED,
                        HUB_SWASHPLATE, HUB_TOTAL, HUB_TWIST, HUB_WRENCH, INPUT_QOS, INPUT_RATE, INPUTS, LOAD,
                        LOAD_CLOUD,
                        MARKERS, MARKERS_RATE, OUTPUT_QOS, OUTPUTS, PITCH_LINK_WRENCH, POSES, RATE_GROUPS,
                        ROTOR_SPEED, SECTION_LOADS, STATE_RATE, SWASHPLATE, TOPICS)
from .encoders import RotorState, section_table
from .frames import HUB_FRAME, SHAFT_FRAME, node_frame
from .layout import Channel, Element, RotorLayout, TopicMatch, expand, match, matches
from .spec import INPUT, OUTPUT, LogSeries, LogTable, RateGroup, Topic, TopicQos
from .tables import TABLES, render_doc

__all__ = [
    "Topic", "RateGroup", "TopicQos", "LogSeries", "LogTable", "INPUT", "OUTPUT",
    "TOPICS", "OUTPUTS", "INPUTS", "BY_KEY", "RATE_GROUPS", "STATE_RATE", "DETAIL_RATE", "MARKERS_RATE",
    "DIAGNOSTICS_RATE", "INPUT_RATE", "OUTPUT_QOS", "INPUT_QOS",
    "POSES", "SECTION_LOADS", "CLEVIS_WRENCH", "HUB_WRENCH", "PITCH_LINK_WRENCH", "DAMPER_WRENCH", "DAMPER_STATE",
    "AERO_WRENCH", "AERO_INFLOW", "AERO_ROTOR", "HUB_TOTAL", "HUB_ROTOR_SPEED", "HUB_SWASHPLATE", "MARKERS",
    "DIAGNOSTICS",
    "CLOCK", "ROTOR_SPEED", "SWASHPLATE", "HUB_TWIST", "HUB_ACCEL", "LOAD", "LOAD_CLOUD", "AIRLOADS",
    "RotorLayout", "Element", "Channel", "TopicMatch", "expand", "match", "matches",
    "RotorState", "section_table", "HUB_FRAME", "SHAFT_FRAME", "node_frame", "TABLES", "render_doc",
]
