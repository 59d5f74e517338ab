# Broken: the start state names a joint the UR5e does not have.
start_state:
  joint_state:
    name: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint, gripper_finger_joint]
    position: [0.0, -1.2, 1.3, -1.5, -1.5707963267948966, 0.0, 0.02]
goal_constraints:
  - joint_constraints:
      - {joint_name: shoulder_pan_joint, position: -0.8, tolerance_above: 0.001, tolerance_below: 0.001, weight: 1.0}
      - {joint_name: shoulder_lift_joint, position: -1.0, tolerance_above: 0.001, tolerance_below: 0.001, weight: 1.0}
      - {joint_name: elbow_joint, position: 1.6, tolerance_above: 0.001, tolerance_below: 0.001, weight: 1.0}
      - {joint_name: wrist_1_joint, position: -2.1, tolerance_above: 0.001, tolerance_below: 0.001, weight: 1.0}
      - {joint_name: wrist_2_joint, position: -1.5707963267948966, tolerance_above: 0.001, tolerance_below: 0.001, weight: 1.0}
      - {joint_name: wrist_3_joint, position: 0.5, tolerance_above: 0.001, tolerance_below: 0.001, weight: 1.0}
