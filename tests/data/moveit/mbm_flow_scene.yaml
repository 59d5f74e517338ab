# mbm_rows_scene.yaml with every key order changed, points and quaternions as {x, y, z(, w)}
# maps, and flow-style lists (the matrix too): the same scene as MoveIt reads it.
is_diff: true
world:
  collision_objects:
    - {primitive_poses: [{orientation: {w: 1.0, x: 0, y: 0, z: 0}, position: {z: -0.05, x: 0.6, y: 0}}], primitives: [{dimensions: [0.8, 1.2, 0.1], type: box}], pose: {orientation: {x: 0, y: 0, z: 0, w: 1}, position: {x: 0, y: 0, z: 0}}, id: table}
    - primitives:
        - {dimensions: [0.1, 0.1, 0.2], type: 1}
      primitive_poses: [{position: {x: 0, y: 0, z: 0}}]
      id: box
      pose: {orientation: {w: 0.9238795325112867, z: 0.3826834323650898}, position: {y: 0.3, z: 0.2, x: 0.5}}
    - operation: add
      primitive_poses:
        - position: [-0.4, 0.4, 0.3]
      primitives:
        - dimensions:
            - 0.6
            - 0.03
          type: cylinder
      id: post
      header: {frame_id: base_link}
allowed_collision_matrix:
  default_entry_values: [false]
  entry_values: [[false, true, false, false, false, false, false, true, false, false], [true, false, false, false, false, false, false, false, false, false], [false, false, false, true, false, false, false, false, false, false], [false, false, true, false, false, false, false, false, false, false], [false, false, false, false, false, false, false, false, false, false], [false, false, false, false, false, false, false, false, false, false], [false, false, false, false, false, false, false, false, true, false], [true, false, false, false, false, false, false, false, false, false], [false, false, false, false, false, false, true, false, false, false], [false, false, false, false, false, false, false, false, false, false]]
  default_entry_names: [post]
  entry_names:
    - base_link
    - shoulder_link
    - upper_arm_link
    - forearm_link
    - wrist_1_link
    - wrist_2_link
    - wrist_3_link
    - table
    - box
    - post
fixed_frame_transforms: [{transform: {rotation: {x: 0, y: 0, z: 0, w: 1}, translation: {x: 0, y: 0, z: 0}}, child_frame_id: world, header: {frame_id: world}}]
robot_model_name: ur5e
robot_state: {is_diff: false, multi_dof_joint_state: {joint_names: [], transforms: []}, joint_state: {position: [0, -1.57, 1.57, 0, 0, 0], name: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint]}}
name: mbm_fixture
