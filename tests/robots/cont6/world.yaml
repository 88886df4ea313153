# Tool position relative to link1 in world axes and the tool's absolute orientation (euler_zyx).
name: cont6_world
q0: [0.0, 0.3, 0.8, 0.5, 0.9, 0.0]
tasks:
  - {name: reach, type: relative_position, frame: tool, relative_to: link1, expressed_in: world, K: 100.0, D: 20.0}
  - {name: tool_rpy, type: orientation, frame: tool, coordinates: euler_zyx, K: 40.0, D: 8.0}
