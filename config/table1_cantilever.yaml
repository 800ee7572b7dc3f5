# Test beam of the paper's Table 1 (section 3.1), as a 1 m cantilever with a
# 50 N tip force along hub z.  With EI_flap = 50 N m^2 and L = 1 m the load
# parameter P L^2 / EI is 1: Mattiasson's elastica gives w/L = 0.30172,
# -u/L = 0.05643, tip rotation 0.46135 rad (EA is large, shear is rigid).
#
# Table 1 -> fields: mass per span 0.20 kg/m -> mass_per_length;
# I-polar 9.9e-5 kg m -> i11 (torsional inertia per length);
# I-theta 1.01e-4 kg m -> i22 (flapwise rotary inertia per length).
# Table 1 gives no lagwise inertia; i33 = i11 - i22 would be negative, so the
# lagwise rotary inertia is left at zero (it only matters in dynamics).
name: table1_cantilever
description: Paper Table 1 test beam, cantilevered, 50 N tip force along z.
beams:
  - name: beam
    geometry:
      keypoints: [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]   # m
      elements: 20
    section:
      EA: 1.0e6        # N
      GJ: 50.0         # N m^2   (Table 1 "Torsion")
      EI_flap: 50.0    # N m^2
      EI_lag: 1.0e3    # N m^2
      mass_per_length: 0.20   # kg/m
      i11: 9.9e-5      # kg m
      i22: 1.01e-4     # kg m
    start: clamped
    end: free
    point_loads:
      - at: end
        force: [0.0, 0.0, 50.0]   # N, dead load along hub z
solver:
  load_steps: 1
