# PSYONIC Ability hand, left, as published: the URDF (the Alex humanoid with Ability
# hands) and its meshes come from the example-robot-data package on PyPI (a dependency;
# nothing is copied here). The tree is cut at the hand's base link. Collision geometry:
# meshes (the visual ones). Each finger has one actuated joint (q1) driving its distal
# joint (q2) by a mimic coupling; the thumb has two joints (rotation, flexion). Fingers
# with fewer than three joints touch where their sweep meets the surface (contacts.py).
name: ability_left
urdf: package://example-robot-data/robots/alex_description/urdf/alex_psyonic_hands.urdf
root_link: LeftPsyonicAbilityBaseLink
thumb: thumb
fingers:
  - {name: thumb, joints: [Left_thumb_q1, Left_thumb_q2], abduction_joint: Left_thumb_q1,
     tip_link: Left_thumb_anchor}
  - {name: index, joints: [Left_index_q1], tip_link: Left_index_anchor}
  - {name: middle, joints: [Left_middle_q1], tip_link: Left_middle_anchor}
  - {name: ring, joints: [Left_ring_q1], tip_link: Left_ring_anchor}
  - {name: pinky, joints: [Left_pinky_q1], tip_link: Left_pinky_anchor}
# The published file's mimic elements name their leaders without the side prefix
# ('index_q1', not 'Left_index_q1'), joints that do not exist: the couplings as meant.
mimic:
  Left_index_q2: {joint: Left_index_q1, multiplier: 1.05851325, offset: 0.72349796}
  Left_middle_q2: {joint: Left_middle_q1, multiplier: 1.05851325, offset: 0.72349796}
  Left_ring_q2: {joint: Left_ring_q1, multiplier: 1.05851325, offset: 0.72349796}
  Left_pinky_q2: {joint: Left_pinky_q1, multiplier: 1.05851325, offset: 0.72349796}
# Rest (a finger without contact) and open (pre-grasp) postures, radians.
rest: {Left_thumb_q1: -1.0, Left_thumb_q2: 0.3, Left_index_q1: 0.3, Left_middle_q1: 0.3,
       Left_ring_q1: 0.3, Left_pinky_q1: 0.3}
open: {Left_thumb_q1: -1.0, Left_thumb_q2: 0.0, Left_index_q1: 0.0, Left_middle_q1: 0.0,
       Left_ring_q1: 0.0, Left_pinky_q1: 0.0}
