"""Override paths: a sweep's address of one field of a model, scenario or
analysis settings (``rotor.rotor_speed``, ``snubbers[0].stiffness_translation``,
``beams[name=blade].point_loads[0].force``).

``parse_path`` takes a path apart into tokens; ``apply_override`` follows
them through parsed YAML data alongside the file format's schema and sets
the field, or says with ``PathError`` which part of the path leads nowhere.
Plain functions of data and schemas: ``spec`` uses them to expand a sweep
into cases.
"""
from __future__ import annotations

import re
from typing import Any

from ..configuration.schema import Choice, ListOf, Matrix, Number, Record, Spec, Vector

__all__ = ["PathError", "apply_override", "parse_path", "path_unit"]

_NAME_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


class PathError(ValueError):
    """An override path that does not parse or does not lead to a field."""


def parse_path(text: str) -> list[tuple]:
    """Tokens of an override path: ``("field", name)``, ``("index", k)``,
    ``("select", field, value)``; ``PathError`` when it does not parse."""
    if not isinstance(text, str) or not text.strip():
        raise PathError("empty override path")
    tokens: list[tuple] = []
    i, n = 0, len(text)
    while True:
        m = _NAME_RE.match(text, i)
        if m is None:
            raise PathError(f"expected a field name at character {i + 1} of {text!r}")
        tokens.append(("field", m.group()))
        i = m.end()
        while i < n and text[i] == "[":
            j = text.find("]", i)
            if j < 0:
                raise PathError(f"unclosed '[' in {text!r}")
            inner = text[i + 1:j].strip()
            if re.fullmatch(r"\d+", inner):
                tokens.append(("index", int(inner)))
            elif "=" in inner:
                k, v = (p.strip() for p in inner.split("=", 1))
                if not _NAME_RE.fullmatch(k) or not v:
                    raise PathError(f"[{inner}] in {text!r}: a selector is [field=value], e.g. [name=blade]")
                tokens.append(("select", k, v))
            else:
                raise PathError(f"[{inner}] in {text!r}: expected an index [k] (k >= 0) or a selector "
                                "[field=value]")
            i = j + 1
        if i == n:
            return tokens
        if text[i] != ".":
            raise PathError(f"unexpected {text[i]!r} at character {i + 1} of {text!r}")
        i += 1


def _option(spec: Spec, kind) -> Spec | None:
    """``spec`` itself, or the option of a Choice, that is of type ``kind``."""
    if isinstance(spec, kind):
        return spec
    if isinstance(spec, Choice):
        for o in spec.options:
            if isinstance(o, kind):
                return o
    return None


def _plain(v):
    """A fresh copy of parsed YAML data: no object shared with the input or
    within it (YAML anchors alias one mapping in several places; an override
    of one place must not change the others)."""
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    return v


def _describe(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _matches(item_value, wanted: str) -> bool:
    if item_value == wanted or str(item_value) == wanted:
        return True
    try:
        return isinstance(item_value, (int, float)) and float(wanted) == float(item_value)
    except ValueError:
        return False


def apply_override(data: dict, schema: Record, tokens: list[tuple], value, root: str = "") -> None:
    """Set the field that ``tokens`` address in ``data`` (parsed, not yet
    validated YAML of a file of format ``schema``) to a copy of ``value``.

    Missing mappings on the way are created, a missing list with a default
    (e.g. ``rotor.gravity``) starts as its default; list items must exist.
    ``PathError`` names the part of the path that does not lead anywhere.
    """
    cur, spec, where = data, schema, root
    for pos, tok in enumerate(tokens):
        last = pos == len(tokens) - 1
        if tok[0] == "field":
            name = tok[1]
            rec = _option(spec, Record)
            here = where or "the top level"
            if rec is None:
                raise PathError(f"{here} is a {spec.type_name()}; it has no field {name!r}")
            if name not in rec.fields:
                raise PathError(f"{_join(where, name)}: unknown field (allowed{' in ' + where if where else ''}: "
                                f"{', '.join(rec.fields)})")
            if not isinstance(cur, dict):
                raise PathError(f"{here} is {_describe(cur)} in the model, not a mapping: set it as a whole")
            where, sub = _join(where, name), rec.fields[name]
            if last:
                cur[name] = _plain(value)
                return
            nxt = cur.get(name)
            if nxt is None:
                if tokens[pos + 1][0] == "field":
                    nxt = cur[name] = {}
                elif isinstance(sub.default, list) and sub.default:
                    nxt = cur[name] = _plain(sub.default)
                else:
                    raise PathError(f"{where} is not given in the model, so it has no items to address")
            cur, spec = nxt, sub
        else:
            lst = _option(spec, (ListOf, Vector, Matrix))
            if lst is None:
                raise PathError(f"{where} is a {spec.type_name()}, not a list: it has no items")
            if not isinstance(cur, list):
                raise PathError(f"{where} is {_describe(cur)} in the model, not a list")
            if tok[0] == "index":
                k = tok[1]
                if k >= len(cur):
                    raise PathError(f"{where}[{k}]: no such item ({where} has {len(cur)} item(s), 0..{len(cur) - 1})")
                where = f"{where}[{k}]"
            else:
                _, key, wanted = tok
                item = lst.item if isinstance(lst, ListOf) else None
                if not isinstance(item, Record) or key not in item.fields:
                    raise PathError(f"{where}[{key}={wanted}]: the items of {where} have no field {key!r}")
                hits = [k for k, it in enumerate(cur) if isinstance(it, dict) and _matches(it.get(key), wanted)]
                if not hits:
                    have = ", ".join(repr(it.get(key)) for it in cur if isinstance(it, dict))
                    raise PathError(f"{where}[{key}={wanted}]: no item with {key} = {wanted!r} (there are: {have})")
                if len(hits) > 1:
                    raise PathError(f"{where}[{key}={wanted}]: {len(hits)} items match; use an index")
                k = hits[0]
                where = f"{where}[{key}={wanted}]"
            if last:
                cur[k] = _plain(value)
                return
            if isinstance(lst, ListOf):
                spec = lst.item
            elif isinstance(lst, Matrix):
                spec = Vector(length=lst.cols)
            else:
                spec = Number()
            cur = cur[k]


def path_unit(schema: Record, tokens: list[tuple]) -> str:
    """The unit the schema gives the field that ``tokens`` address (``N/m``
    for ``snubbers[0].stiffness_translation[0]``), "" when it gives none or
    the path leads nowhere: the report's axis label, never a check."""
    spec: Spec | None = schema
    for tok in tokens:
        if tok[0] == "field":
            rec = _option(spec, Record)
            spec = rec.fields.get(tok[1]) if rec is not None else None
        else:
            lst = _option(spec, (ListOf, Vector, Matrix))
            if isinstance(lst, ListOf):
                spec = lst.item
            elif isinstance(lst, Matrix) and tok is not tokens[-1]:
                spec = lst                  # a row of a matrix, indexed next: its numbers have its unit
            elif lst is not None:
                spec = Number(unit=lst.unit)
            else:
                spec = None
        if spec is None:
            return ""
    for option in ([spec] + list(getattr(spec, "options", ()))):
        if getattr(option, "unit", ""):
            return option.unit
    return ""


def _join(path: str, name: str) -> str:
    return f"{path}.{name}" if path else name
