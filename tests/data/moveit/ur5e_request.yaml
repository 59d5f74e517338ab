# moveit_msgs/MotionPlanRequest for the UR5e (start joints deliberately out of chain order).
group_name: manipulator
planner_id: RRTConnect
num_planning_attempts: 1
allowed_planning_time: 5.0
start_state:
  joint_state:
    header:
      frame_id: base_link
    name: [wrist_1_joint, shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_2_joint, wrist_3_joint]
    position: [-1.5, 0.1, -1.2, 1.3, -1.5707963267948966, 0.25]
goal_constraints:
  - name: goal
    joint_constraints:
      - {joint_name: shoulder_pan_joint, position: -0.8, tolerance_above: 0.001, tolerance_below: 0.001, weight: 1.0}
      - {joint_name: shoulder_lift_joint, position: -1.0, tolerance_above: 0.001, tolerance_below: 0.001, weight: 1.0}
      - {joint_name: elbow_joint, position: 1.6, tolerance_above: 0.001, tolerance_below: 0.001, weight: 1.0}
      - {joint_name: wrist_1_joint, position: -2.1, tolerance_above: 0.001, tolerance_below: 0.001, weight: 1.0}
      - {joint_name: wrist_2_joint, position: -1.5707963267948966, tolerance_above: 0.001, tolerance_below: 0.001, weight: 1.0}
      - {joint_name: wrist_3_joint, position: 0.5, tolerance_above: 0.001, tolerance_below: 0.001, weight: 1.0}
