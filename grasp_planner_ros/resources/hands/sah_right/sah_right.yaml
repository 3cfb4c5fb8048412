# Schunk Anthropomorphic Hand, right (the paper's hand); figures from shared/SAH_HAND.md.
name: sah_right
urdf: sah_right.urdf
root_link: palm
angle_unit: degree
thumb: thumb
fingers:
  - {name: thumb, joints: [thumb_j1, thumb_j2, thumb_j3], abduction_joint: thumb_j1,
     tip_link: thumb_tip, tip_radius: 0.013}
  - {name: fore, joints: [fore_j1, fore_j2, fore_j3], abduction_joint: fore_j1,
     tip_link: fore_tip, tip_radius: 0.013}
  - {name: middle, joints: [middle_j1, middle_j2, middle_j3], abduction_joint: middle_j1,
     tip_link: middle_tip, tip_radius: 0.013}
  - {name: ring, joints: [ring_j1, ring_j2, ring_j3], abduction_joint: ring_j1,
     tip_link: ring_tip, tip_radius: 0.013}
# The paper holds the thumb opposition at 90 degrees while planning.
fixed_joints: {thumb_opposition: 90.0}
# Rest (used for a finger without contact) and open (pre-grasp) configurations.
rest: {thumb_j1: -0.3, thumb_j2: 22.63, thumb_j3: 17.56,
       fore_j1: 11.20, fore_j2: 26.92, fore_j3: 33.49,
       middle_j1: -7.27, middle_j2: 41.39, middle_j3: 33.93,
       ring_j1: -3.14, ring_j2: 38.17, ring_j3: 49.86}
open: {thumb_j1: 0, thumb_j2: 0, thumb_j3: 10, fore_j1: 0, fore_j2: 0, fore_j3: 10,
       middle_j1: 0, middle_j2: 0, middle_j3: 10, ring_j1: 0, ring_j2: 0, ring_j3: 10}
# Plan within the inner 80 % of each finger joint's range (the paper's reduction): a
# joint at a limit can neither open for the pre-grasp nor press for the squeeze.
joint_margin: 0.1
