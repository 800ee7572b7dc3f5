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
