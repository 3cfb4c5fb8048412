"""The offline search (paper 3.4-3.5, Algorithms 1 and 2) and the planner that runs it.

The pipeline, one subpackage a stage: ``sampling`` (grasp frames: positions in the
object's box times an incremental SO(3) grid, and frames over processes), ``models``
(each finger's sphere set, reach map and closing sweeps, cached; the collision model),
``contact_search`` (each finger's candidates and Algorithm 2 per frame). Then
``params`` (PlannerParams), ``results`` (what the search hands on), ``plan_keys`` (a
list's cache key and the search rules it names) and ``planner`` (``plan``: the whole
pipeline, cached). Imports run sampling, models -> contact_search -> planner. May
import ``base``, ``lists``, ``hand``, ``objects``, ``quality`` and ``physics``.
"""
