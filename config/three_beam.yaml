# The paper's combined 3-beam test (section 3.1): two inboard beams, cantilevered
# at the hub, joined by a rigid clevis to an outer beam; Table 1 properties for all
# three; 50 N tip force along z.  The paper gives no lengths: here the inboard
# beams are 0.5 m long at y = +/-0.02 m and the outer beam is 1.0 m long.
name: three_beam
description: Paper section 3.1 combined 3-beam test (Table 1 properties, 50 N tip force).
beams:
  - name: inboard_1
    geometry: {keypoints: [[0.0, 0.02, 0.0], [0.5, 0.02, 0.0]], elements: 10}
    section: &table1
      EA: 1.0e6        # N
      GJ: 50.0         # N m^2
      EI_flap: 50.0    # N m^2
      EI_lag: 1.0e3    # N m^2
      mass_per_length: 0.20   # kg/m
      i11: 9.9e-5      # kg m  (I-polar)
      i22: 1.01e-4     # kg m  (I-theta)
    start: clamped
  - name: inboard_2
    geometry: {keypoints: [[0.0, -0.02, 0.0], [0.5, -0.02, 0.0]], elements: 10}
    section: *table1
    start: clamped
  - name: outer
    geometry: {keypoints: [[0.5, 0.0, 0.0], [1.5, 0.0, 0.0]], elements: 20}
    section: *table1
    point_loads:
      - {at: end, force: [0.0, 0.0, 50.0]}   # N
clevis:
  master: {beam: outer, at: start}
  members:
    - {beam: inboard_1, at: end}
    - {beam: inboard_2, at: end}
solver:
  load_steps: 2
