# The whole BO-105/BMR-like rotor: four identical bo105_bmr.yaml blades at
# azimuths 0, 90, 180 and 270 deg in the rotating hub frame (psi_k = 2 pi k / 4).
# Each blade has the beams, supports and the 100 N tip force of bo105_bmr.yaml
# in its own blade-aligned frame; the blades share the rotor speed.
# REPRESENTATIVE PROPERTIES, as in bo105_bmr.yaml.
extends: bo105_bmr.yaml
name: bo105_rotor
description: Representative BO-105/BMR-like four-bladed bearingless rotor (bo105_bmr.yaml blades), 100 N tip force per blade.
rotor:
  blades: 4
