# bo105_bmr.yaml with an elastomeric snubber (paper section 3.3) between the
# inboard end of the torque tube (r = 0.30 m) and flexbeam_1 at the same radius.
# Snubber stiffness and damping are REPRESENTATIVE values for an elastomeric
# bearing (stiff radially and in shear, soft in rotation), not measured data.
extends: bo105_bmr.yaml
name: bo105_bmr_snubber
description: Representative BO-105/BMR-like blade with a torque-tube/flexbeam snubber, 100 N tip force.
snubbers:
  - name: snubber
    torque_tube: {beam: torque_tube, at: start}
    flexbeam: {beam: flexbeam_1, s: 0.05}          # r = 0.30 m
    stiffness_translation: [2.0e5, 1.0e6, 1.0e6]  # N/m
    stiffness_rotation: [50.0, 200.0, 200.0]       # N m/rad
    damping_translation: [200.0, 1000.0, 1000.0]  # N s/m
    damping_rotation: [0.5, 2.0, 2.0]              # N m s/rad
