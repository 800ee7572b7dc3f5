# A scenario file for `bearingless-rotor simulate` (docs/config.md, "Scenario files"), written for
# config/bo105_bmr.yaml (its pitch link `pitch_link`):
#   bearingless-rotor simulate config/bo105_bmr.yaml --scenario config/scenarios/cyclic_pitch.yaml --dt 3.92e-4
# The rotor turns at a constant 425 RPM; from 0.02 s to 0.12 s the swashplate ramps to 5 deg
# collective with 2 deg cos and -1 deg sin cyclic (theta = theta0 + theta1c cos psi + theta1s sin psi,
# psi the blade azimuth), then holds; the model's own 100 N tip force is held.
name: cyclic_pitch
duration: 0.3                          # s (--duration overrides)
rotor_speed: [[0.0, 44.506]]           # [time s, rotor speed rad/s]: constant 425 RPM
pitch:                                 # [time s, theta0, theta1c, theta1s (rad)], piecewise linear
  - [0.02, 0.0, 0.0, 0.0]
  - [0.12, 0.08727, 0.03491, -0.01745]
include_model_loads: true
