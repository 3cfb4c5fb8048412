"""Picks executed in physics: what the selection answers, approached, closed and lifted.

``scene`` (the validation's MuJoCo hand and object on a table, with the obstacles and
gravity), ``execution`` (one grasp: approach, close, lift, hold; which phase failed),
``trials`` (seeded placements that settle on the table, the selection on each, up to
three grasps tried), ``strip`` (a PNG strip of the phases), ``camera`` (a simulated depth
camera), ``support_picks`` (picks
tried per resting pose while planning), ``clutter`` (scenes among neighbours). May import
``base``, ``lists``, ``hand``, ``objects``, ``quality``, ``physics``, ``search``,
``selection`` and ``pictures``.
"""
