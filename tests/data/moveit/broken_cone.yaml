# Broken: a cone (SolidPrimitive 4), which fmp has no shape for.
name: broken_cone
world:
  collision_objects:
    - id: funnel
      header: {frame_id: world}
      primitives:
        - type: 4
          dimensions: [0.2, 0.05]
      primitive_poses:
        - position: {x: 0.5, y: 0.0, z: 0.1}
