# test/data/small_rotor.yaml as a three-bladed rotor (psi_k = 0, 120, 240 deg).
extends: small_rotor.yaml
name: small_rotor_3
rotor:
  blades: 3
