# Wonik Allegro hand, right, as published: the URDF and meshes come from the
# example-robot-data package on PyPI (a dependency; nothing is copied here). Collision
# geometry: boxes, and a 12 mm sphere at each tip link origin (the tip model).
name: allegro_right
urdf: package://example-robot-data/robots/allegro_hand_description/urdf/allegro_right_hand.urdf
root_link: palm_link
thumb: thumb
fingers:
  - {name: thumb, joints: [joint_12.0, joint_13.0, joint_14.0, joint_15.0],
     abduction_joint: joint_12.0, tip_link: link_15.0_tip}
  - {name: index, joints: [joint_0.0, joint_1.0, joint_2.0, joint_3.0],
     abduction_joint: joint_0.0, tip_link: link_3.0_tip}
  - {name: middle, joints: [joint_4.0, joint_5.0, joint_6.0, joint_7.0],
     abduction_joint: joint_4.0, tip_link: link_7.0_tip}
  - {name: ring, joints: [joint_8.0, joint_9.0, joint_10.0, joint_11.0],
     abduction_joint: joint_8.0, tip_link: link_11.0_tip}
# Rest (a finger without contact) and open (pre-grasp) postures, radians.
rest: {joint_12.0: 1.1, joint_13.0: 0.4, joint_14.0: 0.3, joint_15.0: 0.3,
       joint_0.0: 0.0, joint_1.0: 0.3, joint_2.0: 0.3, joint_3.0: 0.3,
       joint_4.0: 0.0, joint_5.0: 0.3, joint_6.0: 0.3, joint_7.0: 0.3,
       joint_8.0: 0.0, joint_9.0: 0.3, joint_10.0: 0.3, joint_11.0: 0.3}
open: {joint_12.0: 0.8, joint_13.0: 0.2, joint_14.0: 0.0, joint_15.0: 0.0,
       joint_0.0: 0.0, joint_1.0: 0.0, joint_2.0: 0.0, joint_3.0: 0.0,
       joint_4.0: 0.0, joint_5.0: 0.0, joint_6.0: 0.0, joint_7.0: 0.0,
       joint_8.0: 0.0, joint_9.0: 0.0, joint_10.0: 0.0, joint_11.0: 0.0}
# Plan within the inner 80 % of each finger joint's range (the paper's reduction): a
# joint at a limit can neither open for the pre-grasp nor press for the squeeze.
joint_margin: 0.1
