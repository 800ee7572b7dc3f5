"""The summary the node prints when it ends (docs/ros.md, "Running"):
the simulated time, the final tip displacements and connection loads, late
cycles and where the wall time went, the inputs received and what became of
them, the loads and airloads in effect, and the recording."""
from __future__ import annotations

import numpy as np

from .. import topics
from . import messages as conv
from .diagnostics import worst_late_cycle

__all__ = ["exit_summary"]


def exit_summary(rt, *, snapshot, model_name: str, wall_s: float, real_time_factor: float, counts, forensics,
                 cycle_costs: str, cpu_wait_s: float, pitch_links: bool, prefixes: list, recorder) -> str:
    """The summary's lines.  ``rt``: the ``RotorRuntime`` (closed or not);
    ``snapshot``: the first blade's last published snapshot (None, or one
    without the detail: take one now); ``wall_s``: wall s of the run; ``counts``: ``InputCounts``;
    ``forensics``: ``TickForensics`` (its ``pauses`` too); ``cycle_costs``:
    ``diagnostics.cycle_costs``'s line, empty without a publish cycle;
    ``cpu_wait_s``: the main thread's wait for a CPU (s); ``pitch_links``:
    the rotor has pitch links; ``prefixes``: the blades' topic prefixes;
    ``recorder``: the ``SplitRecorder`` or None."""
    snap = snapshot if snapshot is not None and snapshot.detail else rt.snapshot(rt.blade_indices[0])
    received = counts.received
    rejected = counts.per_input(rt.status)
    lines = [f"simulated {rt.time:.4g} s of {model_name!r} at "
             f"{rt.rotor_speed:.5g} rad/s in {wall_s:.2f} s wall "
             f"(real-time factor {real_time_factor:.2f}; {rt.status.steps} steps, "
             f"{rt.status.failures} solver failures, {sum(rejected.values())} rejected inputs)"]
    for name, b in snap.beams.items():
        u = b.tip_displacement
        lines.append(f"  {name:14s} tip displacement [{u[0]: .5e}, {u[1]: .5e}, {u[2]: .5e}] m")
    for loads in snap.clevis.values():
        for name, ld in loads.items():
            f, m = ld.force, ld.moment
            lines.append(f"  clevis/{name:10s} F [{f[0]: .4e}, {f[1]: .4e}, {f[2]: .4e}] N  "
                         f"M [{m[0]: .4e}, {m[1]: .4e}, {m[2]: .4e}] N m")
    if forensics.worst is not None:
        lines.append(f"  {forensics.late_cycles} late publish cycle(s); the latest "
                     f"{worst_late_cycle(forensics.worst)}")
    if cycle_costs:
        lines.append("  " + cycle_costs)
    pz = forensics.pauses
    lines.append(f"  outside the node's work: {pz.gc_count} garbage collections (longest "
                 f"{pz.gc_max_s * 1e3:.2f} ms, {pz.gc_s * 1e3:.2f} ms in all); the main thread waited "
                 f"{cpu_wait_s:.3f} s for a CPU")
    st = rt.status
    for name, ld in snap.pitch_links.items():
        f = ld.force
        lines.append(f"  pitch_link/{name:6s} F [{f[0]: .4e}, {f[1]: .4e}, {f[2]: .4e}] N on the horn; pitch "
                     f"controls {[round(float(v), 6) for v in rt.pitch]} rad")
    if received["swashplate"] or pitch_links:
        lines.append(f"  swashplate: {received['swashplate']} commands received, "
                     f"{rejected['swashplate']} rejected")
    # swashplate, hub motion and airload inputs are counted on lines of their own; the loads add up:
    # received = applied + superseded + pending + rejected
    lines.append(f"  inputs: {received['load']} loads received: {st.applied_inputs} applied, "
                 f"{st.superseded_inputs} superseded by a newer load on the same target before a step, "
                 f"{rt.pending_inputs} pending, {rejected['load']} rejected; "
                 f"{received['rotor_speed']} rotor_speed commands received, "
                 f"{rejected['rotor_speed']} rejected")
    if counts.load_clouds:
        lines.append(f"  loads clouds: {counts.load_clouds} received, their loads counted as loads above")
    if received["hub_twist"] or received["hub_accel"]:
        v, a, w, al = rt.hub_motion()
        lines.append(f"  hub motion: {received['hub_twist']} hub/twist, {received['hub_accel']} "
                     f"hub/accel received; in effect (rotor_shaft): velocity {list(v)!r} m/s, acceleration "
                     f"{list(a)!r} m/s^2, body rate {list(w)!r} rad/s, angular acceleration {list(al)!r} rad/s^2")
    lines.append(f"  airloads: {received['airloads']} received, {st.applied_airloads} applied, "
                 f"{st.superseded_airloads} superseded, {rt.pending_airloads} pending, "
                 f"{rejected['airloads']} rejected")
    lines.append(f"  point loads: {rt.input_load_count} load topic load(s) in effect, each added to "
                 "the model file's point load on its target (a newer one replaces only the topic's)")

    def wrench(ld) -> str:
        return f"F {[float(v) for v in ld.force]!r} N  M {[float(v) for v in ld.moment]!r} N m"
    for k, pre in enumerate(prefixes):
        blade = rt.blades[k]
        model, topic = blade.model_loads, blade.input_loads
        for key, ld in sorted(blade.target_loads.items()):
            beam, point, follower = key
            n = rt.system.layout(beam).beam.n_points
            parts = (f" = model file {wrench(model[key])} + topic {wrench(topic[key])}"
                     if key in model and key in topic else " (model file)" if key in model else " (topic)")
            lines.append(f"  load {pre}{conv.node_frame(beam, point, n, not follower)} {wrench(ld)}{parts}"
                         + (" (blade frame)" if blade.azimuth != 0.0 and not follower else ""))
    for k, pre in enumerate(prefixes):
        for beam in rt.system.beam_index:
            d = rt.blades[k].airloads(beam)
            if d is not None:
                ds = np.diff(d.s)[:, None]
                f = np.sum(0.5 * ds * (d.force[:-1] + d.force[1:]), axis=0)
                lines.append(f"  airloads {topics.AIRLOADS.name(beam, pre)} in {d.frame}: {len(d.s)} points on s "
                             f"[{d.s[0]:.6g}, {d.s[-1]:.6g}] m, integral of f "
                             f"{[float(v) for v in f]!r} N")
    rec = recorder
    if rec is not None:
        files = ", ".join(str(f) for f in rec.files) or "none"
        lines.append(f"  recorded {rec.messages} messages to {files}"
                     + (f"; {rec.faults} recorder fault(s), {rec.lost} message(s) not recorded; last: {rec.error}"
                        if rec.error else ""))
    by = {k: n for k, n in counts.by_reason(rt.status).items() if n}
    if by:
        lines.append("  rejected by reason: " + ", ".join(f"{kind} {reason} {n}" for (kind, reason), n
                                                          in sorted(by.items())))
    return "\n".join(lines)
