# The BO-105/BMR blade with a lag damper from the blade root to the hub, and the slow 30 s spin-up of
# docs/tutorials/first-run.md (docs/model.md, "Damping").  `extends` merges mappings key by key, but
# a list replaces the base file's list whole: this adds `dampers` (the base file has none) and leaves
# `beams` as they are.
extends: ../config/bo105_bmr.yaml
rotor: {spin_up_time: 30.0}
dampers:
  - name: lag_damper
    point_a: {beam: blade, at: start}
    hub_point: [0.6, 0.3, 0.0]         # m, hub frame (or point_b: {beam: ..., at: ...})
    damping: 2.0e4                     # N s/m (or elastomeric: {storage_stiffness: ..., loss_factor: ..., reference_frequency: ...})
