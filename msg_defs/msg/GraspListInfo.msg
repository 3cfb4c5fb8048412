# Which list the latched grasp topics hold now (~/grasp_list_info, transient-local, depth 1).
# Published with every list, after the other topic messages of that list; all of them
# carry this header's stamp, so a subscriber pairs pose i of a PoseArray with the i-th
# JointState of the same stamp on each JointState topic.
std_msgs/Header header            # stamp shared by the list's topic messages; frame_id: the
                                  # frame of their poses (object frame, or a select's frame)
string object_id                  # catalogued object (cut to 256 characters)
string request                    # what published it: get_grasps, compute_grasps or select_grasps
string cache_key                  # grasp list cache key (sha256 hex)
uint32 count                      # grasps on the topics: poses in the PoseArray, JointStates
uint32 total_count                # grasps in the full list (select: grasps found valid)
string[] joint_names              # hand joints in every JointState, in this order
bool has_postures                 # the pre-grasp and squeeze topics hold real postures and
                                  # approaches (false: a version 1 list; they repeat the grasp)
