# One grasp of a sorted grasp list. The posture and approach fields are shaped like
# moveit_msgs/Grasp's, so a MoveIt pick pipeline can take them over field by field.
string id                         # stable id: "<object_id>/<cache key prefix>/<rank>"
uint32 rank                       # 0 = best
geometry_msgs/PoseStamped palm_pose     # hand root link pose; header.frame_id = object frame
sensor_msgs/JointState joint_state      # every non-fixed hand joint (rad), mimic joints included
Contact[] contacts
float64 quality                   # ranking quality (robust: curvature weighted by peak_force)
float64 peak_force                # N of peak contact force per N of load (0: not computed)
trajectory_msgs/JointTrajectory pre_grasp_posture  # one point: the fingers opened
trajectory_msgs/JointTrajectory grasp_posture      # contact posture (0.5 s), squeeze targets (1 s)
GripperTranslation pre_grasp_approach              # the palm's straight approach to palm_pose
PhysicsResult physics
