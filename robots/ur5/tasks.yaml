name: ur5
q0: [0.87, -2.30, -1.87, -0.67, -1.81, 3.32]
tasks:
  - name: tool_position
    description: tool0 position in world axes
    type: position
    frame: tool0
    axes: [x, y, z]
    K: 400.0
    D: 80.0
  - name: tool_orientation
    description: tool0 orientation (roll/pitch/yaw, R = Rz*Ry*Rx)
    type: orientation
    frame: tool0
    coordinates: euler_xyz
    # shaped by the wrist's inertia Omega_ii(q0), as `fndgen check` suggests: a scalar D that damps the
    # slow modes puts the tool-axis roll (tiny inertia) at a pole far too fast for a 1 kHz loop
    K: [[94.4344, -3.43192, 20.2888], [-3.43192, 64.1007, -10.9211], [20.2888, -10.9211, 9.78787]]
    D: [[8.79525, -0.319636, 1.88962], [-0.319636, 5.97009, -1.01715], [1.88962, -1.01715, 0.911604]]
