# Broken: a mesh in a package no search path holds.
name: broken_resource
world:
  collision_objects:
    - id: bracket
      meshes:
        - resource: package://no_such_package/meshes/bracket.stl
          dimensions: [0.001, 0.001, 0.001]
      mesh_poses:
        - position: [0.5, 0.0, 0.2]
          orientation: [0, 0, 0, 1]
