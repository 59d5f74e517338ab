# A MotionBenchMaker scene as robowflex writes it (robowflex_library/src/yaml.cpp): each
# allowed_collision_matrix row a plain list of booleans, points and quaternions as lists, the
# header left out for 'world', a virtual joint at the identity. mbm_enabled_scene.yaml is the
# same scene with the rows as moveit_msgs/AllowedCollisionEntry; mbm_flow_scene.yaml the same
# again with keys reordered and flow-style lists. The ACM allows base_link-shoulder_link,
# upper_arm_link-forearm_link, base_link-table and wrist_3_link-box.
name: mbm_fixture
robot_state:
  joint_state:
    name: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint]
    position: [0, -1.57, 1.57, 0, 0, 0]
  multi_dof_joint_state:
    joint_names: [virtual_joint]
    transforms:
      - translation: [0, 0, 0]
        rotation: [0, 0, 0, 1]
    twist:
      - linear: [0, 0, 0]
        angular: [0, 0, 0]
    wrench:
      - force: [0, 0, 0]
        torque: [0, 0, 0]
  is_diff: false
robot_model_name: ur5e
fixed_frame_transforms:
  - child_frame_id: world
    transform:
      translation: [0, 0, 0]
      rotation: [0, 0, 0, 1]
allowed_collision_matrix:
  entry_names: [base_link, shoulder_link, upper_arm_link, forearm_link, wrist_1_link, wrist_2_link, wrist_3_link, table, box, post]
  entry_values:
    - [false, true, false, false, false, false, false, true, false, false]
    - [true, false, false, false, false, false, false, false, false, false]
    - [false, false, false, true, false, false, false, false, false, false]
    - [false, false, true, false, false, false, false, false, false, false]
    - [false, false, false, false, false, false, false, false, false, false]
    - [false, false, false, false, false, false, false, false, false, false]
    - [false, false, false, false, false, false, false, false, true, false]
    - [true, false, false, false, false, false, false, false, false, false]
    - [false, false, false, false, false, false, true, false, false, false]
    - [false, false, false, false, false, false, false, false, false, false]
  default_entry_names: [post]
  default_entry_values: [false]
world:
  collision_objects:
    - id: table
      pose:
        position: [0, 0, 0]
        orientation: [0, 0, 0, 1]
      primitives:
        - type: box
          dimensions: [0.8, 1.2, 0.1]
      primitive_poses:
        - position: [0.6, 0, -0.05]
          orientation: [0, 0, 0, 1]
    - id: box
      pose:
        position: [0.5, 0.3, 0.2]
        orientation: [0, 0, 0.3826834323650898, 0.9238795325112867]
      primitives:
        - type: box
          dimensions: [0.1, 0.1, 0.2]
      primitive_poses:
        - position: [0, 0, 0]
          orientation: [0, 0, 0, 1]
    - header:
        frame_id: base_link
      id: post
      primitives:
        - type: cylinder
          dimensions: [0.6, 0.03]
      primitive_poses:
        - position: [-0.4, 0.4, 0.3]
          orientation: [0, 0, 0, 1]
is_diff: true
