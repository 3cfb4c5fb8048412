# One grasp of a sorted grasp list.
string id                         # stable id: "<object_id>/<cache key prefix>/<rank>"
uint32 rank                       # 0 = best
geometry_msgs/PoseStamped palm_pose     # hand root link pose; header.frame_id = object frame
sensor_msgs/JointState joint_state      # every non-fixed hand joint (rad), mimic joints included
Contact[] contacts
float64 quality                   # worst curvature score among the best three contacts
