"""The topic tables of docs/ros.md, docs/logs.md and the README, rendered from the catalogue.

docs/ros.md keeps its prose; each generated table sits between the marker
lines ``<!-- BEGIN generated: <name> ... -->`` and ``<!-- END generated:
<name> -->`` and ``ros_reference`` rewrites what is between them
(``python tools/gen_config_docs.py``; the tests check the checked-in file).
"""
from __future__ import annotations

import re

from .catalogue import INPUTS, OUTPUTS, TOPICS
from .spec import Topic

__all__ = ["subscriptions_table", "publications_table", "topics_read_table", "ros_reference", "splice",
           "SECTIONS", "readme_topics_table", "readme_reference"]


def _cell(text: str) -> str:
    return text.replace("\n", " ")


def subscriptions_table() -> str:
    """docs/ros.md, Subscriptions: topic, type, meaning of every input."""
    rows = ["| topic | type | meaning |", "|---|---|---|"]
    rows += [f"| `{t.display(prefix=False)}` | {t.short_type} | {_cell(t.doc)} |" for t in INPUTS]
    return "\n".join(rows)


def publications_table() -> str:
    """docs/ros.md, Publications: topic, type, rate, meaning of every output."""
    rows = ["| topic | type | rate | meaning |", "|---|---|---|---|"]
    rows += [f"| `{t.display(prefix=False)}` | {t.short_type} | {t.rate.doc} | {_cell(t.doc)} |" for t in OUTPUTS]
    return "\n".join(rows)


def _read_into(t: Topic) -> str:
    log = t.log
    key = {"element": "[key]", "blade": "[k]"}.get(log.keyed, "")
    field = f"`{log.field}{key}`"
    if log.frames:
        field += f", `{log.frames}`"
    return field


def topics_read_table() -> str:
    """docs/logs.md, Topics: every topic the log reader makes series of,
    the ``RunData`` attribute and the tables it goes into."""
    rows = ["| topic | type | `RunData` | tables |", "|---|---|---|---|"]
    for t in TOPICS:
        if t.log is None:
            continue
        tables = ", ".join(f"`{name}`" for name in t.log.tables)
        rows.append(f"| `{t.display()}` | {t.short_type} | {_read_into(t)} | {tables} |")
    return "\n".join(rows)


def readme_topics_table() -> str:
    """README, Topics at a glance: name, type, in/out, frame, units and rate
    of every input, then every output (one screen; docs/ros.md has the rest)."""
    rows = ["| topic | type | in/out | frame | units | rate |", "|---|---|---|---|---|---|"]
    for t in INPUTS + OUTPUTS:
        way = "in" if t in INPUTS else "out"
        rows.append(f"| `{t.display()}` | {t.short_type} | {way} | {t.frame} | {t.units} | {t.rate.doc} |")
    return "\n".join(rows)


def readme_reference(text: str) -> str:
    """README ``text`` with its generated topic table rendered anew."""
    return splice(text, "topics", readme_topics_table())


#: the generated sections of docs/ros.md
SECTIONS = {"subscriptions": subscriptions_table, "publications": publications_table}


def splice(text: str, name: str, body: str) -> str:
    """``text`` with what is between the markers of section ``name`` replaced by ``body``."""
    rx = re.compile(rf"(<!-- BEGIN generated: {re.escape(name)}\b[^\n]*-->\n).*?(<!-- END generated: "
                    rf"{re.escape(name)} -->)", re.S)
    if not rx.search(text):
        raise ValueError(f"no generated section {name!r} (<!-- BEGIN generated: {name} ... --> ... "
                         f"<!-- END generated: {name} -->)")
    return rx.sub(lambda m: m.group(1) + body + "\n" + m.group(2), text, count=1)


def ros_reference(text: str) -> str:
    """docs/ros.md ``text`` with its generated topic tables rendered anew."""
    for name, render in SECTIONS.items():
        text = splice(text, name, render())
    return text
