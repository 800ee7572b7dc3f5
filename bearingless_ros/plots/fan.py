"""Fan (Campbell) diagram of a speed sweep and its table."""
from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

__all__ = ["fan_table", "write_fan_csv", "write_fan_json", "plot_fan"]

RPM_PER_RAD_S = 60.0 / (2.0 * np.pi)
_COLOURS = {"flap": "tab:blue", "lag": "tab:red", "torsion": "tab:green", "axial": "tab:purple"}


def fan_table(results) -> list[dict]:
    """Rows (rpm, mode, kind, frequency_hz, damping_ratio) of a speed sweep
    (``modal.speed_sweep``); ``mode`` is the tracked mode index."""
    rows = []
    for res in results:
        for k, m in enumerate(res.modes):
            rows.append({"rotor_speed_rad_s": res.rotor_speed, "rpm": res.rotor_speed * RPM_PER_RAD_S,
                         "mode": k + 1, "kind": m.kind, "frequency_hz": m.frequency_hz,
                         "natural_frequency_hz": m.natural_frequency_hz, "damping_ratio": m.damping_ratio})
    return rows


def write_fan_csv(rows: list[dict], path: str | Path) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.9g}" if isinstance(v, float) else v) for k, v in r.items()})


def write_fan_json(rows: list[dict], path: str | Path, meta: dict) -> None:
    Path(path).write_text(json.dumps({"meta": meta, "units": {"frequency": "Hz (rotating frame)",
                                                              "rotor_speed": "rad/s, rpm"},
                                      "modes": rows}, indent=1))


def plot_fan(rows: list[dict], path: str | Path, title: str = "", per_rev: int = 8) -> None:
    """Frequencies (Hz, rotating frame) against rotor speed (RPM), one line per
    tracked mode coloured by kind, with the 1P..nP excitation lines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rpm = np.array(sorted({r["rpm"] for r in rows}))
    modes = sorted({r["mode"] for r in rows})
    fig, ax = plt.subplots(figsize=(7.5, 5.5), dpi=120)
    fmax = max(r["frequency_hz"] for r in rows) * 1.1
    for n in range(1, per_rev + 1):
        ax.plot(rpm, n * rpm / 60.0, color="0.75", lw=0.8, ls="--", zorder=1)
        x_end = rpm[-1]
        y_end = n * x_end / 60.0
        if y_end < fmax:
            ax.text(x_end, y_end, f" {n}P", color="0.45", fontsize=8, va="center")
    seen = set()
    for m in modes:
        pts = sorted((r["rpm"], r["frequency_hz"], r["kind"]) for r in rows if r["mode"] == m)
        kind = max({p[2] for p in pts}, key=lambda k: sum(p[2] == k for p in pts))
        label = kind if kind not in seen else None
        seen.add(kind)
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", ms=3, lw=1.4,
                color=_COLOURS.get(kind, "k"), label=label, zorder=2)
    ax.set_xlabel("rotor speed (RPM)")
    ax.set_ylabel("frequency in the rotating frame (Hz)")
    ax.set_ylim(0, fmax)
    ax.set_xlim(rpm[0], rpm[-1] * 1.08 if rpm[-1] > 0 else 1)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left")
    ax.set_title(title or "fan plot")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
