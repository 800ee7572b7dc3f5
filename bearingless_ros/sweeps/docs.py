"""The text of ``docs/sweeps.md``: the sweep file reference rendered from
``spec.SWEEP_SCHEMA`` and the result columns from ``case.COLUMNS`` (single
source; ``python tools/gen_config_docs.py`` writes it, a test keeps it current)."""
from __future__ import annotations

from ..configuration.limits import MAX_DEPTH, MAX_FILE_BYTES, MAX_VALUES
from ..configuration.schema import render_markdown
from .case import COLUMNS
from .trim_case import TRIM_COLUMNS
from .runner import MAX_WORKERS, WORKERS_PER_CORE, cluster_config_yaml
from .spec import MAX_CASES, SWEEP_SCHEMA

__all__ = ["sweeps_reference"]

INTRO = """# Design sweeps

Many cases of one model (rotor speeds, snubber stiffnesses, loads, model variants), each solved as
one task on a **Dask distributed** cluster: a local cluster by default, any Dask scheduler when given.

```sh
.venv/bin/python -m bearingless_ros sweep config/sweeps/snubber_study.yaml --out runs/snubber_study      # local cluster
.venv/bin/python -m bearingless_ros sweep config/sweeps/snubber_study.yaml --out runs/snubber_study --workers 2
.venv/bin/python -m bearingless_ros sweep config/sweeps/snubber_study.yaml --out runs/snubber_study --scheduler tcp://head:8786
.venv/bin/python -m bearingless_ros sweep report runs/snubber_study --out runs/snubber_study/report
# installed with pip: bearingless-rotor sweep ...   (`sweep SWEEP.yaml` is short for `sweep run SWEEP.yaml`)
```

```python
from bearingless_ros.sweeps import load_sweep, run_sweep, make_report

if __name__ == "__main__":      # a script needs the guard: a local cluster's workers import it again
    sweep = load_sweep("config/sweeps/snubber_study.yaml")    # validated, expanded into sweep.cases
    run = run_sweep(sweep, "runs/snubber_study", workers=2)
    make_report("runs/snubber_study", out="runs/snubber_study/report")   # table.md, table.csv, figures
    import pandas as pd
    table = pd.read_parquet("runs/snubber_study/cases.parquet")
```

## A sweep file

`config/sweeps/snubber_study.yaml` (shipped; `test/sweeps/test_sweeps.py` checks that this page shows it as it
is):

```yaml
name: snubber_study
model: ../bo105_bmr_snubber.yaml             # relative to this file
analysis: {type: modes, modes: 6}
grid:                                        # cartesian product: 3 x 2 = 6 cases
  rotor.rotor_speed: [0.0, 30.0, 44.506]
  snubbers[0].stiffness_translation: [[2.0e5, 1.0e6, 1.0e6], [8.0e5, 1.0e6, 1.0e6]]
cases:                                       # and explicit cases after the grid's
  - name: heavy_tip
    set:
      rotor.rotor_speed: 44.506
      beams[name=blade].point_loads[0].force: [0.0, 0.0, 500.0]
```

A time-run sweep names a scenario file and may override it too (`config/sweeps/gust_study.yaml`,
shipped: `sweep config/sweeps/gust_study.yaml --out runs/gust_study`):

```yaml
name: gust_study
model: ../bo105_bmr.yaml                      # relative to this file
scenario: ../scenarios/gust.yaml              # docs/config.md, "Scenario files"
analysis: {type: simulate, duration: 2.0, dt: 3.92e-4, statistics_from: 0.5}
grid:
  scenario.rotor_speed: [[[0.0, 40.0]], [[0.0, 44.506]]]
  scenario.loads[0].force: [[0.0, 0.0, 100.0], [0.0, 0.0, 200.0]]
```

A trim sweep trims every case in steady flight (`config/sweeps/trim_study.yaml`, shipped:
`sweep config/sweeps/trim_study.yaml --out runs/trim_study`; a small articulated rotor, seconds a case):

```yaml
name: trim_study
model: ../articulated_rotor.yaml             # relative to this file
analysis: {type: trim, thrust_coefficient: 0.005, collective: 0.1, steps_per_revolution: 36}
grid:
  analysis.advance_ratio: [0.1, 0.2, 0.3]
```

Its rows have the trimmed controls (rad), the targets achieved, the periodicity error and the mean
and 1P..NP amplitudes of every quantity of the trimmed periodic state (columns below); a case the
trim cannot meet (stall, a control at its limit, no convergence) is a `failed` row whose `error` is
the trim's one line, and the sweep goes on.  The angles of a trim sweep (`collective`, `cyclic_cos`,
`cyclic_sin`, `flapping`) are in rad, as the columns; the `trim` command takes degrees.

### Override paths

A path addresses one field of the base **model** file (docs/config.md), of the **scenario** file
(`scenario.` prefix) or of the **analysis** settings (`analysis.` prefix, e.g. a time-step study
over `analysis.dt`): field names joined by `.`, list items by index `[k]` (from 0) or by selector
`[field=value]` (the one item whose field has that value):

| path | sets |
|---|---|
| `rotor.rotor_speed` | the rotor speed of the static / steady solve (rad/s) |
| `snubbers[0].stiffness_translation` | the first snubber's k_u, a list of 3 numbers (N/m) |
| `snubbers[name=snubber].stiffness_rotation[1]` | one component |
| `beams[name=blade].point_loads[0].force` | the blade's first point load (N) |
| `beams[name=blade].section.EI_flap` | one section property |
| `solver.load_steps` | solver settings |
| `scenario.loads[0].force`, `scenario.rotor_speed` | the scenario's first load history, its speed schedule |

Paths are checked against the file formats' schemas before anything runs; a missing mapping on the
way is created (`solver.tolerance` in a file without `solver`), a list item must exist.  YAML
anchors of the base file are resolved first, so an override changes only the place it names.  In
a flow mapping (`{...}`) a path with brackets must be quoted; block style needs no quotes.  The
order of application: the sweep's `set`, then the grid point's values, then the case's `set`.

### Validation

A sweep file is read like a model file (docs/config.md, "Files"): UTF-8 YAML of at most {max_bytes}
bytes (1 MiB), one document, with at most {max_values} values (every use of a YAML alias counts again)
nested at most {max_depth} levels; a key may appear once per mapping.  Every case is expanded and
validated before the first one runs: the base model (and scenario) on their own, as the files they
are (an error there names the file, the field and the range), the paths, the sweep's `set` on its
own, every grid value on its own (so that a bad value is named by its axis and position), every
case's merged model and scenario against their validators (an error of an explicit case names its
`set`), and every case's structural system is built.  Errors are one line naming the file, the case
and the path, and the command exits with 2:

    sweep error: snubber_study.yaml: grid: rotor.rotor_sped: rotor.rotor_sped: unknown field (allowed in rotor: rotor_speed, ...)
    sweep error: snubber_study.yaml: grid: rotor.rotor_speed[2] = fast: model rotor.rotor_speed: must be a number, got 'fast'
    sweep error: snubber_study.yaml: case 'heavy_tip' (cases[0]): set: beams[name=blade].point_loads[3].force: beams[name=blade].point_loads[3]: no such item (...)
    sweep error: snubber_study.yaml: grid: rotor.rotor_speed: empty list of values: a grid axis needs at least one
    sweep error: snubber_study.yaml: model: ../config/nope.yaml: cannot read file (No such file or directory)
    sweep error: snubber_study.yaml: model: ../config/bad.yaml: beams[0].section.EI_flap: must be >= 1e-12, <= 1e+18 N m^2, got -5
    sweep error: snubber_study.yaml: set: model rotor: must be a mapping, got 5
    sweep error: snubber_study.yaml: case 'heavy_tip' (cases[0]): set: model rotor.rotor_speed: must be a number, got 'fast'

Two cases that would run exactly the same thing are an error too.  A sweep has at most {max_cases}
cases.

## Running

- One Dask task per case (a case is the unit of retry).  The default cluster is a `LocalCluster` on
  127.0.0.1 with one single-threaded worker process per core (`--workers N` for another count: 1 to
  {workers_per_core} per core this process may use, at most {max_workers}; cases are CPU-bound, so workers beyond the
  cores only share them, and each is a whole Python process).
- `--scheduler tcp://host:8786` uses an existing cluster instead (the address, `[SCHEME://]HOST:PORT`,
  is checked before connecting).  Start one with
  `dask scheduler` on one machine and `dask worker tcp://host:8786 --nthreads 1` on each machine
  (one worker process per core: `--nworkers N`), with this package installed in the workers'
  environment (same version: the driver checks that every worker can run a case before the first
  one).  The model is shipped to the workers as the merged YAML text of each case, and results come
  back to the driver, which writes every file: workers need no disk shared with the driver.  (The
  local cluster's workers, on the driver's disk, write each case's files and record into the output
  directory themselves, and only the end of the task crosses to the driver: no result is shipped.)
  A nanny (the default of `dask worker`) sets `MALLOC_TRIM_THRESHOLD_` in its worker, which turns
  off glibc's adaptive mmap threshold: every large array of a case is then a fresh mmap (about
  8 x the page faults, 5-20 % more CPU per case here); the driver names such workers.  Start them
  with `--no-nanny`, or give them the config file below.  The local cluster's settings
  (docs/performance.md "Design sweeps on Dask"): no statistical profiler in the workers (it samples
  every thread's stack every 10 ms, a good part of why a case once cost 13-40 % more CPU in a worker
  than in a plain loop), no `MALLOC_TRIM_THRESHOLD_`, and Dask's periodic housekeeping lengthened
  (otherwise about 20 ms of CPU per second in each idle worker and 40 ms/s in the scheduler with its
  nannies).  For a cluster of your own, the same as a Dask config file (`~/.config/dask/sweeps.yaml`
  on the scheduler's and every worker's machine, or in the directory that `DASK_CONFIG` names),
  generated from the runner's settings:

  ```yaml
<<DASK_CONFIG>>  ```
- Numba kernels: every worker loads them from its machine's package cache
  (`~/.cache/bearingless_ros/numba/`, docs/performance.md "Cold start") before the first case, so
  no case compiles anything; a machine with a cold cache compiles once (1 – 3 minutes), and the
  driver says so.  The `kernel_compiles` column counts compiles during a case (0 when warm).
- A progress line on the terminal: cases done (of the whole sweep), failed, running, elapsed, ETA.
- A case that fails — the solver does not converge, a time step fails after its cut-backs, any error,
  or its worker is lost (after Dask's own retries on other workers) — is recorded with its error and
  never stops the others.
- A scheduler that is lost (killed, its machine down, the network cut) ends the run with one line
  and exit 2, `lost the Dask scheduler at tcp://head:8786; 48 of 192 cases done, 144 not run; rerun
  the same command to go on`: the cases that had not come back are not failed but `pending` in the
  table and `sweep.json`, and the rerun (on the same scheduler restarted or another one) runs them.
  Workers that all go away while the scheduler stays leave the cases waiting at the scheduler, and
  the sweep with them: after 10 s without workers the driver says so (`the Dask scheduler at ... has
  no workers left (...); the sweep waits for workers: ...`), and once more when workers are back
  and the sweep goes on; Ctrl-C stops it as always.
- **Resumable**: each case is keyed by a hash of its merged model text, scenario text and analysis
  settings.  A rerun with the same `--out` skips every case whose record says `ok`, and runs the
  failed and missing ones; editing the sweep file (another grid value, a new case) reuses every
  case that did not change.  Ctrl-C (or SIGTERM) stops cleanly: running cases are cancelled, the
  local cluster is shut down, and the table and `sweep.json` are written with everything finished so
  far.  A driver killed outright (SIGKILL) loses only the cases that were running; the rerun rebuilds
  the table.  One driver at a time per output directory (a lock).  Another sweep (another name or
  file) run into the same `--out` is said on stderr: the table and `sweep.json` then describe it, and
  the first sweep's finished cases stay in `cases/` (running it there again reuses them).
- **Durable**: a case's files and record are written (to a temporary name, then renamed) before the
  case is counted or shown as finished, so a killed driver or worker loses no finished case.  They
  are fsynced (to survive a crash of the machine or a power cut) in batches, at most one second
  after the case finished, and all of them before the command returns.  A machine crash can lose
  the cases of that last second: their records are then missing, torn, or do not match their files
  (each record names its files with their sizes), and a rerun computes them again.
- Exit codes: 0 every case ok, 1 some case failed, 2 bad input (sweep file, arguments, output
  directory, cluster: one that cannot be started or reached, or a scheduler lost during the run),
  130 interrupted.

## Output directory

| path | content |
|---|---|
| `cases.parquet` | one row per case (columns below); `pandas.read_parquet` |
| `cases/<key16>/record.json` | the case's outcome: status, error and traceback, results, worker, attempts, run id, its files and their sizes; when it started and its record was written (`started`, `finished`: `time.time()`; `started_monotonic`, `finished_monotonic`: `time.monotonic()` of the worker's machine, for timing a local cluster) |
| `cases/<key16>/result.json` | `static`, `modes`: full results (per-beam arrays, clevis loads, hub reactions, joints; the modes with shapes), as `static --json` |
| `cases/<key16>/run.mcap` | `simulate`: the run in the rotor node's recording layout (topics, frames, metadata; docs/ros.md) at `record_rate` (section loads and markers at the node's default 10 Hz), readable by `log info/plot/export/compare` (docs/logs.md) |
| `sweep.json` | the sweep file (path, text, parsed analysis, override paths), package version and source digest, environment (Python, platform, library versions, cores, numba cache), counts, every case's key and status, and one entry per run (command, workers, times, whether it was interrupted or lost its scheduler) |

`<key16>`: the first 16 hex digits of the case key.  Each record is written last and atomically and
names its files with their sizes, so a record on disk whose files match is a complete case.

## Report

`sweep report DIR [--out DIR/report] [--x PATH] [--y COLUMN ...]` writes `table.md`, `table.csv`
and PNG figures: one figure per group of results and varied parameter, the parameter on the x axis,
one line per value of the other varied parameters; the x axis names the parameter with the unit its file
format gives it (`rotor.rotor_speed (rad/s)`), each panel's y axis the unit of its column.  A
list-valued parameter is plotted by its
component that varies (`snubbers[0].stiffness_translation[0]`).  Default groups: `modes` — mode
frequencies in frequency order and by kind (first lag, first flap, ...), tip displacements, the blade-root clevis loads and hub reactions; `static` — the same
without the frequencies; `simulate` — the blade-root clevis Fz harmonics 1P..NP and statistics, tip
displacement maxima and RMS.  `--y` picks columns by shell pattern (`'mode_*_hz'`,
`'clevis_blade_fz_N_*p'`), `--x` one parameter.  Failed and pending cases are listed, not plotted.

## Columns of cases.parquet

| column | meaning |
|---|---|
| `case` | case name (grid points `grid_<k>`, explicit cases by their `name`) |
| `status` | `ok`, `failed` or `pending` (not run yet: interrupted, or the scheduler was lost) |
| `error` | why a case failed (one line) |
| `analysis` | `static`, `modes`, `simulate` or `trim` |
| `wall_time_s` | time the case took on its worker, s |
| `cpu_time_s` | CPU time of the worker process during the case, s, all its threads (Dask's own included; below `wall_time_s` when the machine is shared) |
| `thread_cpu_s` | CPU time of the thread that ran the case, s (the case alone) |
| `attempts` | how many runs of the sweep have run this case |
| `worker` | the Dask worker that ran it |
| `kernel_compiles` | numba kernels compiled during the case (0 with a warm cache) |
| `key` | the case key (SHA-256 of merged model text, scenario text, analysis settings) |
| `result_file` | the case's result file, relative to DIR |
| `set:<path>` | the value of every override path (a number, or the JSON text of a list) |

The harmonics are a least-squares fit of a mean and 1P..NP cosines and sines of the azimuth (the
integral of the recorded rotor speed) over the window: give `statistics_from` past the start
transient and a `duration` that leaves several whole revolutions in the window (fewer than one gives
NaN).

Results (a failed case keeps only `converged`, `newton_iterations`, `residual`, `simulated_time_s`,
`steps`: the last state it reached is not its result):

"""


def sweeps_reference() -> str:
    """Markdown of docs/sweeps.md."""
    rows = ["| column | unit | analyses | meaning |", "|---|---|---|---|"]
    rows += [f"| `{c}` | {u} | {a} | {m} |" for c, u, a, m in COLUMNS + TRIM_COLUMNS]
    dask_config = "".join(f"  {line}\n" for line in cluster_config_yaml().splitlines())
    intro = INTRO
    for k, v in {"{max_cases}": f"{MAX_CASES:,}", "{max_bytes}": str(MAX_FILE_BYTES), "{max_values}": str(MAX_VALUES),
                 "{max_depth}": str(MAX_DEPTH), "{workers_per_core}": str(WORKERS_PER_CORE),
                 "{max_workers}": str(MAX_WORKERS), "<<DASK_CONFIG>>": dask_config}.items():
        intro = intro.replace(k, v)
    return (intro + "\n".join(rows)
            + "\n\n## Sweep file fields\n\nGenerated from the validator.\n\n"
            + render_markdown(SWEEP_SCHEMA))
