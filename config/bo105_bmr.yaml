# A BO-105/BMR-like bearingless rotor blade (paper section 3.2): two flexbeams
# cantilevered at the hub with +/- y offsets from the blade axis, a torque tube
# floating at its inboard end, and a rigid clevis joining flexbeams, torque tube
# and blade root.  100 N tip force along z.
#
# REPRESENTATIVE PROPERTIES.  The paper does not tabulate the BO-105/BMR section
# data (its Fig. 7 plots the flexbeam stiffness).  The values below are plausible
# magnitudes chosen for this model, not measured data: blade radius 4.912 m and
# nominal speed 425 RPM (44.506 rad/s) as for the BO-105; blade mass ~6.5 kg/m,
# flap EI ~1.3e4 N m^2, lag EI ~3e5 N m^2, -8 deg linear twist; the flexbeams
# are torsionally soft and tapered (stiffer at the hub), the torque tube is
# torsionally stiff and soft in bending.
name: bo105_bmr
description: Representative BO-105/BMR-like bearingless blade (two flexbeams, torque tube, clevis), 100 N tip force.
rotor:
  rotor_speed: 0.0          # rad/s: static solve non-rotating (paper Fig. 8)
  nominal_speed: 44.506     # rad/s = 425 RPM
  spin_up_time: 6.0         # s, default spin-up of time runs (cosine ramp from rest); faster
                            # spin-ups of this undamped model excite sensitive high-frequency motion
beams:
  - name: flexbeam_1
    geometry: {keypoints: [[0.25, 0.035, 0.0], [0.90, 0.035, 0.0]], elements: 13}
    sections: &flexbeam_sections
      - {s: 0.0,  EA: 6.0e7, GA2: 1.0e7, GA3: 1.0e7, GJ: 250.0, EI_flap: 2.0e3, EI_lag: 4.0e4,
         mass_per_length: 1.4, i11: 1.0e-3, i22: 1.0e-4, i33: 9.0e-4}
      - {s: 0.65, EA: 4.0e7, GA2: 7.0e6, GA3: 7.0e6, GJ: 150.0, EI_flap: 8.0e2, EI_lag: 2.5e4,
         mass_per_length: 1.0, i11: 7.0e-4, i22: 7.0e-5, i33: 6.3e-4}
    start: clamped
  - name: flexbeam_2
    geometry: {keypoints: [[0.25, -0.035, 0.0], [0.90, -0.035, 0.0]], elements: 13}
    sections: *flexbeam_sections
    start: clamped
  - name: torque_tube
    geometry: {keypoints: [[0.30, 0.0, 0.0], [0.90, 0.0, 0.0]], elements: 12}
    section:
      EA: 3.0e7
      GA2: 5.0e6
      GA3: 5.0e6
      GJ: 2.0e4
      EI_flap: 3.0e3
      EI_lag: 8.0e3
      mass_per_length: 1.2
      i11: 8.0e-3
      i22: 4.0e-3
      i33: 4.0e-3
    start: free             # floating inboard end (paper section 3.3)
  - name: blade
    geometry:
      keypoints: [[0.90, 0.0, 0.0], [4.912, 0.0, 0.0]]
      elements: 20
      twist: [0.0, -0.1396]  # rad, -8 deg linear twist
    section:
      EA: 1.0e8
      GA2: 2.0e7
      GA3: 2.0e7
      GJ: 1.6e4
      EI_flap: 1.3e4
      EI_lag: 3.2e5
      mass_per_length: 6.5
      i11: 0.045
      i22: 0.002
      i33: 0.043
    point_loads:
      - {at: end, force: [0.0, 0.0, 100.0]}   # N, dead, along hub z
clevis:
  master: {beam: blade, at: start}
  members:
    - {beam: flexbeam_1, at: end}
    - {beam: flexbeam_2, at: end}
    - {beam: torque_tube, at: end}
# Pitch control (REPRESENTATIVE numbers, not BO-105 data): a pitch horn on the torque
# tube's inboard end, 0.10 m towards the leading edge (+y), and a pitch link 0.25 m long
# straight down to the rotating swashplate ring (attachment radius 0.316 m, 18.4 deg
# ahead of the pitch axis).  Link stiffness 2e6 N/m (a steel link with its bearings);
# with the horn arm that is K h^2 = 2e4 N m/rad against the flexbeams' torsion.
# Zero pitch commands leave the link unloaded in the undeformed state.  Without a snubber the
# torque tube's inboard end is held vertically by the link alone and the tube (soft in bending)
# bends: a collective command then reaches the blade root at only ~0.19 of its value (static,
# 0 and 425 RPM); with the snubber of bo105_bmr_snubber.yaml, which supports the tube's root as
# on the BMR, ~0.8-0.9.
pitch_links:
  - name: pitch_link
    horn: {beam: torque_tube, at: start}
    horn_arm: [0.0, 0.10, 0.0]           # m, hub frame
    swashplate: {radius: 0.31623, phase: 0.32175, height: -0.25}   # m, rad, m: below the horn end
    stiffness: 2.0e6                     # N/m
# Built-in aerodynamics (REPRESENTATIVE, not BO-105 data): NACA 23012-like linear airfoil
# (lift slope 5.73 /rad, zero-lift angle -1.2 deg, c_d0 0.008, c_m0 -0.01), chord 0.27 m from the
# blade root (r = 0.9 m, the root cut-out) to the tip, aerodynamic centre on the reference line.  The
# -8 deg linear twist is the geometry's (the section frames carry it, so the air sees it).  The
# blade's pitch is set here: a fixed 11.5 deg (0.20 rad) rigging pitch at every station, because
# this file's pitch link passes only ~0.19 of a swashplate command to the blade (see above); with it
# the hovering rotor makes about 17 kN (C_T ~ 0.004) at 425 RPM.  Uniform momentum inflow for the
# BO-105's four blades (this file models one of them).
aerodynamics:
  air_density: 1.225          # kg/m^3, sea level
  inflow: momentum
  blades: 4
  beams:
    - beam: blade
      stations:
        - {s: 0.0,   chord: 0.27, twist: 0.20}     # m, m, rad (fixed pitch; the -8 deg twist is the geometry's)
        - {s: 4.012, chord: 0.27, twist: 0.20}
      airfoil: {lift_slope: 5.73, alpha_0: -0.0209, drag_coefficient: 0.008, moment_coefficient: -0.01}
solver:
  load_steps: 2
