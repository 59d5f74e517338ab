# A PlanningScene with what MoveIt writes beside the objects: fixed frames (listed child before
# parent), a moved virtual joint, link padding, a floor and a wall as planes, a mesh by file
# (block.obj beside this file, scaled) and two keys no message has (foo, bar). Expected values
# are spelled out in tests/generator/moveit_yaml_test.cpp.
name: frames_fixture
foo: 1
robot_model_name: ur5e
is_diff: false
fixed_frame_transforms:
  - header: {frame_id: table_frame}
    child_frame_id: shelf_frame
    transform:
      translation: {x: 0.0, y: 0.0, z: 0.5}
      rotation: {x: 0.0, y: 0.0, z: 0.0, w: 1.0}
  - header: {frame_id: world}
    child_frame_id: table_frame
    transform:  # 90 degrees about z
      translation: {x: 0.6, y: 0.0, z: 0.0}
      rotation: {x: 0.0, y: 0.0, z: 0.7071067811865476, w: 0.7071067811865476}
  - header: {frame_id: world}
    child_frame_id: world
    transform:
      translation: {x: 0.0, y: 0.0, z: 0.0}
      rotation: {x: 0.0, y: 0.0, z: 0.0, w: 1.0}
robot_state:
  joint_state:
    name: [shoulder_pan_joint]
    position: [0.0]
  multi_dof_joint_state:
    joint_names: [virtual_joint]
    transforms:
      - translation: {x: 0.1, y: 0.0, z: 0.0}
        rotation: {x: 0.0, y: 0.0, z: 0.0, w: 1.0}
link_padding:
  - {link_name: base_link, padding: 0.0}
  - {link_name: wrist_3_link, padding: 0.02}
link_scale:
  - {link_name: base_link, scale: 1.0}
world:
  collision_objects:
    - id: board
      bar: 2
      header: {frame_id: shelf_frame}
      type: {key: "", db: ""}
      pose:
        position: {x: 0.1, y: 0.0, z: 0.0}
        orientation: {x: 0.0, y: 0.0, z: 0.0, w: 1.0}
      primitives:
        - {type: box, dimensions: [0.3, 0.6, 0.02]}
      primitive_poses:
        - position: {x: 0.0, y: 0.0, z: 0.0}
      subframe_names: [edge]
      subframe_poses:
        - position: {x: 0.15, y: 0.0, z: 0.0}
    - id: floor
      header: {frame_id: world}
      planes:
        - coef: [0.0, 0.0, 1.0, 0.0]
      plane_poses:
        - position: {x: 0.0, y: 0.0, z: 0.0}
    - id: wall
      planes:
        - coef: [2.0, 0.0, 0.0, -2.0]  # x = 1, normal +x
      plane_poses:
        - position: {x: 0.0, y: 0.0, z: 0.5}
    - id: block
      header: {frame_id: base_link}
      meshes:
        - resource: block.obj
          dimensions: [2.0, 1.0, 0.5]
      mesh_poses:
        - position: {x: 0.3, y: -0.4, z: 0.1}
          orientation: {x: 0.0, y: 0.0, z: 0.0, w: 1.0}
