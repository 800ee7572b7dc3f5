# A small bearingless blade for the ROS tests (fast to start and step):
# two flexbeams, a torque tube and a blade joined by a clevis.
name: small_rotor
rotor:
  nominal_speed: 20.0
  spin_up_time: 1.0
beams:
  - name: flexbeam_1
    geometry: {keypoints: [[0.1, 0.02, 0.0], [0.4, 0.02, 0.0]], elements: 3}
    section: &flex {EA: 2.0e7, GJ: 200.0, EI_flap: 800.0, EI_lag: 2.0e4, mass_per_length: 1.0, i11: 1.0e-3, i22: 1.0e-4, i33: 9.0e-4}
    start: clamped
  - name: flexbeam_2
    geometry: {keypoints: [[0.1, -0.02, 0.0], [0.4, -0.02, 0.0]], elements: 3}
    section: *flex
    start: clamped
  - name: torque_tube
    geometry: {keypoints: [[0.15, 0.0, 0.0], [0.4, 0.0, 0.0]], elements: 2}
    section: {EA: 2.0e7, GJ: 1.0e4, EI_flap: 2.0e3, EI_lag: 4.0e3, mass_per_length: 1.0, i11: 5.0e-3, i22: 2.5e-3, i33: 2.5e-3}
  - name: blade
    geometry: {keypoints: [[0.4, 0.0, 0.0], [2.0, 0.0, 0.0]], elements: 6}
    section: {EA: 5.0e7, GJ: 8.0e3, EI_flap: 6.0e3, EI_lag: 1.5e5, mass_per_length: 4.0, i11: 0.02, i22: 0.001, i33: 0.019}
    point_loads:
      - {at: end, force: [0.0, 0.0, 20.0]}
clevis:
  master: {beam: blade, at: start}
  members:
    - {beam: flexbeam_1, at: end}
    - {beam: flexbeam_2, at: end}
    - {beam: torque_tube, at: end}
