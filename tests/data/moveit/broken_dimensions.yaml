# Broken: a box with two dimensions (SolidPrimitive BOX needs [x, y, z]).
name: broken_dimensions
world:
  collision_objects:
    - id: table
      header: {frame_id: world}
      primitives:
        - type: box
          dimensions: [0.8, 1.2]
      primitive_poses:
        - position: {x: 0.6, y: 0.0, z: -0.05}
