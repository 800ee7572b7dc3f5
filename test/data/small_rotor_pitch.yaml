# test/data/small_rotor.yaml with two blades and a pitch link on each torque tube's inboard end
# (horn 0.05 m towards the leading edge, link 0.15 m straight down to the swashplate).
extends: small_rotor.yaml
name: small_rotor_pitch
rotor:
  blades: 2
pitch_links:
  - name: pitch_link
    horn: {beam: torque_tube, at: start}
    horn_arm: [0.0, 0.05, 0.0]
    swashplate: {radius: 0.158114, phase: 0.321751, height: -0.15}
    stiffness: 1.0e6
    damping: 20.0
