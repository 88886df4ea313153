name: kinova
q0: [0.94, 4.38, 1.46, 0.04, 1.77, -1.87]
tasks:
  - name: hand_position
    description: j2s6s200_end_effector position in world axes
    type: position
    frame: j2s6s200_end_effector
    axes: [x, y, z]
    K: 400.0
    D: 80.0
  - name: hand_orientation
    description: j2s6s200_end_effector orientation (roll/pitch/yaw, R = Rz*Ry*Rx)
    type: orientation
    frame: j2s6s200_end_effector
    coordinates: euler_xyz
    K: [0.3, 50.0, 45.0]      # the roll about the hand's axis moves only the last link
    damping_ratio: 0.7
