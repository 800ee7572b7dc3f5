# An articulated blade: a stiff hub arm clamped at the hub, a flap hinge at its outer end (hinge
# offset 0.3 m) and a 4.7 m blade beyond it, 500 N up at the tip (docs/model.md, "Hinges and pitch
# control").  python -m bearingless_ros static examples/flap_hinge.yaml --rotor-speed 40
name: flap_hinge
rotor: {nominal_speed: 40.0}
beams:
  - name: hub_arm
    geometry: {keypoints: [[0.0, 0.0, 0.0], [0.3, 0.0, 0.0]], elements: 2}
    section: {EA: 1.0e9, GJ: 1.0e7, EI_flap: 1.0e7, EI_lag: 1.0e7, mass_per_length: 1.0, i11: 1.0e-3, i22: 5.0e-4, i33: 5.0e-4}
    start: clamped
  - name: blade
    geometry: {keypoints: [[0.3, 0.0, 0.0], [5.0, 0.0, 0.0]], elements: 10}
    section: {EA: 5.0e8, GJ: 5.0e4, EI_flap: 5.0e4, EI_lag: 1.0e6, mass_per_length: 8.0, i11: 0.02, i22: 0.001, i33: 0.019}
    point_loads:
      - {at: end, force: [0.0, 0.0, 500.0]}
hinges:
  - name: flap_hinge
    slave: {beam: blade, at: start}
    master: {beam: hub_arm, at: end}   # omit for a hinge to the hub
    axis: [0.0, -1.0, 0.0]             # hub frame; -y: flap up (tip +z) is a positive angle
    stiffness: 0.0                     # N m/rad
