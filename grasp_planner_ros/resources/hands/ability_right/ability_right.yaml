# PSYONIC Ability hand, right, as published: the URDF (the Alex humanoid with Ability
# hands) and its meshes come from the example-robot-data package on PyPI (a dependency;
# nothing is copied here). The tree is cut at the hand's base link. Collision geometry:
# meshes (the visual ones). Each finger has one actuated joint (q1) driving its distal
# joint (q2) by a mimic coupling; the thumb has two joints (rotation, flexion). Fingers
# with fewer than three joints touch where their sweep meets the surface (contacts.py).
name: ability_right
urdf: package://example-robot-data/robots/alex_description/urdf/alex_psyonic_hands.urdf
root_link: RightPsyonicAbilityBaseLink
thumb: thumb
fingers:
  - {name: thumb, joints: [Right_thumb_q1, Right_thumb_q2], abduction_joint: Right_thumb_q1,
     tip_link: Right_thumb_anchor}
  - {name: index, joints: [Right_index_q1], tip_link: Right_index_anchor}
  - {name: middle, joints: [Right_middle_q1], tip_link: Right_middle_anchor}
  - {name: ring, joints: [Right_ring_q1], tip_link: Right_ring_anchor}
  - {name: pinky, joints: [Right_pinky_q1], tip_link: Right_pinky_anchor}
# The published file's mimic elements name their leaders without the side prefix
# ('index_q1', not 'Right_index_q1'), joints that do not exist: the couplings as meant.
mimic:
  Right_index_q2: {joint: Right_index_q1, multiplier: 1.05851325, offset: 0.72349796}
  Right_middle_q2: {joint: Right_middle_q1, multiplier: 1.05851325, offset: 0.72349796}
  Right_ring_q2: {joint: Right_ring_q1, multiplier: 1.05851325, offset: 0.72349796}
  Right_pinky_q2: {joint: Right_pinky_q1, multiplier: 1.05851325, offset: 0.72349796}
# Rest (a finger without contact) and open (pre-grasp) postures, radians.
rest: {Right_thumb_q1: -1.0, Right_thumb_q2: 0.3, Right_index_q1: 0.3, Right_middle_q1: 0.3,
       Right_ring_q1: 0.3, Right_pinky_q1: 0.3}
open: {Right_thumb_q1: -1.0, Right_thumb_q2: 0.0, Right_index_q1: 0.0, Right_middle_q1: 0.0,
       Right_ring_q1: 0.0, Right_pinky_q1: 0.0}
