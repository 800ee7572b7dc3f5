"""The text of ``docs/config.md``, rendered from the schemas (single source)."""
from __future__ import annotations

from .model_config import MODEL_SCHEMA
from .scenario import SCENARIO_SCHEMA
from .schema import render_markdown

INTRO = """# Model file reference

A model file is YAML.  SI units throughout (m, rad, N, N m, kg, s); the unit
column says which.  Frames: the **hub frame a** (origin on the rotor axis, z up
along the axis, rotating with the rotor) for positions, dead loads and
results; the **section frame b** (e1 along the beam, e2 in-plane/lag, e3
out-of-plane/flap) for section properties; the **deformed section frame B**
for internal forces and follower loads.

Unknown fields are errors, every number is range-checked, and an error names
the file, the field and what is allowed, e.g.

    config error: model.yaml: beams[0].section.EI_flap: must be > 0 N m^2, got -5

Numbers may be written `1e6`, `1.0e6` or `1.0e+6`; `rigid`/`inf` is allowed
where the table says so.  This page is generated from the validator
(`python tools/gen_config_docs.py`); a test keeps it in sync.

## Example

```yaml
name: table1_cantilever
beams:
  - name: beam
    geometry:
      keypoints: [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]
      elements: 20
    section: {EA: 1.0e6, GJ: 50.0, EI_flap: 50.0, EI_lag: 1.0e3, mass_per_length: 0.2}
    start: clamped
    point_loads:
      - {at: end, force: [0.0, 0.0, 50.0]}
```

## Fields

"""


SCENARIO_INTRO = """
## Scenario files

A scenario file (`bearingless-rotor simulate CONFIG --scenario FILE`) gives the inputs of a time run:
the rotor speed as a piecewise-linear schedule and point loads with a time profile.  Without one,
`simulate` spins the rotor up from rest to `rotor.nominal_speed` over `rotor.spin_up_time` (cosine
ramp) with the model's point loads.

```yaml
name: gust
rotor_speed: [[0.0, 44.506]]          # constant 425 RPM
loads:
  - {beam: blade, at: end, force: [0.0, 0.0, 200.0], profile: step, start: 0.05}
  - {beam: blade, at: end, force: [0.0, 0.0, 50.0], profile: sine, frequency: 7.08}
```

"""


def config_reference() -> str:
    """Markdown of the model-file and scenario-file reference."""
    return (INTRO + render_markdown(MODEL_SCHEMA) + SCENARIO_INTRO
            + render_markdown(SCENARIO_SCHEMA, root="scenario"))


LOGS_INTRO = """# Analysing recorded runs

Recordings of the rotor node (`record_path`, docs/ros.md) are MCAP files in the rosbag2 layout; any
ROS 2 MCAP file with the node's topics works too (the reader decodes every message through the
schema stored in the file).

```sh
.venv/bin/python -m bearingless_ros log info runs/bo105_bmr.mcap          # duration, topics, rates, model, min/max/RMS
.venv/bin/python -m bearingless_ros log export runs/bo105_bmr.mcap --csv runs/csv [--parquet runs/pq]
.venv/bin/python -m bearingless_ros log plot runs/bo105_bmr.mcap --out runs/plots [--times 0,3,6]
.venv/bin/python -m bearingless_ros log compare runs/plain.mcap runs/snubber.mcap --out runs/cmp
.venv/bin/python -m bearingless_ros log recover runs/killed.mcap runs/recovered.mcap
```

```python
from bearingless_ros.logs import RunLog
with RunLog("runs/bo105_bmr.mcap") as log:       # namespace= when a file holds several nodes
    run = log.load()                             # one streaming pass; start=, end= (s), every=k
run.tip_displacement["blade"].values             # (k, 3) m;  .time (k,) s since the start
run.clevis["flexbeam_1"].values                  # (k, 6) fx, fy, fz (N), mx, my, mz (N m)
run.to_frame("clevis")                           # tidy pandas DataFrame (tables below)
```

Reading streams: one chunk at a time, so a multi-GB file never sits in memory; only the extracted
series do (`nodes=False` skips the node positions, `every=k` decimates).  Long files show a progress
bar (always with `--progress`, by default for files over 50 MB on a terminal).

Each channel's decoder is compiled from the `ros2msg` definition stored with it
(`bearingless_ros/logs/cdr.py`, plain CDR, either byte order); definitions it does not handle
(`wstring`) fall back to mcap-ros2's generic decoder.  `RunLog.messages()` yields any topic's decoded
messages: objects with the fields as attributes, with arrays of primitives as numpy arrays and arrays
of flat messages (all fields primitives of one size, e.g. `Pose`) as numpy structured arrays
(`msg.poses["position"]["x"]`; `cdr.to_rows` gives a plain (n, k) array).  Read throughput is in
docs/performance.md.

Bad input gives a one-line error and exit code 2: not an MCAP file, a profile other than `ros2`, no
rotor topics (the message lists the topics found), several node namespaces without `--namespace`.  A
file without summary and footer (a killed run) is read up to its last complete chunk, with a warning.

Times are seconds since the first message of the run, from header stamps (the log time for
`hub/rotor_speed`, which has none).  Tip displacements are measured from the undeformed tip of the
model recorded in the file's metadata (`model_yaml`), or from the first sample when the file has none.

## Tables (`log export`, `RunData.to_frame`)

Files are named `<run>_<table>.csv` (or `.parquet`); one row per sample and per beam / node / target.

"""


def logs_reference() -> str:
    """Markdown of docs/logs.md."""
    from ..logs.tables import render_markdown as tables_markdown
    return LOGS_INTRO + tables_markdown()
