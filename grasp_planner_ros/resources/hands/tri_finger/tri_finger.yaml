# A three-finger hand with three independent joints per finger (abduction and two
# flexions, no coupling, no opposition joint): the second structure, which shows that
# nothing SAH-specific is in the planner.
name: tri_finger
urdf: tri_finger.urdf
root_link: palm
angle_unit: degree
thumb: thumb
fingers:
  - {name: thumb, joints: [thumb_j1, thumb_j2, thumb_j3], abduction_joint: thumb_j1,
     tip_link: thumb_tip, tip_radius: 0.010}
  - {name: finger_a, joints: [finger_a_j1, finger_a_j2, finger_a_j3],
     abduction_joint: finger_a_j1, tip_link: finger_a_tip, tip_radius: 0.010}
  - {name: finger_b, joints: [finger_b_j1, finger_b_j2, finger_b_j3],
     abduction_joint: finger_b_j1, tip_link: finger_b_tip, tip_radius: 0.010}
rest: {thumb_j2: 0, thumb_j3: 15, finger_a_j2: 0, finger_a_j3: 15,
       finger_b_j2: 0, finger_b_j3: 15}
open: {thumb_j2: -5, thumb_j3: 5, finger_a_j2: -5, finger_a_j3: 5,
       finger_b_j2: -5, finger_b_j3: 5}
