"""The text of ``docs/logs.md`` (the log reader's reference), with the
topics read and the table reference rendered from the topic catalogue
(``topics.docs.topics_read_table``, ``tables.COLUMNS``: single source)."""
from __future__ import annotations

from ..topics.docs import topics_read_table
from .tables import render_markdown as tables_markdown

__all__ = ["logs_reference"]

LOGS_INTRO = """# Analysing recorded runs

Recordings of the rotor node (`record_path`, docs/ros.md) are MCAP files in the rosbag2 layout; any
ROS 2 MCAP file with the node's topics works too (the reader decodes every message through the
schema stored in the file).

```sh
.venv/bin/python -m bearingless_ros log info runs/bo105_bmr.mcap          # duration, topics, rates, model, min/max/RMS
.venv/bin/python -m bearingless_ros log export runs/bo105_bmr.mcap --csv runs/csv --parquet runs/pq
.venv/bin/python -m bearingless_ros log plot runs/bo105_bmr.mcap --out runs/plots --times 0,3,6
.venv/bin/python -m bearingless_ros log compare runs/a.mcap runs/b.mcap --out runs/cmp   # the two runs of docs/tutorials/recordings.md
.venv/bin/python -m bearingless_ros log recover runs/killed.mcap runs/recovered.mcap
```

```python
from bearingless_ros.logs import RunLog
with RunLog("runs/bo105_bmr.mcap") as log:       # namespace= when a file holds several nodes
    run = log.load()                             # one streaming pass; start=, end= (s), every=k
run.tip_displacement["blade"].values             # (k, 3) m;  .time (k,) s since the start
run.clevis["flexbeam_1"].values                  # (k, 6) fx, fy, fz (N), mx, my, mz (N m)
run.to_frame("clevis")                           # tidy pandas DataFrame (tables below)
run.aero_rotor.values                            # (k, 3) rotor thrust (N), torque (N m), power (W)
run.aero[0].values, run.inflow[0].values         # blade 0's air-load resultant (k, 6), inflow (k, 3)
```

A model with an `aerodynamics:` block publishes its built-in aerodynamics (docs/ros.md): per blade
`[blade_<k>/]aero/wrench` (the air-load resultant on the blade) and `[blade_<k>/]aero/inflow` (v_i,
lambda, mu), and the rotor's `aero/rotor` (thrust, torque, power).  They are the tables `aero`,
`inflow` and `aero_rotor` (below), `RunData.aero[k]`, `RunData.inflow[k]` (keyed by the blade index k,
0 for a single blade) and `RunData.aero_rotor`; `log info` gives their min/max/RMS and `log plot`
draws them (`<run>_aero.png`).  The air loads of the single elements are not published (in Python:
`RotorRuntime.snapshot(k).aero`, `AeroState.force`, `moment`), so a recording has only the resultants.

Airload inputs (`beams/<beam>/airloads`, PointCloud2, docs/ros.md "Airloads") are recorded as received;
`log info` lists their topics and counts them on its `inputs:` line.  They are not made into tables;
`RunLog.messages(topics=[...])` yields them decoded (fields `s`, `fx` ... `mz` in the point data).

## Topics read

Under the node's namespace (`--namespace` when a file holds several), with the blade prefix
`blade_<k>/` of a rotor of N > 1 blades; `[key]` is the topic-relative beam (or link, damper) name,
`[k]` the blade index.  `RunData.nodes` also gives `tip` and `tip_displacement`.  Other topics are
listed by `log info` and yielded by `RunLog.messages()`.

"""

LOGS_BODY = """
## Rotors of several blades

A recording of a rotor with `rotor.blades: N > 1` has every per-blade topic under the blade prefix
`blade_<k>/` (`blade_2/clevis/flexbeam_1/wrench`, `blade_1/load`); `rotor_speed` and
`hub/rotor_speed` are rotor-level, without prefix.  The reader keys every per-blade series by the
topic-relative beam name, so a single blade reads exactly as before:

```python
run.n_blades, run.blades                         # 4, {0: 0.0, 1: 1.5708, 2: 3.1416, 3: 4.7124} (azimuth psi_k, rad)
run.tip_displacement["blade_2/blade"].values     # (k, 3) m, blade 2's tip (single blade: ["blade"])
run.clevis["blade_0/flexbeam_1"].values          # (k, 6)
df = run.to_frame("tip")                         # columns time_s, blade, beam, ...: one row per blade and beam
df[df.blade == 2]                                #   so df.groupby(["blade", "beam"]) compares blades
run.loads[0].blade, run.loads[0].frame_id        # every load input with the blade it was sent to
```

Positions, displacements and wrenches are in `rotor_hub` for every blade, as published: blade k's
solution (computed in its own blade-aligned frame) turned by psi_k = 2 pi k / N about hub z.  Blade
k's tip displacement is measured from the model's undeformed tip turned by psi_k.  To compare blades
in their own frames turn the vectors back: `v @ bearingless_ros.rotor.arrangement.azimuth_matrix(psi_k)`
(row vectors; that is Rz(-psi_k) v).  `log info` lists the blades and their azimuths and every
quantity per blade; `log plot` draws the side view of the deformed shape in each blade's own frame
(the blades lie on top of each other) and the top view in `rotor_hub`.  A namespace segment
`blade_<k>` directly before `beams/`, `clevis/`, `hub/` or `load` is always read as a blade prefix.

Reading streams: one chunk at a time, so a multi-GB file never sits in memory; only the extracted
series do (`nodes=False` skips the node positions, `every=k` decimates).  Long files show a progress
bar (always with `--progress`, by default for files over 50 MB on a terminal).

Each channel's decoder is compiled from the `ros2msg` definition stored with it
(`bearingless_ros/codec/schema.py`, plain CDR, either byte order); definitions it does not handle
(`wstring`) fall back to mcap-ros2's generic decoder.  `RunLog.messages()` yields any topic's decoded
messages: objects with the fields as attributes, with arrays of primitives as numpy arrays and arrays
of flat messages (all fields primitives of one size, e.g. `Pose`) as numpy structured arrays
(`msg.poses["position"]["x"]`; `bearingless_ros.codec.to_rows` gives a plain (n, k) array).  Read
throughput is in docs/performance.md.

Bad input gives a one-line error and exit code 2: not an MCAP file, a profile other than `ros2`, no
rotor topics (the message lists the topics found), several node namespaces without `--namespace`, a
schema text that is no message definition, an output folder that is a file or cannot be made.  A
file without summary and footer (a killed run) is read up to its last complete chunk, with a warning.
Every chunk's CRC is checked: a damaged chunk is an error that names it, never a silently changed
value.  `log recover IN OUT` rewrites the complete, undamaged records before the first incomplete or
damaged one into a finished file: every channel announced before the cut (also those without
messages), the model and node metadata, and a rosbag2 metadata record with the recovered counts.  It
writes OUT through a temporary file renamed at the end, refuses OUT = IN, an IN that is no MCAP file
and an OUT that exists and is no recording (a device, FIFO, socket, folder or another kind of file: only
an earlier MCAP file is replaced), and removes the reserve file a killed node left beside IN
(`.<name>.reserve`).

## Split recordings

A recording the node split into several files — by `record_max_bytes` / `record_max_duration`, or by
resuming into a new file after a recorder fault (`record_split`, docs/ros.md) — is one run:
`runs/x.mcap`, `runs/x_1.mcap`, `runs/x_2.mcap`, ..., each a finished MCAP file whose `bearingless_ros`
metadata record names the run (`run_id`), the file's place in it (`split_index`) and why it was started
(`split_reason`).  Opening any of them opens them all, in order, as one run: one time axis from the
first message of the first file, the series of all files concatenated (a pause after a recorder fault
is a gap in the time series), topic counts summed.

```python
with RunLog("runs/x_2.mcap") as log:             # any file of the set
    [(s.index, s.path.name, s.reason) for s in log.splits]   # the files, in order
    log.missing_splits                           # indices of files that are not there (deleted), warned about
    run = log.load()                             # the whole run
RunLog("runs/x_2.mcap", splits=False)            # that file alone
```

`log info` lists the files (finished or not, messages, time span, reason); `log export`, `log plot` and
`log compare` read the whole set.  Files of other runs with the same name (another `run_id`) are not
part of it.  A file of the set without summary (a fault that left no room to finish it) is read up to its
last complete chunk, with a warning.

Times are seconds since the first message of the run, from header stamps (the log time for
`hub/rotor_speed`, which has none, and for the inputs a stack sent: `load`, `rotor_speed`, `swashplate`,
`hub/twist`, `hub/accel`, whose stamps the node ignores and which it records at the time they take
effect).  Tip displacements are measured from the undeformed tip of the
model recorded in the file's metadata (`model_yaml`, in the `bearingless_ros` metadata record; files of
older recorders kept it in the `rosbag2` record, which is read too), or from the first sample when the
file has none.  `log info` also shows rosbag2's bag metadata (`serialized_metadata`: version, counts,
distro) when the file has it (`RunLog.bag_metadata`).

## Tables (`log export`, `RunData.to_frame`)

Files are named `<run>_<table>.csv` (or `.parquet`); one row per sample and per blade / beam / node /
target.  Per-blade tables carry the blade index in `blade` (0 for a single-blade rotor) and the bare
beam name in `beam`.  A column's unit ends its name, N m written `Nm` (`mx_Nm`), as in the
`simulate --csv` history and the sweep tables.

"""


def logs_reference() -> str:
    """Markdown of docs/logs.md."""
    return LOGS_INTRO + topics_read_table() + "\n" + LOGS_BODY + tables_markdown()
