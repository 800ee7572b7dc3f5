"""Figures of recorded runs (matplotlib, non-interactive Agg backend).

Conventions, the same as the topics and tables (docs/logs.md): SI units on
every axis (rotor speed in rad/s and pitch in rad, each with RPM or degrees
on a second axis for reading), the frame of every wrench in the figure's
title, one colour per beam in every figure of a run and of a comparison
(the two runs of ``log compare`` told apart by the line style)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["plot_run", "plot_compare"]

_XYZ = ("x", "y", "z")
_RUN_STYLES = ("-", "--")       # log compare: run A solid, run B dashed
#: the frame of the wrenches of each kind: the topics' `<beam>/<node>/hub_aligned` frames
_WRENCH_FRAMES = {"clevis": "at each beam's clevis node, rotor_hub axes",
                  "hub": "at each beam root, rotor_hub axes",
                  "pitch_link": "at each horn's beam node, rotor_hub axes"}


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path)
    _plt().close(fig)
    return path


def beam_colours(names) -> dict:
    """One colour per name (beam, pitch link), the same in every figure and
    for both runs of a comparison: the colour cycle in sorted name order."""
    cycle = _plt().rcParams["axes.prop_cycle"].by_key()["color"]
    return {b: cycle[k % len(cycle)] for k, b in enumerate(sorted(names))}


def _tip_figure(runs, title):
    plt = _plt()
    beams = sorted({b for _, d in runs for b in d.tip_displacement})
    colours = beam_colours(beams)
    fig, axes = plt.subplots(3, 1, figsize=(8, 7.5), sharex=True, dpi=110)
    for k, ax in enumerate(axes):
        for r, (label, d) in enumerate(runs):
            for b in beams:
                if b in d.tip_displacement:
                    s = d.tip_displacement[b]
                    ax.plot(s.time, s.values[:, k], lw=1.0, color=colours[b], ls=_RUN_STYLES[r % 2],
                            label=f"{b} ({label})" if label else b)
        ax.set_ylabel(f"tip {_XYZ[k]} displacement (m)")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=6 if len(beams) > 8 else 7, ncol=4 if len(beams) > 8 else 2)
    axes[-1].set_xlabel("time (s)")
    axes[0].set_title(title)
    return fig


def _wrench_figure(runs, kind, title):
    plt = _plt()
    beams = sorted({b for _, d in runs for b in getattr(d, kind)})
    colours = beam_colours(beams)
    fig, axes = plt.subplots(2, 3, figsize=(11, 6), sharex=True, dpi=110)
    names = ("F_x (N)", "F_y (N)", "F_z (N)", "M_x (N m)", "M_y (N m)", "M_z (N m)")
    for k, ax in enumerate(axes.ravel()):
        for r, (label, d) in enumerate(runs):
            for b in beams:
                if b in getattr(d, kind):
                    s = getattr(d, kind)[b]
                    ax.plot(s.time, s.values[:, k], lw=0.9, color=colours[b], ls=_RUN_STYLES[r % 2],
                            label=f"{b} ({label})" if label else b)
        ax.set_ylabel(names[k])
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("time (s)")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(f"{title} ({_WRENCH_FRAMES[kind]})")
    return fig


def has_pitch(d) -> bool:
    """Whether a run has pitch to show: pitch controls that leave zero, or
    swashplate commands received."""
    moved = d.pitch is not None and len(d.pitch) and bool(np.any(d.pitch.values != 0.0))
    return bool(moved or (d.pitch_command is not None and len(d.pitch_command)))


def _damper_figure(d, title):
    plt = _plt()
    fig, axes = plt.subplots(3, 1, figsize=(8, 6.5), sharex=True, dpi=110)
    for k, label in enumerate(("stroke (m)", "rate (m/s)", "tension (N)")):
        for name, s in sorted(d.damper.items()):
            axes[k].plot(s.time, s.values[:, k], lw=0.9, label=name)
        axes[k].set_ylabel(label)
        axes[k].grid(alpha=0.3)
    axes[-1].set_xlabel("time (s)")
    axes[0].legend(fontsize=7)
    fig.suptitle(title)
    return fig


def _pitch_figure(d, title):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 3.5), dpi=110)
    for k, c in enumerate(("theta0", "theta1c", "theta1s")):
        if d.pitch is not None:
            line, = ax.plot(d.pitch.time, d.pitch.values[:, k], lw=1.2, label=f"{c} actual")
            colour = line.get_color()
        else:
            colour = None
        if d.pitch_command is not None and len(d.pitch_command):
            ax.plot(d.pitch_command.time, d.pitch_command.values[:, k], "o", ms=4, color=colour,
                    label=f"{c} command")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("pitch (rad)")
    ax.secondary_yaxis("right", functions=(np.degrees, np.radians)).set_ylabel("pitch (deg)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.suptitle(title)
    return fig


def _to_rpm(omega):
    return np.asarray(omega) * (60.0 / (2.0 * np.pi))


def _from_rpm(rpm):
    return np.asarray(rpm) * (2.0 * np.pi / 60.0)


def _speed_figure(runs, title):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 3.5), dpi=110)
    for label, d in runs:
        if d.rotor_speed is not None:
            ax.plot(d.rotor_speed.time, d.rotor_speed.values, lw=1.2,
                    label=f"actual ({label})" if label else "actual")
        if d.rotor_speed_command is not None and len(d.rotor_speed_command):
            ax.plot(d.rotor_speed_command.time, d.rotor_speed_command.values, "o", ms=4,
                    label=f"command ({label})" if label else "command")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("rotor speed (rad/s)")
    ax.secondary_yaxis("right", functions=(_to_rpm, _from_rpm)).set_ylabel("RPM")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title)
    return fig


def _hub_motion_figure(d, title):
    """The hub motion inputs received: velocities (twist) and accelerations
    (accel), linear and angular, as sent (shaft frame)."""
    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(10, 6), dpi=110, sharex=True)
    for col, (sr, what) in enumerate(((d.hub_twist, ("velocity (m/s)", "angular velocity (rad/s)")),
                                      (d.hub_accel, ("acceleration (m/s^2)", "angular acceleration (rad/s^2)")))):
        for row in range(2):
            ax = axes[row, col]
            if sr is not None and len(sr):
                for i, c in enumerate("xyz"):
                    ax.step(sr.time, sr.values[:, 3 * row + i], where="post", lw=1.2, label=c)
                ax.legend(fontsize=7)
            ax.set_ylabel(what[row])
            ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("time (s)")
    fig.suptitle(title)
    return fig


def _aero_figure(d, title):
    """The built-in aerodynamics: thrust and torque of the rotor (`aero/rotor`)
    and of each blade (`aero/wrench`: fz, -mz), the rotor power and each
    blade's induced velocity (`aero/inflow`)."""
    plt = _plt()
    fig, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True, dpi=110)
    r = d.aero_rotor
    for row, (label, col, sign) in enumerate((("thrust (N)", 2, 1.0), ("torque (N m)", 5, -1.0))):
        if r is not None and len(r):
            axes[row].plot(r.time, r.values[:, row], lw=1.4, color="k", label="rotor")
        for k, s in sorted(d.aero.items()):
            axes[row].plot(s.time, sign * s.values[:, col], lw=0.9, label=f"blade {k}")
        axes[row].set_ylabel(label)
    if r is not None and len(r):
        axes[2].plot(r.time, r.values[:, 2] * 1e-3, lw=1.4, color="k", label="rotor")
    axes[2].set_ylabel("power (kW)")
    for k, s in sorted(d.inflow.items()):
        axes[3].plot(s.time, s.values[:, 0], lw=0.9, label=f"blade {k}")
    axes[3].set_ylabel("induced velocity (m/s)")
    for ax in axes:
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(title)
    return fig


def _shape_figure(d, times, title):
    """Side view (blade k in its own frame, i.e. turned back by psi_k, so the
    blades lie on top of each other) and top view (hub frame)."""
    from ..rotor.arrangement import split_blade
    plt = _plt()
    fig, (side, top) = plt.subplots(2, 1, figsize=(9, 7), dpi=110)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for j, t in enumerate(times):
        for b, s in d.nodes.items():
            k = int(np.argmin(np.abs(s.time - t)))
            p = s.values[k]
            c = colours[j % len(colours)]
            blade, _ = split_blade(b)
            psi = d.blades.get(blade or 0, 0.0)
            radial = p[:, 0] * np.cos(psi) + p[:, 1] * np.sin(psi) if blade is not None else p[:, 0]
            side.plot(radial, p[:, 2], "-o", ms=2, lw=1.2, color=c, label=f"t = {s.time[k]:.3g} s" if b == d.beams[0] else None)
            top.plot(p[:, 0], p[:, 1], "-o", ms=2, lw=1.2, color=c)
    side.set_xlabel("x (m)" if d.n_blades == 1 else "x of each blade's own frame (m)")
    side.set_ylabel("z (m)  [side view]")
    top.set_xlabel("x (m)")
    top.set_ylabel("y (m)  [top view]")
    for ax in (side, top):
        ax.grid(alpha=0.3)
    side.legend(fontsize=8)
    side.set_title(title)
    return fig


def plot_run(d, out: str | Path, name: str, times=None) -> list[Path]:
    """Tip displacement, clevis loads, hub reactions, rotor speed, hub motion inputs, the built-in
    aerodynamics (thrust, torque, power, inflow) against time and the deformed shape of every beam at ``times`` (default: start, middle,
    end).  Returns the PNG paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    runs = [("", d)]
    paths = [_save(_tip_figure(runs, f"{name}: tip displacement"), out / f"{name}_tip.png")]
    if d.clevis:
        paths.append(_save(_wrench_figure(runs, "clevis", f"{name}: loads transmitted to the clevis"),
                           out / f"{name}_clevis.png"))
    if d.hub:
        paths.append(_save(_wrench_figure(runs, "hub", f"{name}: hub reactions"), out / f"{name}_hub.png"))
    if d.rotor_speed is not None:
        paths.append(_save(_speed_figure(runs, f"{name}: rotor speed"), out / f"{name}_rotor_speed.png"))
    if d.pitch_link:
        paths.append(_save(_wrench_figure(runs, "pitch_link", f"{name}: pitch-link loads on the horns"),
                           out / f"{name}_pitch_link.png"))
    if d.damper:
        paths.append(_save(_damper_figure(d, f"{name}: dampers"), out / f"{name}_dampers.png"))
    if has_pitch(d):
        paths.append(_save(_pitch_figure(d, f"{name}: pitch controls"), out / f"{name}_pitch.png"))
    if d.hub_twist is not None or d.hub_accel is not None:
        paths.append(_save(_hub_motion_figure(d, f"{name}: hub motion inputs (rotor_shaft)"),
                           out / f"{name}_hub_motion.png"))
    if d.aero or d.inflow or d.aero_rotor is not None:
        paths.append(_save(_aero_figure(d, f"{name}: aerodynamics (rotor_hub)"), out / f"{name}_aero.png"))
    if d.nodes:
        s = next(iter(d.nodes.values()))
        if times is None:
            times = [s.time[0], s.time[len(s.time) // 2], s.time[-1]]
        paths.append(_save(_shape_figure(d, times, f"{name}: deformed shape"), out / f"{name}_shape.png"))
    return paths


def plot_compare(a, b, out: str | Path, names=("A", "B")) -> list[Path]:
    """The same quantities of two runs overlaid."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    runs = [(names[0], a), (names[1], b)]
    stem = f"{names[0]}_vs_{names[1]}"
    paths = [_save(_tip_figure(runs, f"{names[0]} vs {names[1]}: tip displacement"), out / f"{stem}_tip.png")]
    if a.clevis or b.clevis:
        paths.append(_save(_wrench_figure(runs, "clevis", f"{names[0]} vs {names[1]}: clevis loads"),
                           out / f"{stem}_clevis.png"))
    if a.rotor_speed is not None or b.rotor_speed is not None:
        paths.append(_save(_speed_figure(runs, f"{names[0]} vs {names[1]}: rotor speed"), out / f"{stem}_rotor_speed.png"))
    return paths
