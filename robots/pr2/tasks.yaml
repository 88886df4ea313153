name: pr2
locked_joints: {torso_lift_joint: 0.1, head_pan_joint: 0.0, head_tilt_joint: 0.0, laser_tilt_mount_joint: 0.0,
  l_gripper_l_finger_joint: 0.0, l_gripper_l_finger_tip_joint: 0.0, l_gripper_l_parallel_root_joint: 0.0, l_gripper_r_finger_joint: 0.0, l_gripper_r_finger_tip_joint: 0.0, l_gripper_r_parallel_root_joint: 0.0,
  r_gripper_l_finger_joint: 0.0, r_gripper_l_finger_tip_joint: 0.0, r_gripper_l_parallel_root_joint: 0.0, r_gripper_r_finger_joint: 0.0, r_gripper_r_finger_tip_joint: 0.0, r_gripper_r_parallel_root_joint: 0.0}
q0: [1.15, 0.14, 1.83, -1.67, 0.15, -1.16, -1.87, -1.37, 0.76, -0.58, -1.85, 1.66, -1.29, -0.97]
tasks:
  - name: left_hand_position
    description: l_gripper_tool_frame position in world axes
    type: position
    frame: l_gripper_tool_frame
    axes: [x, y, z]
    K: 400.0
    D: 80.0
  - name: left_hand_orientation
    description: l_gripper_tool_frame orientation (roll/pitch/yaw, R = Rz*Ry*Rx)
    type: orientation
    frame: l_gripper_tool_frame
    coordinates: euler_xyz
    K: [4.0, 100.0, 100.0]    # the roll about the gripper's axis moves only the wrist roll link
    damping_ratio: 0.7
  - name: right_hand_position
    description: r_gripper_tool_frame position in world axes
    type: position
    frame: r_gripper_tool_frame
    axes: [x, y, z]
    K: 400.0
    D: 80.0
  - name: right_hand_orientation
    description: r_gripper_tool_frame orientation (roll/pitch/yaw, R = Rz*Ry*Rx)
    type: orientation
    frame: r_gripper_tool_frame
    coordinates: euler_xyz
    K: [4.0, 100.0, 100.0]    # the roll about the gripper's axis moves only the wrist roll link
    damping_ratio: 0.7
  - name: elbows
    description: upper-arm rolls (each elbow on its self-motion circle)
    type: joint
    joints: [l_upper_arm_roll_joint, r_upper_arm_roll_joint]
    K: 50.0
    D: 5.0
