"""``sweep report``: a table and figures of a sweep's results against its varied parameters.

The x axis of a figure is one varied parameter: an override path with a
number per case, or the one number inside a list value that differs between
cases (``snubbers[0].stiffness_translation[0]``, ``scenario.rotor_speed[0][1]``).
Every other varied parameter splits the cases into lines (a carpet: first lag
frequency vs snubber stiffness, one line per rotor speed).  The y panels are
result columns of ``cases.parquet``: by default the key results of the
analysis (tip displacements, blade-root clevis loads, hub reactions, mode
frequencies, clevis force harmonics), or the columns named by ``--y`` (shell
patterns).  Failed and pending cases are listed, not plotted.
"""
from __future__ import annotations

import fnmatch
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["make_report", "Report", "ReportError", "parameters", "default_columns", "column_unit", "parameter_label"]

MAX_PANELS = 9
_META = {"case", "status", "error", "analysis", "wall_time_s", "cpu_time_s", "thread_cpu_s", "attempts", "worker", "kernel_compiles", "key",
         "result_file", "converged"}


class ReportError(ValueError):
    """A directory that cannot be reported on; one line."""


@dataclass
class Report:
    text: str
    table: Path
    figures: list[Path] = field(default_factory=list)


def _leaves(v, prefix=""):
    """(index suffix, number) of every number inside a JSON value."""
    if isinstance(v, bool):
        return
    if isinstance(v, (int, float)):
        yield prefix, float(v)
    elif isinstance(v, list):
        for i, x in enumerate(v):
            yield from _leaves(x, f"{prefix}[{i}]")


def parameters(df, varied: list[str]) -> dict[str, list]:
    """Numeric x candidates: label -> one value per row (NaN where the case
    does not set it)."""
    out: dict[str, list] = {}
    for p in varied:
        col = f"set:{p}"
        if col not in df:
            continue
        raw = list(df[col])
        if all(v is None or isinstance(v, float) for v in raw):
            vals = [math.nan if v is None else float(v) for v in raw]
            if len({x for x in vals if not math.isnan(x)}) > 1:
                out[p] = vals
            continue
        decoded = [None if v is None or (isinstance(v, float) and math.isnan(v)) else
                   (json.loads(v) if isinstance(v, str) else v) for v in raw]
        per_leaf: dict[str, list] = {}
        for r, v in enumerate(decoded):
            for suffix, x in (_leaves(v) if v is not None else ()):
                per_leaf.setdefault(suffix, [math.nan] * len(raw))[r] = x
        for suffix, vals in per_leaf.items():
            finite = {x for x in vals if not math.isnan(x)}
            if len(finite) > 1:
                out[f"{p}{suffix}"] = vals
    return out


def _beams_and_clevis(columns: list[str]):
    beams = [m.group(1) for c in columns if (m := re.fullmatch(r"tip_(.+)_ux_m", c))]
    clevis: dict[str, list[str]] = {}
    for c in columns:
        for b in beams:
            m = re.fullmatch(rf"(.+)_{re.escape(b)}_fx_N", c)
            if m and m.group(1) not in ("hub", "tip"):
                clevis.setdefault(m.group(1), []).append(b)
    return beams, clevis


def default_columns(analysis: str, columns: list[str]) -> dict[str, list[str]]:
    """Figure groups -> result columns shown by default for an analysis."""
    statistics = analysis in ("simulate", "trim")         # (columns per quantity: statistics, harmonics)
    beams, clevis = _beams_and_clevis([c for c in columns if not c.endswith(("_min", "_max", "_mean", "_rms"))
                                       and not re.search(r"_\d+p$", c)] if not statistics else
                                      [re.sub(r"_(min|max|mean|rms|\d+p)$", "", c) for c in columns])
    # the blade root: the clevis master, whose columns come after its members'
    roots = [(c, members[-1]) for c, members in clevis.items()]
    groups: dict[str, list[str]] = {}
    if analysis in ("static", "modes"):
        if analysis == "modes":
            groups["modes"] = [c for c in columns if re.fullmatch(r"mode_\d+_hz", c)][:MAX_PANELS]
            groups["modes_by_kind"] = sorted((c for c in columns if re.fullmatch(r"(flap|lag|torsion|axial)_\d+_hz", c)),
                                             key=lambda c: (int(c.split("_")[1]), c))[:MAX_PANELS]
        groups["tip"] = [f"tip_{b}_uz_m" for b in beams]
        for c, root in roots:
            groups[f"{c}_{root}"] = [f"{c}_{root}_{k}" for k in ("fx_N", "fy_N", "fz_N", "mx_Nm", "my_Nm", "mz_Nm")]
        groups["hub"] = [c for c in columns if re.fullmatch(r"hub_.+_(fx_N|fz_N|my_Nm)", c)][:MAX_PANELS]
    else:
        if analysis == "trim":
            groups["controls"] = ["theta0_rad", "theta1c_rad", "theta1s_rad"]
            groups["flapping"] = ["beta_0_rad", "beta_1c_rad", "beta_1s_rad"]
            groups["tip"] = [f"tip_{b}_uz_m_{s}" for b in beams for s in ("mean", "1p")][:MAX_PANELS]
        for c, root in roots:
            groups[f"{c}_{root}_fz_harmonics"] = [x for x in columns if re.fullmatch(rf"{c}_{root}_fz_N_\d+p", x)]
            groups[f"{c}_{root}_fz"] = [f"{c}_{root}_fz_N_{s}" for s in ("min", "max", "mean", "rms")]
        groups.setdefault("tip", [x for b in beams for x in (f"tip_{b}_uz_m_max", f"tip_{b}_uz_m_rms")][:MAX_PANELS])
    return {g: [c for c in cols if c in columns] for g, cols in groups.items() if any(c in columns for c in cols)}


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.=-]+", "_", text).strip("_")


def _fmt(v) -> str:
    if isinstance(v, float):
        return "" if math.isnan(v) else f"{v:.6g}"
    return "" if v is None else str(v)


#: the unit a result column's name ends in (docs/sweeps.md, "Columns of cases.parquet"), after any
#: statistic or harmonic suffix
_COLUMN_UNITS = (("_m_per_s", "m/s"), ("_rad_s", "rad/s"), ("_Nm", "N m"), ("_N", "N"), ("_hz", "Hz"),
                 ("_rad", "rad"), ("_m", "m"), ("_W", "W"), ("_s", "s"), ("_damping", "damping ratio"))


def column_unit(column: str) -> str:
    """The unit of a result column from its name (``clevis_blade_fz_N_1p``:
    N, ``mode_2_hz``: Hz, ``mode_1_damping``: damping ratio), "" if none."""
    base = re.sub(r"_(min|max|mean|rms|\d+p)$", "", column)
    return next((unit for suffix, unit in _COLUMN_UNITS if base.endswith(suffix)), "")


def parameter_label(label: str) -> str:
    """The x axis label of a varied parameter: its path and the unit its
    file format gives the field (``rotor.rotor_speed (rad/s)``)."""
    from ..configuration.model_schema import MODEL_SCHEMA
    from ..configuration.scenario import SCENARIO_SCHEMA
    from .paths import PathError, parse_path, path_unit
    from .spec import ANALYSIS
    root, _, rest = label.partition(".")
    schema, path = {"scenario": (SCENARIO_SCHEMA, rest), "analysis": (ANALYSIS, rest)}.get(root, (MODEL_SCHEMA, label))
    try:
        unit = path_unit(schema, parse_path(path))
    except PathError:
        unit = ""
    return f"{label} ({unit})" if unit else label


def _figure(path: Path, title: str, xlabel: str, x, ys: dict[str, list], groups: list[tuple[str, list[int]]],
            xticks=None) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(ys)
    cols = min(3, n)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.6 * cols, 3.4 * rows), squeeze=False)
    for ax, (name, y) in zip(axes.flat, ys.items()):
        for label, idx in groups:
            pts = sorted((x[i], y[i]) for i in idx if not math.isnan(x[i]) and isinstance(y[i], (int, float))
                         and not math.isnan(y[i]))
            if pts:
                ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", ms=4, label=label or None)
        ax.set_title(name, fontsize=9)
        ax.set_xlabel(xlabel, fontsize=8)
        ax.set_ylabel(column_unit(name) or name, fontsize=8)
        ax.grid(True, alpha=0.3)
        ax.tick_params(labelsize=8)
        if xticks is not None:
            ax.set_xticks(range(len(xticks)))
            ax.set_xticklabels(xticks, rotation=60, ha="right", fontsize=7)
        if any(lbl for lbl, _ in groups) and len(groups) <= 12 and ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=6)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def make_report(directory: str | Path, out: str | Path, x: str | None = None, y: list[str] | None = None) -> Report:
    """Write ``table.md``, ``table.csv`` and PNG figures of the sweep in
    ``directory`` to ``out``; returns the text printed by the command."""
    import pandas as pd

    d = Path(directory)
    try:
        manifest = json.loads((d / "sweep.json").read_text())
        df = pd.read_parquet(d / "cases.parquet")
    except FileNotFoundError as exc:
        raise ReportError(f"{d} is not a sweep output directory (no {Path(exc.filename).name}; run "
                          "`bearingless-rotor sweep SWEEP.yaml --out DIR` first)") from None
    except (OSError, ValueError) as exc:
        raise ReportError(f"cannot read the sweep in {d}: {exc}") from None
    analysis = manifest.get("sweep", {}).get("analysis", {}).get("type", "")
    varied = manifest.get("sweep", {}).get("varied", [])
    results = [c for c in df.columns if c not in _META and not c.startswith("set:")]
    numeric = [c for c in results if pd.api.types.is_numeric_dtype(df[c])]
    if y:
        chosen = []
        for pat in y:
            hits = [c for c in results if fnmatch.fnmatchcase(c, pat)]
            if not hits:
                raise ReportError(f"--y {pat!r} matches no result column (columns: {', '.join(results[:12])}"
                                  f"{', ...' if len(results) > 12 else ''})")
            chosen += [c for c in hits if c not in chosen]
        groups = {"selected": chosen}
    else:
        groups = default_columns(analysis, results)
    params = parameters(df, varied)
    if x is not None:
        matches = [p for p in params if p == x or p.startswith(x + "[")]
        if not matches:
            raise ReportError(f"--x {x!r} is not a varied parameter of this sweep (varied: "
                              f"{', '.join(params) or 'none'})")
        xs = matches[:1]
    else:
        xs = list(params)
    ok = [i for i, s in enumerate(df["status"]) if s == "ok"]
    outdir = Path(out)
    outdir.mkdir(parents=True, exist_ok=True)
    # the table
    shown = [c for g in groups.values() for c in g]
    shown = list(dict.fromkeys(shown))
    table = pd.DataFrame({"case": df["case"], "status": df["status"],
                          **{p: params[p] for p in params}, **{c: df[c] for c in shown}})
    table.to_csv(outdir / "table.csv", index=False)
    head = ["case", "status", *params, *shown]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for i in range(len(df)):
        cells = [str(df["case"][i]), str(df["status"][i])] + [_fmt(params[p][i]) for p in params] + \
                [_fmt(df[c][i]) for c in shown]
        lines.append("| " + " | ".join(cells) + " |")
    failed = [(df["case"][i], df["error"][i]) for i in range(len(df)) if df["status"][i] == "failed"]
    pending = [df["case"][i] for i in range(len(df)) if df["status"][i] == "pending"]
    md = [f"# Sweep {manifest.get('sweep', {}).get('name', d.name)!r}: {analysis}", "",
          f"{len(df)} cases: {len(ok)} ok, {len(failed)} failed, {len(pending)} pending. "
          f"Varied: {', '.join(params) or 'nothing numeric'}.", "", *lines]
    if failed:
        md += ["", "## Failed cases", ""] + [f"- `{n}`: {e}" for n, e in failed]
    (outdir / "table.md").write_text("\n".join(md) + "\n")
    # the figures
    figures = []
    for gname, cols in groups.items():
        cols = [c for c in cols if c in numeric]
        for part in range(0, len(cols), MAX_PANELS):
            chunk = cols[part:part + MAX_PANELS]
            ys = {c: [float(v) if v is not None else math.nan for v in df[c]] for c in chunk}
            suffix = f"_{part // MAX_PANELS + 1}" if len(cols) > MAX_PANELS else ""
            if not xs:                 # nothing numeric varies: one point per case
                xv = [float(i) for i in range(len(df))]
                path = outdir / f"{_slug(gname)}{suffix}_by_case.png"
                _figure(path, f"{gname} by case", "case", xv, ys, [("", ok)], xticks=list(df["case"]))
                figures.append(path)
                continue
            for xp in xs:
                others = [p for p in params if _path_of(p, varied) != _path_of(xp, varied)]
                buckets: dict[tuple, list[int]] = {}
                for i in ok:
                    buckets.setdefault(tuple(params[p][i] for p in others), []).append(i)
                lines_ = [(", ".join(f"{p}={_fmt(v)}" for p, v in zip(others, k) if not math.isnan(v)), idx)
                          for k, idx in sorted(buckets.items(), key=lambda kv: [(-1e300 if math.isnan(v) else v)
                                                                               for v in kv[0]])]
                path = outdir / f"{_slug(gname)}{suffix}_vs_{_slug(xp)}.png"
                _figure(path, f"{gname} vs {xp}", parameter_label(xp), params[xp], ys, lines_)
                figures.append(path)
    brief = ["case", "status", *params, *shown[:6]]
    lines = ["  ".join(f"{h:>14s}" if k > 1 else f"{h:14s}" for k, h in enumerate(brief))]
    for i in range(len(df)):
        cells = [str(df["case"][i]), str(df["status"][i])] + [_fmt(params[p][i]) for p in params] + \
                [_fmt(df[c][i]) for c in shown[:6]]
        lines.append("  ".join(f"{h:>14s}" if k > 1 else f"{h:14s}" for k, h in enumerate(cells)))
    text = "\n".join(md[:3] + lines[:1 + min(len(df), 40)] +
                     ([f"... ({len(df) - 40} more rows in table.md)"] if len(df) > 40 else []) +
                     ([""] + [f"failed {n}: {e}" for n, e in failed] if failed else []))
    return Report(text, outdir / "table.md", figures)


def _path_of(label: str, varied: list[str]) -> str:
    """The override path a parameter label belongs to."""
    return max((p for p in varied if label == p or label.startswith(p + "[")), key=len, default=label)
