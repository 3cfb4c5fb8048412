# A straight palm motion, shaped like moveit_msgs/GripperTranslation.
geometry_msgs/Vector3Stamped direction  # unit vector; header.frame_id: the frame it is in
float32 desired_distance                # m: how far the palm moves along direction
float32 min_distance                    # m: the least that still counts
