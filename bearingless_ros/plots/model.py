"""The figure of a model: its beams, node numbers, connections, frames and sign conventions
(matplotlib, non-interactive Agg backend), drawn from the undeformed model of a model file.

Three views in hub-frame *a* (``rotor_hub``) components: the whole model from above (x–y), the
hub region from above and from behind the blade (x–z).  Each beam has one colour and its name;
its nodes carry their numbers (``<beam>/node_<k>``, ``root`` = 0, ``tip`` = N); the clevis, hub
clamps, hinges, snubbers, dampers and pitch links are marked; ``rotor_hub``, ``rotor_shaft`` and
the section frames (e1, e2, e3) at the ends of the blade are drawn, and a box states the sign
conventions of docs/theory.md ("Frames and sign conventions").  SVG text stays text, so the
figure is small and its labels can be read back (``model_labels``).
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np

__all__ = ["plot_model", "model_labels", "SIGN_CONVENTIONS"]

_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink",
            "tab:olive", "tab:cyan", "tab:gray")

SIGN_CONVENTIONS = (
    "rotor_hub (frame a): z up the rotor axis, turning at Ω > 0 about +z; blade along +x, leading edge +y",
    "rotor_shaft: not rotating; rotor_hub = rotor_shaft turned by the azimuth ψ = ∫Ω dt about z",
    "section frame: e1 along the beam, e2 towards the leading edge (lag plane), e3 flap normal",
    "flap up = +z (a negative rotation about e2);  lead = +y, lag back = −y;  pitch nose up = + about e1",
    "hinge angle: right-handed about the hinge axis (axis (0, −1, 0): flap up positive)",
)


def _node_step(n_points: int) -> int:
    return 1 if n_points <= 8 else 2 if n_points <= 16 else 5


def _label_nodes(ax, xs, ys, colour, step, dy):
    n = len(xs)
    for k in range(n):
        if k % step == 0 or k == n - 1:
            ax.annotate(str(k), (xs[k], ys[k]), textcoords="offset points", xytext=(0, dy), ha="center",
                        va="bottom" if dy > 0 else "top", fontsize=6, color=colour)


def _arrow(ax, origin, vec, colour, label, size):
    ax.annotate("", xy=(origin[0] + vec[0] * size, origin[1] + vec[1] * size), xytext=origin,
                arrowprops=dict(arrowstyle="->", color=colour, lw=1.2))
    ax.annotate(label, (origin[0] + vec[0] * size * 1.12, origin[1] + vec[1] * size * 1.12), fontsize=7,
                color=colour, ha="center", va="center")


def _beams(ax, system, plane, colours, label, node_labels, dy):
    for beam in system.beams:
        pts = beam.mesh.x_points
        xs, ys = pts[:, 0], pts[:, plane]
        c = colours[beam.name]
        ax.plot(xs, ys, "-", color=c, lw=2.0, label=beam.name if label else None, zorder=2)
        ax.plot(xs, ys, "o", color=c, ms=2.5, zorder=3)
        if node_labels:
            _label_nodes(ax, xs, ys, c, _node_step(len(xs)), dy.get(beam.name, 4))


def _named(kind: str, name: str) -> str:
    return kind if name == kind.replace(" ", "_") else f"{kind} {name}"


def _connections(ax, system, plane, labels=True):
    """Clevis, hub clamps, hinges, snubbers, dampers, pitch links; their names if ``labels``."""
    pos = system.undeformed_position
    for cl in system.clevises:
        p = pos(cl.master)
        ax.plot([p[0]], [p[plane]], "s", ms=9, mfc="none", mec="k", zorder=4)
        ax.annotate(_named("clevis", cl.name), (p[0], p[plane]), textcoords="offset points", xytext=(6, -14), fontsize=7)
    for j in system.joints:
        if j.master is None and j.role == "hub":
            p = pos(j.slave)
            ax.plot([p[0]], [p[plane]], marker=">", ms=7, color="k", zorder=4)
    for h in system.hinges:
        p = pos(h.slave)
        ax.plot([p[0]], [p[plane]], "o", ms=8, mfc="none", mec="tab:red", zorder=4)
        if labels:
            ax.annotate(f"{_named('hinge', h.name)}, axis {tuple(float(v) for v in np.round(h.axis, 3))}",
                        (p[0], p[plane]), textcoords="offset points", xytext=(6, 6), fontsize=7, color="tab:red")
    for s in system.snubbers:
        a, b = pos(s.t), pos(s.f)
        ax.plot([a[0], b[0]], [a[plane], b[plane]], ":", color="k", lw=1.5, zorder=4)
        if labels:
            ax.annotate(_named("snubber", s.name), (a[0], a[plane]), textcoords="offset points", xytext=(4, 8),
                        fontsize=7)
    for d in system.dampers:
        a = pos(d.a)
        b = pos(d.b) if d.b is not None else np.asarray(d.hub_point, float)
        ax.plot([a[0], b[0]], [a[plane], b[plane]], "--", color="tab:gray", lw=1.2, zorder=4)
        if labels:
            ax.annotate(_named("damper", d.name), (b[0], b[plane]), textcoords="offset points", xytext=(4, 4),
                        fontsize=7)
    for pl in system.pitch_links:
        a = pos(pl.horn)
        horn = a + np.asarray(pl.horn_arm, float)
        sw = np.asarray(pl.swashplate_point, float)
        ax.plot([a[0], horn[0]], [a[plane], horn[plane]], "-", color="k", lw=2.5, zorder=4)
        ax.plot([horn[0], sw[0]], [horn[plane], sw[plane]], "-", color="tab:gray", lw=1.5, zorder=4)
        ax.plot([sw[0]], [sw[plane]], "^", color="tab:gray", ms=6, zorder=4)
        if labels:
            ax.annotate(f"pitch horn and {_named('pitch link', pl.name)} to the swashplate", (sw[0], sw[plane]),
                        textcoords="offset points", xytext=(8, 6 if plane == 1 else -4), fontsize=7,
                        color="dimgray", ha="left")


def _section_frames(ax, system, plane, size):
    """e1 and (plan) e2 or (side) e3 at the root and tip of the beams that reach farthest out."""
    beam = max(system.beams, key=lambda b: float(np.abs(b.mesh.x_points[:, 0]).max()))
    for k in (0, beam.n_points - 1):
        o = beam.mesh.x_points[k]
        frame = beam.mesh.point_frames[k]
        for col, name, colour in ((0, "e1", "k"), (plane, "e2" if plane == 1 else "e3", "tab:blue")):
            v = frame[:, col]
            _arrow(ax, (o[0], o[plane]), (v[0], v[plane]), colour, name, size)


def _hub_frame(ax, plane, size):
    _arrow(ax, (0.0, 0.0), (1.0, 0.0), "tab:red", "x", size)
    _arrow(ax, (0.0, 0.0), (0.0, 1.0), "tab:green", "y" if plane == 1 else "z", size)
    if plane == 1:
        ax.plot([0.0], [0.0], "o", ms=7, mfc="white", mec="tab:blue", zorder=5)
        ax.plot([0.0], [0.0], ".", ms=3, color="tab:blue", zorder=6)
        ax.annotate("rotor_hub, rotor_shaft: z out of the page, Ω", (0.0, 0.0), textcoords="offset points",
                    xytext=(4, -12), fontsize=7, color="tab:blue", va="top")
    else:
        ax.annotate("rotor_hub: y into the page", (0.0, 0.0), textcoords="offset points", xytext=(4, -12),
                    fontsize=7, color="tab:blue", va="top")


def plot_model(system, path: str | Path, title: str | None = None) -> list[str]:
    """Write the figure of ``system`` (``StructuralSystem``, undeformed) to ``path`` (SVG or PNG by
    its suffix); returns the names of the beams it labels."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colours = {b.name: _COLOURS[i % len(_COLOURS)] for i, b in enumerate(system.beams)}
    reach = max(float(np.abs(b.mesh.x_points[:, 0]).max()) for b in system.beams)
    big = max(system.beams, key=lambda b: b.length)
    inner = [b for b in system.beams if b is not big]
    hub_x = 1.15 * max(float(b.mesh.x_points[:, 0].max()) for b in inner) if inner else 0.3 * reach
    with plt.rc_context({"svg.fonttype": "none", "svg.hashsalt": "bearingless_ros", "font.size": 8}):
        fig = plt.figure(figsize=(11, 7.5))
        grid = fig.add_gridspec(3, 2, height_ratios=(0.8, 1.3, 0.5))
        whole = fig.add_subplot(grid[0, :])
        plan = fig.add_subplot(grid[1, 0])
        side = fig.add_subplot(grid[1, 1])
        text = fig.add_subplot(grid[2, :])

        _beams(whole, system, 1, colours, True, False, {})
        _label_nodes(whole, big.mesh.x_points[:, 0], big.mesh.x_points[:, 1], colours[big.name],
                     _node_step(big.n_points), 4)
        _connections(whole, system, 1, labels=False)
        _hub_frame(whole, 1, 0.08 * reach)
        _section_frames(whole, system, 1, 0.05 * reach)
        whole.set_title(f"from above (rotor_hub x–y), undeformed; node numbers of {big.name}", fontsize=9)
        whole.set_aspect("equal", adjustable="datalim")
        whole.legend(loc="upper right", fontsize=7, ncol=len(system.beams))

        offsets = {b.name: (5 if b.mesh.x_points[:, 1].mean() >= 0 else -7) for b in system.beams}
        if len(inner) >= 3:                   # the middle beam of three side by side: numbers below it
            mid = sorted(inner, key=lambda b: b.mesh.x_points[:, 1].mean())[len(inner) // 2]
            offsets[mid.name] = -7
        extent = np.vstack([b.mesh.x_points for b in inner] + [np.zeros((1, 3))]
                           + [[system.undeformed_position(pl.horn) + pl.horn_arm, pl.swashplate_point]
                              for pl in system.pitch_links])
        for ax, plane, name in ((plan, 1, "hub region from above (x–y, y stretched)"),
                                (side, 2, "hub region from behind (x–z, z stretched; the beams overlap at z = 0)")):
            _beams(ax, system, plane, colours, False, plane == 1, offsets)
            _connections(ax, system, plane)
            _hub_frame(ax, plane, 0.12 * hub_x)
            _section_frames(ax, system, plane, 0.1 * hub_x)
            lo, hi = float(extent[:, plane].min()), float(extent[:, plane].max())
            pad = max(0.35 * (hi - lo), 0.05)
            ax.set_xlim(-0.05 * hub_x, hub_x)
            ax.set_ylim(lo - pad, max(hi + pad, 0.16 * hub_x))
            ax.set_title(name, fontsize=9)
            ax.set_xlabel("x (m)")
            ax.set_ylabel("y (m)" if plane == 1 else "z (m)")
        for b in inner:
            p = b.mesh.x_points[len(b.mesh.x_points) // 2 + 1]
            plan.annotate(b.name, (p[0], p[1]), textcoords="offset points",
                          xytext=(0, 14 if offsets[b.name] > 0 else -20), fontsize=7, color=colours[b.name],
                          ha="center", va="center")
        top = side.get_ylim()[1]
        side.annotate("", xy=(0.8 * hub_x, 0.8 * top), xytext=(0.8 * hub_x, 0.2 * top),
                      arrowprops=dict(arrowstyle="->", color="tab:purple", lw=1.2))
        side.annotate("flap up (+z)", (0.8 * hub_x, 0.85 * top), fontsize=7, color="tab:purple", ha="center")
        whole.annotate("", xy=(-0.035 * reach, 0.02 * reach), xytext=(0.0, -0.04 * reach),
                       arrowprops=dict(arrowstyle="->", color="tab:blue", connectionstyle="arc3,rad=-0.6"))
        whole.set_xlabel("x (m)")
        whole.set_ylabel("y (m)")

        text.axis("off")
        text.text(0.0, 1.0, "Sign conventions (docs/theory.md)\n" + "\n".join("• " + s for s in SIGN_CONVENTIONS)
                  + "\nnode frames: <beam>/root = node 0, <beam>/node_<k>, <beam>/tip = node N;  "
                    "<node>/hub_aligned: same point, rotor_hub axes;  ▶ hub clamp",
                  va="top", ha="left", fontsize=8, family="sans-serif")
        fig.suptitle(title or f"model {system.name}", fontsize=11)
        fig.tight_layout()
        fig.savefig(path, metadata={"Date": None} if str(path).endswith(".svg") else None)
        plt.close(fig)
    return [b.name for b in system.beams]


def model_labels(svg: str | Path) -> set[str]:
    """The text labels of a model figure written as SVG (the legend's beam names among them)."""
    return {m.strip() for m in re.findall(r"<text[^>]*>([^<]+)</text>", Path(svg).read_text())}
