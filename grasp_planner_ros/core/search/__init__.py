"""The offline search (paper 3.4-3.5, Algorithms 1 and 2) and the planner that runs it.

``so3_grid`` and ``frames`` (grasp frames: positions in the object's box times an
incremental SO(3) grid), ``workspace`` and ``workspace_cache`` (each finger's sphere set
and reach map, cached), ``candidates`` and ``pools`` (each finger's candidate contacts
per frame), ``sweeps`` and ``link_contacts`` (fingers that close until a phalanx
touches: one-motor fingers, power grasps), ``collision`` (the hand against the object,
FCL), ``contacts`` (Algorithm 2), ``results`` (what the search hands on),
``frame_workers`` (frames over forked processes), ``plan_keys`` (a list's cache key and
the search rules it names), ``planner`` (``plan``: the whole pipeline, cached). May
import ``base``, ``lists``, ``hand``, ``objects``, ``quality`` and ``physics``.
"""
