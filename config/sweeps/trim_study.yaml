# Wind-tunnel trim over advance ratio: the controls and the 1P..4P loads of the small articulated
# rotor trimmed to C_T = 0.005 (docs/sweeps.md).  python -m bearingless_ros sweep config/sweeps/trim_study.yaml --out runs/trim_study
name: trim_study
model: ../articulated_rotor.yaml             # relative to this file
analysis: {type: trim, thrust_coefficient: 0.005, collective: 0.1, steps_per_revolution: 36}
grid:
  analysis.advance_ratio: [0.1, 0.2, 0.3]
