# The project's 6-DOF test arm; the hand root link is attached to hand_mount.
urdf: arm6.urdf
tip_link: hand_mount
# Pose (m, rad: x y z roll pitch yaw) of the hand root link in the tip_link frame.
mount: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
ik_seeds: 8
