# Default configuration of grasp_planner_node (make run). Paths: absolute, relative to the
# working directory, or the name of a shipped object (grasp_planner_ros/resources/objects).
grasp_planner:
  ros__parameters:
    hand_description: sah_right
    object_ids: [mug, box, can]
    objects:
      mug: {mesh: mug.obj, scale: 1.0, frame_id: mug}
      box: {mesh: box.stl, scale: 1.0, frame_id: box}
      can: {mesh: can.stl, scale: 1.0, frame_id: can}
    positions: 60
    orientations: 60
    friction: 0.5
    workers: 1
    cache_dir: ~/.cache/grasp_planner_ros
    precompute_at_start: true
    max_compute_seconds: 30.0
    record_path: ''
    marker_count: 5
