"""Online selection (paper 3.7): the best listed grasps valid in a scene, with an arm or not.

``environment`` (obstacles and the support plane), ``scene_cloud`` (a depth camera's
points as obstacles), ``arm`` (an arm's reach and IK), ``answers`` (the selected grasps
as a script executes them), ``selector`` (GraspSelector: the listed grasps in list
order, the first valid ones).
May import ``base``, ``lists``, ``hand``, ``objects`` and ``search`` (its collision test).
"""
