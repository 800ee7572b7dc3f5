# A small articulated rotor for steady-flight studies (trim, periodic state; docs/aeromechanics.md):
# four practically rigid blades of 5 m hinged in flap at the shaft, each on a feathering hinge whose
# pitch horn a stiff pitch link drives from the swashplate (the blade's pitch is the command), an
# untwisted 0.3 m chord with a linear airfoil that stalls at 0.25 rad, uniform momentum inflow.
# The rigid articulated blade of Johnson's Helicopter Theory (Lock number 8.6): a trim takes seconds
# where the BO-105/BMR blade takes minutes.  config/sweeps/trim_study.yaml trims it over advance ratio.
name: articulated_rotor
rotor: {nominal_speed: 40.0, blades: 4}
beams:
  - name: cuff                                 # massless rigid link from the flap hinge to the feathering hinge
    geometry: {keypoints: [[0.0, 0.0, 0.0], [0.05, 0.0, 0.0]], elements: 1}
    section: {EA: 1.0e12, GJ: 1.0e9, EI_flap: 1.0e9, EI_lag: 1.0e9}
  - name: blade
    geometry: {keypoints: [[0.05, 0.0, 0.0], [5.0, 0.0, 0.0]], elements: 10}
    section: {EA: 1.0e12, GJ: 1.0e9, EI_flap: 1.0e9, EI_lag: 1.0e9, mass_per_length: 10.0}
hinges:
  - {name: flap, slave: {beam: cuff, at: start}, axis: [0.0, 1.0, 0.0]}
  - {name: feather, slave: {beam: blade, at: start}, master: {beam: cuff, at: end}, axis: [1.0, 0.0, 0.0]}
pitch_links:
  - name: pitch_link
    horn: {beam: blade, at: start}
    horn_arm: [-0.05, 0.2, 0.0]                 # to a point on the flap axis: no pitch-flap coupling
    swashplate: {radius: 0.2, phase: 1.5707963267948966, height: -0.3}
    stiffness: 1.0e9
aerodynamics:
  air_density: 1.225
  inflow: momentum
  radius: 5.0
  beams:
    - beam: blade
      stations: [{s: 0.0, chord: 0.3, ac_offset: 0.15}, {s: 4.95, chord: 0.3, ac_offset: 0.15}]
      airfoil: {lift_slope: 5.73, drag_coefficient: 0.0, stall_angle: 0.25}
