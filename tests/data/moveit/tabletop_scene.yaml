# moveit_msgs/PlanningScene for the fmp import tests: a table, a can, a ball and a mesh wedge.
# Expected obstacles (robot base frame) are spelled out in tests/generator/scene_io_test.cpp.
name: tabletop_fixture
robot_model_name: ur5e
is_diff: true
world:
  collision_objects:
    - id: table
      header:
        frame_id: base_link
      pose:
        position: {x: 0.6, y: 0.0, z: -0.05}
        orientation: {x: 0.0, y: 0.0, z: 0.0, w: 1.0}
      primitives:
        - type: box
          dimensions: [0.8, 1.2, 0.1]
      primitive_poses:
        - position: {x: 0.0, y: 0.0, z: 0.0}
          orientation: {x: 0.0, y: 0.0, z: 0.0, w: 1.0}
      operation: 0
    - id: can
      header:
        frame_id: world
      pose:  # 90 degrees about z
        position: {x: 0.5, y: 0.2, z: 0.0}
        orientation: {x: 0.0, y: 0.0, z: 0.7071067811865476, w: 0.7071067811865476}
      primitives:
        - type: 3                 # CYLINDER by its SolidPrimitive constant
          dimensions: [0.2, 0.04]  # [height, radius]
      primitive_poses:
        - position: {x: 0.1, y: 0.0, z: 0.1}
          orientation: {x: 0.0, y: 0.0, z: 0.0, w: 1.0}
      operation: add
    - id: ball
      header:
        frame_id: ""
      primitives:
        - type: sphere
          dimensions: [0.05]
      primitive_poses:
        - position: {x: 0.45, y: -0.25, z: 0.05}
    - id: wedge
      header:
        frame_id: base_link
      pose:
        position: {x: 0.7, y: -0.1, z: 0.0}
        orientation: {x: 0.0, y: 0.0, z: 0.0, w: 1.0}
      meshes:
        - vertices:
            - {x: 0.0, y: 0.0, z: 0.0}
            - {x: 0.1, y: 0.0, z: 0.0}
            - {x: 0.0, y: 0.1, z: 0.0}
            - {x: 0.0, y: 0.0, z: 0.1}
          triangles:
            - vertex_indices: [0, 2, 1]
            - vertex_indices: [0, 1, 3]
            - vertex_indices: [0, 3, 2]
            - vertex_indices: [1, 2, 3]
      mesh_poses:  # 180 degrees about x, lifted
        - position: {x: 0.0, y: 0.0, z: 0.12}
          orientation: {x: 1.0, y: 0.0, z: 0.0, w: 0.0}
      operation: 0
