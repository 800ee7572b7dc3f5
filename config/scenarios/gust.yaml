# A scenario file for `bearingless-rotor simulate` (docs/config.md, "Scenario files"), written for
# config/bo105_bmr.yaml (beam `blade`):
#   bearingless-rotor simulate config/bo105_bmr.yaml --scenario config/scenarios/gust.yaml --dt 3.92e-4
# The rotor turns at a constant 425 RPM; a 200 N step load hits the blade tip at 0.05 s on top of
# a 50 N sine at 7.08 Hz (1/rev), with the model's own 100 N tip force held.
name: gust
duration: 0.2                          # s (--duration overrides)
rotor_speed: [[0.0, 44.506]]           # [time s, rotor speed rad/s]: constant 425 RPM
include_model_loads: true
loads:
  - {beam: blade, at: end, force: [0.0, 0.0, 200.0], profile: step, start: 0.05}
  - {beam: blade, at: end, force: [0.0, 0.0, 50.0], profile: sine, frequency: 7.08}
