"""The contact search per grasp frame (paper 3.5, Algorithm 2) over the hand's models.

``pools`` and ``candidates`` (each finger's candidate contacts per frame: the tree query,
the workspace model, the pre-screen, the order), ``link_contacts`` (fingers that close
until a phalanx touches: one-motor fingers, power grasps), ``contacts`` (Algorithm 2:
IK, cap, collision and filters, finger by finger). May import ``models``.
"""
