# The grasps of a sorted list as flat arrays (one array per field, best grasp first).
# Same content as Grasp[]; rclpy reads a primitive array in one copy while every nested
# message costs a Python object, so a Python client that needs hundreds of grasps reads
# this form about 1000x faster (README, "Service latency"). Grasp i's data:
#   palm_poses[7i : 7i+7], joint_positions[J*i : J*i+J] with J = len(joint_names),
#   contacts contact_starts[i] .. contact_starts[i+1]-1 (contact_starts has N+1 entries).
std_msgs/Header header            # frame_id: the object frame every pose and vector is in
string id_prefix                  # grasp i's id is id_prefix + str(ranks[i])
uint32[] ranks                    # 0 = best
float64[] qualities               # ranking quality (as Grasp.quality)
float64[] palm_poses              # 7 per grasp: x y z (m), qx qy qz qw; hand root link pose
string[] joint_names              # every non-fixed hand joint, mimic joints included, once
float64[] joint_positions         # len(joint_names) per grasp (rad), in joint_names order
string[] finger_names             # the hand's fingers, once
uint32[] contact_starts           # N + 1 offsets into the contact arrays below
uint8[] contact_fingers           # per contact: index into finger_names
float64[] contact_positions       # 3 per contact: point on the object surface (m)
float64[] contact_normals         # 3 per contact: outward unit surface normal
float64[] curvature_scores        # per contact: 1 - normalised mean curvature, in [0, 1]
string[] link_names               # the links that touch in these grasps, once
uint16[] contact_links            # per contact: index into link_names (Contact.link)
float64[] peak_forces             # per grasp: N per N of load (0: not computed)
float64[] pre_grasp_positions     # len(joint_names) per grasp (empty: the list has none)
float64[] squeeze_positions       # len(joint_names) per grasp (empty: the list has none)
float64[] approach_directions     # 3 per grasp: unit vector in the header frame (or empty)
float64[] approach_distances      # 2 per grasp: desired, min (m) (or empty)
int8[] physics_success            # per grasp: -1 not validated, 0 failed, 1 held
uint8[] physics_directions_held   # per grasp: 0..6 (PhysicsResult's fields, per grasp)
float64[] physics_max_shift       # per grasp: m
float64[] physics_max_turn_deg    # per grasp: degrees
float64[] physics_penetration     # per grasp: m
uint8[] physics_tips_touching     # per grasp
