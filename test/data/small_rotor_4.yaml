# test/data/small_rotor.yaml as a four-bladed rotor (psi_k = 0, 90, 180, 270 deg): the split rotor's tests.
extends: small_rotor.yaml
name: small_rotor_4
rotor:
  blades: 4
