# Broken: a primitive type SolidPrimitive does not have.
name: broken_type
world:
  collision_objects:
    - id: block
      header: {frame_id: world}
      primitives:
        - type: pyramid
          dimensions: [0.1, 0.1, 0.1]
      primitive_poses:
        - position: {x: 0.5, y: 0.0, z: 0.1}
