# Broken: the goal leaves out a chain joint (wrist_3_joint).
start_state:
  joint_state:
    name: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint]
    position: [0.0, -1.2, 1.3, -1.5, -1.5707963267948966, 0.0]
goal_constraints:
  - joint_constraints:
      - {joint_name: shoulder_pan_joint, position: -0.8}
      - {joint_name: shoulder_lift_joint, position: -1.0}
      - {joint_name: elbow_joint, position: 1.6}
      - {joint_name: wrist_1_joint, position: -2.1}
      - {joint_name: wrist_2_joint, position: -1.5707963267948966}
