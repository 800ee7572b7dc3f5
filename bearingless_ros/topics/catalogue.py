"""Every topic of the rotor node, declared once (``spec.Topic``).

The order of ``TOPICS`` is the order of the node's publishers and
subscriptions, of the recording's channels and of the tables in
docs/ros.md; ``layout.expand`` turns it into the topics of one rotor.
"""
from __future__ import annotations

from .. import codec
from . import encoders as enc
from .spec import INPUT, OUTPUT, LogSeries, RateGroup, Topic, TopicQos

__all__ = [
    "STATE_RATE", "DETAIL_RATE", "MARKERS_RATE", "DIAGNOSTICS_RATE", "INPUT_RATE", "RATE_GROUPS",
    "OUTPUT_QOS", "INPUT_QOS", "TOPICS", "OUTPUTS", "INPUTS", "BY_KEY",
    "POSES", "SECTION_LOADS", "CLEVIS_WRENCH", "HUB_WRENCH", "PITCH_LINK_WRENCH", "DAMPER_WRENCH", "DAMPER_STATE",
    "AERO_WRENCH", "AERO_INFLOW", "AERO_ROTOR", "HUB_TOTAL", "HUB_ROTOR_SPEED", "HUB_SWASHPLATE", "MARKERS",
    "DIAGNOSTICS",
    "CLOCK", "ROTOR_SPEED", "SWASHPLATE", "HUB_TWIST", "HUB_ACCEL", "LOAD", "LOAD_CLOUD", "AIRLOADS",
]

# ---------------------------------------------------------------- rate groups (docs/decisions/025)
#: what a stack steers by and must not see late: poses, the clevis and hub wrenches, rotor speed, /clock
STATE_RATE = RateGroup("state", "publish_rate", 100.0, "`publish_rate`")
#: what a stack reads to watch the structure, not to steer by: section loads, dampers, pitch links, the
#: built-in aerodynamics, the swashplate in effect (the slots of every publish_rate / detail_rate-th cycle)
DETAIL_RATE = RateGroup("detail", "detail_rate", 10.0, "`detail_rate`")
MARKERS_RATE = RateGroup("markers", "markers_rate", 10.0, "`markers_rate`")
DIAGNOSTICS_RATE = RateGroup("diagnostics", "diagnostics_rate", 2.0,
                             "`diagnostics_rate` (and at least as often in wall time)")
INPUT_RATE = RateGroup("input", None, None, "as sent")
RATE_GROUPS = (STATE_RATE, DETAIL_RATE, MARKERS_RATE, DIAGNOSTICS_RATE, INPUT_RATE)

# ---------------------------------------------------------------- QoS (KEEP_LAST, RELIABLE, VOLATILE)
OUTPUT_QOS = TopicQos("qos_depth", 10)
INPUT_QOS = TopicQos("input_queue_depth", 1000)

_WRENCH = ("fx", "fy", "fz", "mx", "my", "mz")
_PITCH = ("theta0", "theta1c", "theta1s")


def _output(key, pattern, type_name, doc, encode, rate=STATE_RATE, **kw) -> Topic:
    return Topic(key, pattern, type_name, OUTPUT, rate, OUTPUT_QOS, "".join(doc), encode=encode, **kw)


def _input(key, pattern, type_name, doc, decode, **kw) -> Topic:
    return Topic(key, pattern, type_name, INPUT, INPUT_RATE, INPUT_QOS, "".join(doc), decode=decode, **kw)


# ---------------------------------------------------------------- outputs
POSES = _output(
    "poses", "beams/{beam}/poses", "geometry_msgs/msg/PoseArray",
    ("every node's deformed pose, frame `rotor_hub`",),
    enc.poses, per_blade=True, element="beams",
    log=LogSeries("nodes", codec.pose_positions, ("x", "y", "z"), "m", keyed="element", every=True,
                  tables=("tip", "nodes")),
    frame="`rotor_hub`", units="m")
SECTION_LOADS = _output(
    "section_loads", "beams/{beam}/section_loads", "sensor_msgs/msg/PointCloud2",
    ("per node: `x, y, z` (m, `rotor_hub`), `s` (arc length, m), internal force `fx, fy, fz` (N) and ",
     "moment `mx, my, mz` (N m) in hub-frame components (mean of the two adjacent elements), float64"),
    enc.section_loads, rate=DETAIL_RATE, per_blade=True, element="beams",
    frame="`rotor_hub`", units="m; N, N m")
CLEVIS_WRENCH = _output(
    "clevis", "clevis/{beam}/wrench", "geometry_msgs/msg/WrenchStamped",
    ("load the beam transmits to the clevis (the Lagrange multipliers), applied at the beam's clevis ",
     "node, frame `<beam>/<node>/hub_aligned`"),
    enc.clevis_wrench, per_blade=True, element="clevis",
    log=LogSeries("clevis", codec.wrench_values, _WRENCH, "N, N m", keyed="element", every=True,
                  tables=("clevis",)),
    frame="`<beam>/<node>/hub_aligned`", units="N, N m")
HUB_WRENCH = _output(
    "hub", "hub/{beam}/wrench", "geometry_msgs/msg/WrenchStamped",
    ("reaction of the hub on each cantilevered beam root, frame `<beam>/root/hub_aligned`",),
    enc.hub_wrench, per_blade=True, element="hub",
    log=LogSeries("hub", codec.wrench_values, _WRENCH, "N, N m", keyed="element", every=True, tables=("hub",)),
    frame="`<beam>/root/hub_aligned`", units="N, N m")
PITCH_LINK_WRENCH = _output(
    "pitch_link", "pitch_link/{name}/wrench", "geometry_msgs/msg/WrenchStamped",
    ("models with `pitch_links`: the link's load on its pitch horn, reduced to the horn's beam node ",
     "(force N, moment N m about the node: the horn arm × the force), frame `<beam>/<node>/hub_aligned`; ",
     "per blade (`blade_<k>/` prefix).  The link is in compression when the force points away from the ",
     "swashplate.  The damping part leaves out the rate of a pitch ramp in progress (not that of the ",
     "cyclic pitch)"),
    enc.pitch_link_wrench, rate=DETAIL_RATE, per_blade=True, element="pitch_links",
    log=LogSeries("pitch_link", codec.wrench_values, _WRENCH, "N, N m", keyed="element", every=True,
                  tables=("pitch_link",)),
    frame="`<beam>/<node>/hub_aligned`", units="N, N m")
DAMPER_WRENCH = _output(
    "damper_wrench", "dampers/{name}/wrench", "geometry_msgs/msg/WrenchStamped",
    ("models with axial `dampers`: the damper's load on its first point `a` (force T n along the line to ",
     "the other point, N; no moment), frame `<beam>/<node>/hub_aligned` of that point; per blade ",
     "(`blade_<k>/` prefix)"),
    enc.damper_wrench, rate=DETAIL_RATE, per_blade=True, element="dampers",
    frame="`<beam>/<node>/hub_aligned`", units="N")
DAMPER_STATE = _output(
    "damper", "dampers/{name}/state", "geometry_msgs/msg/Vector3Stamped",
    ("the same damper's state: `x` = stroke s (m, elongation from the undeformed length), `y` = stroke ",
     "rate (m/s), `z` = tension T = K s + c s_dot (N, positive pulls the points together); same frame ",
     "and prefix.  Recorded; `log info/export/plot` show it (`damper` table)"),
    enc.damper_state, rate=DETAIL_RATE, per_blade=True, element="dampers",
    log=LogSeries("damper", codec.vector3_values, ("stroke", "rate", "tension"), "m, m/s, N", keyed="element",
                  every=True, tables=("damper",)),
    frame="`<beam>/<node>/hub_aligned`", units="m, m/s, N")
AERO_WRENCH = _output(
    "aero", "aero/wrench", "geometry_msgs/msg/WrenchStamped",
    ("models with an `aerodynamics:` block: the built-in air load's resultant on the blade, force (N, ",
     "the sum over the aerodynamic elements) and moment about the hub centre (N m), frame `rotor_hub`: ",
     "`force.z` is the blade's thrust, `-torque.z` the torque it takes to turn it; per blade ",
     "(`blade_<k>/` prefix; `AeroState.hub_force`, `hub_moment`)"),
    enc.aero_wrench, rate=DETAIL_RATE, per_blade=True, when="aerodynamics",
    log=LogSeries("aero", codec.wrench_values, _WRENCH, "N, N m", keyed="blade", every=True, tables=("aero",)),
    frame="`rotor_hub`", units="N, N m")
AERO_INFLOW = _output(
    "inflow", "aero/inflow", "geometry_msgs/msg/Vector3Stamped",
    ("the same models: `x` = induced velocity v_i (m/s, down through the disc; 0 with `inflow: none`), ",
     "`y` = inflow ratio λ = (v_i + V_z)/(ΩR), `z` = advance ratio μ = V_xy/(ΩR), frame `rotor_hub`; per ",
     "blade (each blade's integrator solves its own uniform inflow, or holds the rotor's with ",
     "`inflow_coupling: rotor`; with `inflow: bemt` `x` is the annuli's area-weighted mean).  With ",
     "`inflow: pitt_peters` it ",
     "carries the three Pitt–Peters states instead: `x` = v_0, `y` = v_s, `z` = v_c (m/s; induced ",
     "velocity v_0 + v_s (r/R) sin ψ + v_c (r/R) cos ψ at azimuth ψ in `rotor_shaft`), each blade's own"),
    enc.aero_inflow, rate=DETAIL_RATE, per_blade=True, when="aerodynamics",
    log=LogSeries("inflow", codec.vector3_values, ("induced_velocity", "inflow_ratio", "advance_ratio"),
                  "m/s, -, -", keyed="blade", every=True, tables=("inflow",)),
    frame="`rotor_hub`", units="m/s, -, -")
AERO_ROTOR = _output(
    "aero_rotor", "aero/rotor", "geometry_msgs/msg/Vector3Stamped",
    ("the same models, rotor-level (no prefix): `x` = rotor thrust (N), `y` = rotor torque (N m), `z` = ",
     "rotor power (W), frame `rotor_hub`: with N blades the sum of the blades' (in general the blades' ",
     "mean of `AeroState.rotor_*`, i.e. `aerodynamics.blades` times the mean blade); with one blade of ",
     "an N-bladed rotor N times the blade's.  A rotor split over processes (`blades`) has it from the ",
     "summing node (`rotor_sums`) instead, from the blades' `aero/wrench` and `hub/rotor_speed`"),
    enc.aero_rotor, rate=DETAIL_RATE, when="rotor_aero",
    log=LogSeries("aero_rotor", codec.vector3_values, ("thrust", "torque", "power"), "N, N m, W", every=True,
                  tables=("aero_rotor",)),
    frame="`rotor_hub`", units="N, N m, W")
HUB_TOTAL = _output(
    "hub_total", "hub/wrench", "geometry_msgs/msg/WrenchStamped",
    ("the summing node of a rotor split over processes (`rotor_sums`, started by `bearingless-rotor rotor`): ",
     "the sum of every blade's hub reactions (`hub/<beam>/wrench`), force (N) and moment about the hub ",
     "centre (N m), frame `rotor_hub`, published once every blade's reactions of that stamp have arrived"),
    enc.hub_total, when="rotor_sums",
    frame="`rotor_hub`", units="N, N m")
HUB_ROTOR_SPEED = _output(
    "hub_rotor_speed", "hub/rotor_speed", "std_msgs/msg/Float64",
    ("the hub's actual rotor speed (rad/s) as the ramp reaches it (no header: the stamp is the ",
     "recording's log time); of a rotor split over processes, the node with blade 0 publishes it"),
    enc.hub_rotor_speed, when="lead",
    log=LogSeries("rotor_speed", codec.float64_value, (), "rad/s", tables=("rotor_speed",)),
    frame="—", units="rad/s")
HUB_SWASHPLATE = _output(
    "hub_swashplate", "hub/swashplate", "geometry_msgs/msg/Vector3Stamped",
    ("models with `pitch_links`: the actual (ramped) pitch controls θ0, θ1c, θ1s (rad), frame ",
     "`rotor_hub`"),
    enc.hub_swashplate, rate=DETAIL_RATE, when="lead_pitch_control",
    log=LogSeries("pitch", codec.vector3_values, _PITCH, "rad", tables=("pitch",)),
    frame="`rotor_hub`", units="rad")
MARKERS = _output(
    "markers", "markers", "visualization_msgs/msg/MarkerArray",
    ("the deformed reference lines (LINE_STRIP) and nodes (SPHERE_LIST) in `rotor_hub`",),
    enc.markers, rate=MARKERS_RATE,
    frame="`rotor_hub`", units="m")
DIAGNOSTICS = _output(
    "diagnostics", "/diagnostics", "diagnostic_msgs/msg/DiagnosticArray",
    ("status `<node>: solver`: OK / WARN (lagging more than one publish period behind the pacing target, ",
     "inputs rejected, step cut back, recording resumed after a fault, another node of the same name) / ",
     "ERROR (solver diverged: the event once, or for as long as the rotor is stalled; a recording that ",
     "is not being written); the message lists every condition, the worst first; values below"),
    None, rate=DIAGNOSTICS_RATE,
    log=LogSeries("diagnostics", None, tables=("diagnostics",)),
    frame="—", units="—")
CLOCK = _output(
    "clock", "/clock", "rosgraph_msgs/msg/Clock",
    ("only with `publish_clock` (of a rotor split over processes, the node with blade 0)",),
    enc.clock, when="lead_clock",
    frame="—", units="s")

# ---------------------------------------------------------------- inputs
ROTOR_SPEED = _input(
    "rotor_speed", "rotor_speed", "std_msgs/msg/Float64",
    ("rotor speed command (rad/s); the hub speed ramps to it with zero angular acceleration at both ends ",
     "and peak `rotor_acceleration`.  Rejected: NaN, inf (`non_finite`), < 0, > `max_rotor_speed` ",
     "(`out_of_range`), bytes that are not a Float64 (`malformed`)."),
    codec.read_float64,
    log=LogSeries("rotor_speed_command", codec.float64_value, (), "rad/s", tables=("rotor_speed",)),
    frame="—", units="rad/s")
SWASHPLATE = _input(
    "swashplate", "swashplate", "geometry_msgs/msg/Vector3Stamped",
    ("pitch command (rad): `x` = θ0 (collective), `y` = θ1c, `z` = θ1s; every blade's pitch link follows ",
     "θ(ψ) = θ0 + θ1c cos ψ + θ1s sin ψ at its own azimuth ψ = ψ_k + rotor azimuth (the header is not ",
     "used).  The controls ramp to the command together along one cosine ramp (zero rate at both ends, ",
     "peak rate `pitch_rate`).  Rejected: NaN, inf (`non_finite`), any \\|θ\\| > `max_pitch` or a model ",
     "without `pitch_links` (`out_of_range`), bytes that are not a Vector3Stamped (`malformed`); a ",
     "command with which the solver diverges is taken back (`diverged`, Solver trouble)."),
    codec.read_vector3_stamped,
    log=LogSeries("pitch_command", codec.vector3_values, _PITCH, "rad", tables=("pitch",)),
    frame="— (θ0, θ1c, θ1s)", units="rad")
HUB_TWIST = _input(
    "hub_twist", "hub/twist", "geometry_msgs/msg/TwistStamped",
    ("hub (fuselage) motion: the shaft's linear velocity (m/s) and angular velocity (rad/s, body rate ",
     "beyond the rotor spin), components in `header.frame_id` = `rotor_shaft`; holds until ",
     "replaced.  Turned into the rotating frame at the current azimuth every step (docs/theory.md (T34)): ",
     "the body rate turns the hub frame (centrifugal, gyroscopic loads); the linear velocity does not ",
     "load the structure (only its rate does) and is kept for the record.  Rejected: another frame ",
     "(`wrong_frame`), non-finite components (`non_finite`), \\|v\\| > `max_hub_velocity` or \\|ω\\| > ",
     "`max_body_rate` (`out_of_range`), bytes that are not a TwistStamped (`malformed`)."),
    codec.read_twist_stamped,
    log=LogSeries("hub_twist", codec.twist_values, ("vx", "vy", "vz", "wx", "wy", "wz"), "m/s, rad/s",
                  frames="hub_twist_frames", tables=("hub_motion",)),
    frame="`rotor_shaft`", units="m/s, rad/s")
HUB_ACCEL = _input(
    "hub_accel", "hub/accel", "geometry_msgs/msg/AccelStamped",
    ("the shaft's linear acceleration (m/s², the hub origin's inertial acceleration: acts as a gravity ",
     "−a) and angular acceleration (rad/s²), `rotor_shaft` components; hold until replaced.  From the ",
     "time it arrives the body rate follows the angular acceleration (ω(t) = ω_k + α (t − t_k), from the ",
     "rate in effect then; a later `hub/twist` sets the rate again), limited to `max_body_rate`, so that ",
     "a stack publishing both gets a consistent rate history.  Rejected as `hub/twist`, limits ",
     "`max_hub_acceleration`, `max_body_acceleration`."),
    codec.read_accel_stamped,
    log=LogSeries("hub_accel", codec.accel_values, ("ax", "ay", "az", "alphax", "alphay", "alphaz"),
                  "m/s^2, rad/s^2", frames="hub_accel_frames", tables=("hub_motion",)),
    frame="`rotor_shaft`", units="m/s², rad/s²")
LOAD = _input(
    "load", "load", "geometry_msgs/msg/WrenchStamped",
    ("a point load on a beam node.  `header.frame_id` names the node and the frame of the wrench: ",
     "`blade/tip` = follower load in the node's section frame (turns with it); `blade/tip/hub_aligned` = ",
     "dead load with hub-frame components; it acts at the node.  A load is **added** to the model file's ",
     "`point_loads` on the same node and of the same kind (a follower `blade/tip` load to the file's ",
     "follower load there, a `hub_aligned` load to its dead one), never replacing them, as airloads add ",
     "to the file's `distributed_loads` and a scenario's loads to the file's (`include_model_loads`): ",
     "the file's loads are part of the model, the topic carries the stack's external load.  It holds ",
     "until the next message on the same target replaces it; that replaces only the topic's load, never ",
     "the file's (send zeros to remove the topic's load: the file's stays).  Rejected: unknown frame ",
     "(`unknown_target`; the warning lists the valid targets), non-finite components (`non_finite`), ",
     "\\|F\\| > `max_load_force` or \\|M\\| > `max_load_moment` (`over_limit`; exactly at the limit is ",
     "accepted), bytes that are not a WrenchStamped (`malformed`)."),
    codec.read_wrench_stamped, per_blade=True,
    log=LogSeries("loads", codec.wrench_values, tables=("loads",)),
    frame="`<beam>/<node>` (follower) or `<beam>/<node>/hub_aligned`", units="N, N m")
AIRLOADS = _input(
    "airloads", "beams/{beam}/airloads", "sensor_msgs/msg/PointCloud2",
    ("distributed airloads on the beam, for a stack that computes its own aerodynamics (Airloads ",
     "below).  Rejected: a cloud without the float64 fields `s fx fy fz mx my mz` or with inconsistent ",
     "offsets or steps (`bad_layout`), a frame other than `rotor_hub` or `<beam>/section` ",
     "(`unknown_frame`), NaN or inf (`non_finite`), stations `s` decreasing, outside [0, beam length] or ",
     "a single one (`out_of_range`), more than `max_airload_points` points or any \\|f\\| > ",
     "`max_airload_force`, \\|m\\| > `max_airload_moment` (`over_limit`; at the limit is accepted), bytes ",
     "that are not a PointCloud2 (`malformed`)."),
    codec.read_airloads, per_blade=True, element="beams",
    frame="`rotor_hub` or `<beam>/section`", units="s in m; N/m, N m/m")

LOAD_CLOUD = _input(
    "load_cloud", "loads", "sensor_msgs/msg/PointCloud2",
    ("many point loads on the blade in one message (Loads in bulk below): `header.frame_id` lists targets as ",
     "`load` names them, separated by `;` (`blade/tip;blade/node_3/hub_aligned`); each point is one load, its ",
     "UINT32 field `target` the index of its target in that list (0 = the first), FLOAT64 `fx fy fz` (N) and ",
     "`mx my mz` (N m) its wrench in that target's frame.  Every load acts and is counted exactly as one `load` ",
     "message on its target, sent in the order of the points.  Checked as a whole: one bad load rejects the ",
     "cloud, all its loads counted as rejected.  Rejected: a cloud without those fields (count 1) or with ",
     "overlapping fields or inconsistent steps (`bad_layout`), a target in the list that the model does not ",
     "have or an index beyond the list (`unknown_target`), NaN or inf (`non_finite`), more than ",
     "`max_bulk_loads` points or any \\|F\\| > `max_load_force`, \\|M\\| > `max_load_moment` (`over_limit`; ",
     "at the limit is accepted), bytes that are not a PointCloud2 (`malformed`)."),
    codec.read_load_cloud, per_blade=True,
    log=LogSeries("loads", codec.load_cloud_values, tables=("loads",)),
    frame="targets listed in the frame id, `;`-separated", units="N, N m")

OUTPUTS = (POSES, SECTION_LOADS, CLEVIS_WRENCH, HUB_WRENCH, PITCH_LINK_WRENCH, DAMPER_WRENCH, DAMPER_STATE,
           AERO_WRENCH, AERO_INFLOW, AERO_ROTOR, HUB_TOTAL, HUB_ROTOR_SPEED, HUB_SWASHPLATE, MARKERS, DIAGNOSTICS,
           CLOCK)
INPUTS = (ROTOR_SPEED, SWASHPLATE, HUB_TWIST, HUB_ACCEL, LOAD, LOAD_CLOUD, AIRLOADS)
TOPICS = OUTPUTS + INPUTS
BY_KEY = {t.key: t for t in TOPICS}
if len(BY_KEY) != len(TOPICS):          # pragma: no cover - a declaration error
    raise ValueError("two topics of the catalogue have one key")
