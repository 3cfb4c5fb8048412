"""What the planner understood of a hand: the text of ``grasp-planner hand``.

Fingers (thumb first) with their joints, limits and closing signs, the couplings
(mimic joints resolved to the joint that drives them), the joints held fixed, and
each fingertip model: centre (m, tip link frame), radius, where it came from, the
link whose geometry it stands for and the cap in which it agrees with that geometry;
for a finger with fewer than three actuated joints, that its contacts are touches.
"""
from __future__ import annotations

import math

from .model import HandModel


def _closing(sign: float) -> str:
    return {1.0: 'closes +', -1.0: 'closes -'}.get(float(sign), 'abduction')


def describe(hand: HandModel) -> str:
    """Return a multi-line report of ``hand`` (module doc)."""
    unit = {'revolute': 'rad', 'prismatic': 'm'}
    args = f'  args: {hand.desc.urdf_args}' if hand.desc.urdf_args else ''
    lines = [f'hand {hand.name}: {len(hand.fingers)} fingers, {len(hand.joint_names)} movable '
             f'joints ({len(hand.mimic)} mimic), root link {hand.desc.root_link}',
             f'  urdf: {hand.urdf_path}{args}']
    for f in hand.fingers:
        tip = f.tip
        assert tip is not None
        role = ' (thumb)' if f is hand.fingers[0] else ''
        lines.append(f'finger {f.name}{role}: tip link {f.tip_link}')
        for i, joint in enumerate(f.joints):
            kind = hand.urdf.joint_type[joint]
            lines.append(f'  joint {joint:<24} {kind:<9} [{f.lower[i]:+.3f}, {f.upper[i]:+.3f}] '
                         f'{unit.get(kind, "")}  {_closing(f.closing[i])}')
        c = tip.centre
        cap = 'everywhere' if tip.cap_deg >= 180 else f'within {tip.cap_deg:.1f} deg of ' \
            f'({tip.axis[0]:+.2f}, {tip.axis[1]:+.2f}, {tip.axis[2]:+.2f})'
        lines.append(f'  tip model: sphere r = {tip.radius * 1000:.2f} mm at '
                     f'({c[0]:+.4f}, {c[1]:+.4f}, {c[2]:+.4f}) m in {f.tip_link}, from '
                     f'{tip.source} of {f.pad_link}; agrees {cap}'
                     + (f' (max gap {tip.max_error * 1000:.2f} mm)' if tip.max_error else ''))
        if f.low_dof:
            lines.append(f'  contacts: closing sweep ({len(f.cols)} actuated joint'
                         f'{"s" if len(f.cols) > 1 else ""}: the finger closes from its open '
                         'posture until a phalanx meets the object, the contact on that '
                         'link; --contacts tips places the tip by IK instead)')
    for name, mim in sorted(hand.mimic.items()):
        lines.append(f'coupling: {name} = {mim.multiplier:g} * {mim.joint} {mim.offset:+g}')
    for name, value in sorted(hand.fixed_joints.items()):
        revolute = hand.urdf.joint_type[name] == 'revolute'
        deg = f' ({math.degrees(value):.1f} deg)' if revolute else ''
        lines.append(f'held fixed: {name} = {value:.4g}{deg}')
    return '\n'.join(lines)
