# One answer of the node as its MCAP recording stores it. Bag readers (rosbags, Foxglove)
# decode types under msg/ and action/ but not service types, so the recorder copies every
# get_grasps and select_grasps response and every compute_grasps result into this message
# on the topic <node>/<interface>/answers.
std_msgs/Header header            # stamp: when answered; frame_id: frame of the grasps' poses
string interface                  # get_grasps, select_grasps or compute_grasps
string object_id                  # the request's object id (cut to 256 characters)
bool success
string message
Grasp[] grasps                    # as answered (get_grasps unpacked, select_grasps)
PackedGrasps packed_grasps        # as answered (get_grasps with packed)
uint32 total_count                # get_grasps: grasps in the list; compute_grasps: grasp_count
uint32 examined                   # select_grasps: grasps of the list examined
bool from_cache
float64 seconds                   # compute_grasps: duration
sensor_msgs/JointState[] arm_states   # select_grasps with use_arm
geometry_msgs/Pose[] base_poses       # select_grasps with use_arm
uint32 cloud_points                   # select_grasps: points (width x height) of its scene_cloud
string cloud_sha256                   # select_grasps: SHA-256 (hex) of the cloud's data bytes
sensor_msgs/PointCloud2 scene_cloud   # select_grasps: the cloud itself, with record_clouds
