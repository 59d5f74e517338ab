# Broken: an object in a camera frame (there is no TF tree to resolve it).
name: broken_frame
world:
  collision_objects:
    - id: shelf
      header: {frame_id: camera_link}
      primitives:
        - type: box
          dimensions: [0.3, 0.6, 0.02]
      primitive_poses:
        - position: {x: 0.8, y: 0.0, z: 0.4}
