"""Physics validation of grasps in MuJoCo (shared/SIM_PROTOCOL.md: DexGraspBench's protocol).

``mjcf`` (hand and object as an MJCF scene), ``convex`` (the object's convex parts,
CoACD, cached), ``protocol`` (one grasp under six loads), ``validation`` (the best grasps
of a list, written into it). May import ``base``, ``lists``, ``hand`` and ``objects``.
"""
