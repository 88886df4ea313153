# Tool position in the upper arm's axes, two continuous joints and j2 as joint tasks.
name: cont6_relative
q0: [0.0, 0.3, 0.8, 0.5, 0.9, 0.0]
tasks:
  - {name: tool_in_arm, type: relative_position, frame: tool, relative_to: link2, K: 100.0, D: 20.0}
  - {name: yaw, type: joint, joints: [j1], K: 50.0, D: 10.0}
  - {name: shoulder, type: joint, joints: [j2], K: 50.0, D: 10.0}
  - {name: flange, type: joint, joints: [j6], K: 2.0, D: 0.2}
