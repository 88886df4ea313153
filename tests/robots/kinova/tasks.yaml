# Kinova Jaco2 6-DOF (j2s6s200 of example-robot-data): joints 1, 4 and 6 are continuous.
name: kinova
q0: [0.0, 3.6, 1.2, 0.5, 2.5, 0.3]
tasks:
  - {name: hand, type: position, frame: j2s6s200_end_effector, K: 200.0, D: 30.0}
  - {name: hand_rpy, type: orientation, frame: j2s6s200_end_effector, coordinates: euler_zyx, K: 50.0, D: 10.0}
