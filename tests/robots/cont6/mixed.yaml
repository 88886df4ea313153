# Every remaining variant of the new task types (checked at the tasks stage: x, J, J̇q̇).
name: cont6_mixed
tasks:
  - {name: com_z, type: com, axes: [z], K: 100.0, D: 20.0}
  - {name: wrist_xyz, type: relative_orientation, frame: tool, relative_to: link3, K: 30.0, D: 8.0}
  - {name: elbow_y, type: relative_position, frame: link5, relative_to: link1, expressed_in: world, axes: [y],
     K: 100.0, D: 20.0}
  - {name: flange_z, type: relative_orientation, frame: link6, relative_to: link5, coordinates: z, K: 30.0, D: 8.0}
