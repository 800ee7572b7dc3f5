# A scenario file for `bearingless-rotor simulate` (docs/config.md, "Scenario files"), written for
# config/bo105_bmr.yaml:
#   bearingless-rotor simulate config/bo105_bmr.yaml --scenario config/scenarios/pitch_rate.yaml --dt 3.92e-4
# The rotor turns at a constant 425 RPM while the fuselage pitches nose-up at 0.2 rad/s, reached
# over 0.1 s (a linear ramp of the body rate in the non-rotating shaft frame): the blade feels the
# 1/rev gyroscopic flap moment 2 Omega q I_beta on top of the model's own 100 N tip force.
name: pitch_rate
duration: 0.3                          # s (--duration overrides)
rotor_speed: [[0.0, 44.506]]           # [time s, rotor speed rad/s]: constant 425 RPM
include_model_loads: true
hub_motion:
  frame: rotor_shaft                   # components in the non-rotating shaft frame
  angular_velocity: [[0.0, 0.0, 0.0, 0.0], [0.1, 0.0, 0.2, 0.0]]   # [time s, p, q, r rad/s]
