"""Tidy tables of a run (CSV, Parquet and DataFrame layout).

One table per quantity, one row per sample (and per beam / node / target),
columns with their unit in the name.  ``COLUMNS`` documents every column and
renders the reference in docs/logs.md.
"""
from __future__ import annotations

import numpy as np

__all__ = ["COLUMNS", "build_tables", "render_markdown"]

_W = [("fx_N", "force x, N"), ("fy_N", "force y, N"), ("fz_N", "force z, N"),
      ("mx_Nm", "moment x, N m"), ("my_Nm", "moment y, N m"), ("mz_Nm", "moment z, N m")]

COLUMNS: dict[str, tuple[str, list[tuple[str, str]]]] = {
    "tip": ("tip of every beam, from `beams/<beam>/poses` (hub frame `rotor_hub`)", [
        ("time_s", "time since the start of the run, s"), ("beam", "beam name"),
        ("x_m", "tip position x, m"), ("y_m", "tip position y, m"), ("z_m", "tip position z, m"),
        ("dx_m", "tip displacement x, m (from the undeformed tip of the recorded model, else from the first sample)"),
        ("dy_m", "tip displacement y, m"), ("dz_m", "tip displacement z, m")]),
    "nodes": ("every node of every beam, from `beams/<beam>/poses`", [
        ("time_s", "time since the start of the run, s"), ("beam", "beam name"), ("node", "node index 0..N"),
        ("x_m", "position x, m"), ("y_m", "position y, m"), ("z_m", "position z, m")]),
    "clevis": ("load each beam transmits to the clevis, from `clevis/<beam>/wrench` (hub-frame axes, at "
               "the beam's clevis node)", [("time_s", "time since the start of the run, s"),
                                          ("beam", "beam name")] + _W),
    "hub": ("hub reaction on each cantilevered beam root, from `hub/<beam>/wrench` (hub-frame axes)", [
        ("time_s", "time since the start of the run, s"), ("beam", "beam name")] + _W),
    "rotor_speed": ("rotor speed: the hub's actual speed (`hub/rotor_speed`, or the diagnostics) and the "
                    "commands received (`rotor_speed`)", [
        ("time_s", "time since the start of the run, s"), ("source", "`actual` or `command`"),
        ("rotor_speed_rad_s", "rotor speed, rad/s")]),
    "loads": ("load inputs received on `load`", [
        ("time_s", "time since the start of the run, s"),
        ("frame_id", "target frame (`<beam>/<node>` follower, `.../hub_aligned` dead)")] + _W),
    "diagnostics": ("solver diagnostics from `/diagnostics` (numeric values; one column per key, "
                    "e.g. `newton_iterations`, `residual`, `real_time_factor`, `rejected_inputs`)", [
        ("time_s", "time since the start of the run, s"), ("level", "0 OK, 1 WARN, 2 ERROR"),
        ("message", "status message"), ("<key>", "every numeric diagnostic value, unit as its key says")]),
}


def build_tables(data) -> dict[str, dict]:
    """Column dicts ``{quantity: {column: array}}`` of a ``RunData``."""
    out: dict[str, dict] = {}

    def stack(parts, names):
        if not parts:
            return {n: np.zeros(0) for n in names}
        return {n: np.concatenate([p[i] for p in parts]) for i, n in enumerate(names)}

    parts = []
    for beam, s in data.tip.items():
        d = data.tip_displacement[beam].values
        k = len(s.time)
        parts.append([s.time, np.full(k, beam, dtype=object), s.values[:, 0], s.values[:, 1], s.values[:, 2],
                      d[:, 0], d[:, 1], d[:, 2]])
    out["tip"] = stack(parts, [c for c, _ in COLUMNS["tip"][1]])
    parts = []
    for beam, s in data.nodes.items():
        k, n = s.values.shape[:2]
        parts.append([np.repeat(s.time, n), np.full(k * n, beam, dtype=object), np.tile(np.arange(n), k),
                      s.values[:, :, 0].ravel(), s.values[:, :, 1].ravel(), s.values[:, :, 2].ravel()])
    out["nodes"] = stack(parts, [c for c, _ in COLUMNS["nodes"][1]])
    for name in ("clevis", "hub"):
        parts = []
        for beam, s in getattr(data, name).items():
            k = len(s.time)
            parts.append([s.time, np.full(k, beam, dtype=object)] + [s.values[:, i] for i in range(6)])
        out[name] = stack(parts, [c for c, _ in COLUMNS[name][1]])
    parts = []
    for src, s in (("actual", data.rotor_speed), ("command", data.rotor_speed_command)):
        if s is not None:
            parts.append([s.time, np.full(len(s.time), src, dtype=object), s.values])
    out["rotor_speed"] = stack(parts, [c for c, _ in COLUMNS["rotor_speed"][1]])
    out["loads"] = {
        "time_s": np.array([ld[0] for ld in data.loads]), "frame_id": np.array([ld[1] for ld in data.loads], dtype=object),
        **{c: np.array([np.concatenate([ld[2], ld[3]])[i] for ld in data.loads]) for i, (c, _) in enumerate(_W)}}
    diag = {"time_s": np.zeros(0), "level": np.zeros(0, dtype=int), "message": np.zeros(0, dtype=object)}
    if data.diagnostics is not None:
        diag = {"time_s": data.diagnostics.time, "level": data.diagnostic_levels,
                "message": np.array(data.diagnostic_messages, dtype=object),
                **{k: data.diagnostics.values[:, i] for i, k in enumerate(data.diagnostics.columns)}}
    out["diagnostics"] = diag
    return out


def render_markdown() -> str:
    """The table reference of docs/logs.md."""
    lines = []
    for name, (doc, cols) in COLUMNS.items():
        lines += [f"### `{name}.csv`", "", doc + ".", "", "| column | meaning |", "|---|---|"]
        lines += [f"| `{c}` | {m} |" for c, m in cols]
        lines.append("")
    return "\n".join(lines)
