# Default configuration of grasp_planner_node (make run). Paths: absolute, relative to the
# working directory, or the name of a shipped object (grasp_planner_ros/resources/objects).
/**:
  ros__parameters:
    hand_description: sah_right
    object_ids: [mug, box, can]
    objects:
      mug: {mesh: mug.obj, scale: 1.0, frame_id: mug}
      box: {mesh: box.stl, scale: 1.0, frame_id: box}
      can: {mesh: can.stl, scale: 1.0, frame_id: can}
    positions: 60                      # grasp frames: positions x orientations (picks: 120)
    orientations: 60                   # (picks: 120)
    friction: 0.5
    contact_model: reach               # or spheres: the paper's workspace model only
    contacts: auto                     # or tips (the paper) or links (every finger closes)
    ranking: robust                    # or paper: the paper's curvature ranking alone
    physics_top: 0                     # best grasps per list to replay in MuJoCo (0: none)
    supports: 0                        # resting poses on a table planned for too (picks: 8)
    squeeze_force: 5.0                 # N per contact of the squeeze posture (picks: 7.5)
    cloud_squeeze_force: 5.0           # the same for lists of an object_cloud (keep 5)
    cloud_first_positions: 0           # a first, coarser list of an object_cloud, served
    cloud_first_orientations: 0        #   while its full list computes (0: none)
    pick_checks: 0                     # picks per resting pose tried in MuJoCo (picks: 2)
    table_press: 0.0                   # m a fingertip may press below the table (picks: 0.01)
    select_pick_checks: 0              # valid grasps a select_grasps tries in MuJoCo
                                       # (among neighbours: 20, max_select_seconds 3)
    workers: 1
    cache_dir: ~/.cache/grasp_planner_ros
    precompute_at_start: true
    max_compute_seconds: 30.0
    record_path: ''
    marker_count: 5
    topic_grasp_count: 100             # grasps on ~/grasp_poses and ~/grasp_joint_states
    # Resource limits: a request over one gets a failed response that names the limit.
    max_frames: 200000                 # positions x orientations of one computation
    max_grasps_per_response: 10000     # max_count of a get_grasps / select_grasps request
    max_concurrent_computations: 1     # computations running at once
    max_action_seconds: 1800.0         # budget of one compute_grasps goal; 0: none
    max_mesh_faces: 2000000            # triangles of a catalogued mesh
    max_mesh_bytes: 536870912          # size of a catalogued mesh file (512 MiB)
    max_select_seconds: 0.5            # budget of a select_grasps request (no arm)
    max_select_arm_seconds: 3.0        # budget of a select_grasps request with the arm
    max_arm_selections: 1              # arm selections at once; more are refused
    max_request_triangles: 100000      # triangles of the meshes of one select request
    max_request_vertices: 100000       # vertices of the meshes of one select request
    max_obstacles: 256                 # primitives + meshes of one select request
    max_distance: 100.0                # largest coordinate (m) of a request's positions
