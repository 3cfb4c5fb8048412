#!/usr/bin/env python3
"""Write the URDFs of the two shipped hands and of the test arm.

The SAH right hand follows ``shared/SAH_HAND.md`` (LAAS Move3D figures); the
three-finger hand is the project's own second structure (three fingers of three
independent joints, two phalanges, no coupling) that proves the planner is hand-agnostic.
Collision geometry is primitive: a box palm, cylinder phalanges and a sphere
fingertip whose centre is the origin of the ``*_tip`` link.

Run from the repository root: ``python tools/generate_hand_urdfs.py``.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

HANDS = Path(__file__).resolve().parents[1] / 'grasp_planner_ros' / 'resources' / 'hands'


def rot(axis: str, deg: float) -> np.ndarray:
    """Rotation matrix of ``deg`` degrees about a principal axis ('x', '-y', ...)."""
    sign = -1.0 if axis.startswith('-') else 1.0
    return Rotation.from_euler(axis[-1], sign * deg, degrees=True).as_matrix()


def tf(r: np.ndarray | None = None, t=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Homogeneous 4x4 transform from a rotation matrix and a translation (m)."""
    m = np.eye(4)
    if r is not None:
        m[:3, :3] = r
    m[:3, 3] = t
    return m


def origin(m: np.ndarray) -> str:
    """URDF <origin> element of a 4x4 transform."""
    x, y, z = (float(v) for v in m[:3, 3])
    rr, pp, yy = Rotation.from_matrix(m[:3, :3]).as_euler('xyz')
    return f'<origin xyz="{x:.6f} {y:.6f} {z:.6f}" rpy="{rr:.6f} {pp:.6f} {yy:.6f}"/>'


def cylinder_along_y(length: float, radius: float) -> str:
    """Collision cylinder from the link origin along +y (URDF cylinders lie on z)."""
    return (f'<collision>{origin(tf(rot("x", -90.0), (0.0, length / 2, 0.0)))}'
            f'<geometry><cylinder radius="{radius}" length="{length}"/></geometry></collision>')


def revolute(name, parent, child, m, axis, lo, hi, mimic=None) -> str:
    """URDF revolute joint; limits in degrees, converted to radians."""
    mim = f'<mimic joint="{mimic}" multiplier="1" offset="0"/>' if mimic else ''
    return (f'<joint name="{name}" type="revolute"><parent link="{parent}"/>'
            f'<child link="{child}"/>{origin(m)}<axis xyz="{axis}"/>'
            f'<limit lower="{math.radians(lo):.9f}" upper="{math.radians(hi):.9f}" '
            f'effort="5" velocity="1"/>{mim}</joint>')


def fixed(name, parent, child, m) -> str:
    """URDF fixed joint."""
    return (f'<joint name="{name}" type="fixed"><parent link="{parent}"/>'
            f'<child link="{child}"/>{origin(m)}</joint>')


def link(name: str, body: str = '') -> str:
    """URDF link with optional collision/visual body (visual mirrors collision)."""
    visual = body.replace('<collision>', '<visual>').replace('</collision>', '</visual>')
    return f'<link name="{name}">{visual}{body}</link>'


def finger(prefix, parent, base, lengths, radius, tip_radius, ranges, coupled) -> list[str]:
    """One finger chain: abduction about +z, one flexion per phalanx about -x, tip link.

    In the finger base frame the finger points along +y and closes towards -z.
    ``lengths`` are the phalanx lengths (the last one: joint to fingertip centre);
    ``ranges`` the joint ranges in degrees; with ``coupled`` the last flexion joint
    mimics the one before it (and takes its range).
    """
    names = (['knuckle', 'proximal', 'middle', 'distal'] if len(lengths) == 3
             else ['knuckle', 'proximal', 'distal'])
    parts = [link(f'{prefix}_knuckle'),
             revolute(f'{prefix}_j1', parent, f'{prefix}_knuckle', base, '0 0 1', *ranges[0])]
    for i, length in enumerate(lengths):
        mimic = f'{prefix}_j{i + 1}' if (coupled and i == len(lengths) - 1) else None
        lim = ranges[i] if mimic else ranges[i + 1]
        offset = tf() if i == 0 else tf(t=(0.0, lengths[i - 1], 0.0))
        parts.append(link(f'{prefix}_{names[i + 1]}', cylinder_along_y(length, radius)))
        parts.append(revolute(f'{prefix}_j{i + 2}', f'{prefix}_{names[i]}',
                              f'{prefix}_{names[i + 1]}', offset, '-1 0 0', *lim, mimic=mimic))
    tip = (f'<collision><origin xyz="0 0 0"/><geometry><sphere radius="{tip_radius}"/>'
           f'</geometry></collision>')
    parts.append(link(f'{prefix}_tip', tip))
    parts.append(fixed(f'{prefix}_tip_joint', f'{prefix}_{names[-1]}', f'{prefix}_tip',
                       tf(t=(0.0, lengths[-1], 0.0))))
    return parts


def _robot(name: str, parts: list[str]) -> str:
    body = '\n  '.join(parts)
    return f'<?xml version="1.0"?>\n<robot name="{name}">\n  {body}\n</robot>\n'


def box(size, m) -> str:
    """Collision box of size (m) at transform m."""
    return (f'<collision>{origin(m)}<geometry><box size="{size[0]} {size[1]} {size[2]}"/>'
            f'</geometry></collision>')


def sah_right() -> str:
    """Build the Schunk Anthropomorphic Hand (right) URDF per shared/SAH_HAND.md."""
    lengths = (0.067816, 0.029980, 0.029)
    ranges = [(-15, 15), (-4, 75), (4, 75)]
    swap = tf(Rotation.from_rotvec(math.radians(120) * np.array([1, -1, -1]) / math.sqrt(3))
              .as_matrix())
    palm_box = box((0.11, 0.140, 0.034), swap @ tf(t=(0.0, 0.072, 0.012)))
    parts = [link('palm', palm_box)]
    bases = {
        'fore': swap @ tf(t=(-0.04025, 0.15584, 0.003)) @ tf(rot('z', 2.2)),
        'middle': swap @ tf(t=(0.0, 0.16056, 0.003)),
        'ring': swap @ tf(t=(0.04025, 0.15584, 0.003)) @ tf(rot('z', -1.76)),
    }
    # Thumb: the opposition joint acts about -y after the first translation.
    opp = swap @ tf(t=(-0.0271, 0.0, 0.003))
    thumb_base = (tf(t=(-0.1126 + 0.0271, 0.10282, 0.0)) @ tf(rot('z', 35.2))
                  @ tf(rot('x', -0.7)) @ tf(rot('y', 270)))
    strut = np.array([-0.1126 + 0.0271, 0.10282, 0.0])
    strut_len = float(np.linalg.norm(strut))
    # Cylinder from the opposition joint to the thumb finger base (z axis -> strut).
    align = Rotation.align_vectors([strut / strut_len], [[0.0, 0.0, 1.0]])[0].as_matrix()
    strut_geo = (f'<collision>{origin(tf(align, strut / 2))}<geometry><cylinder radius="0.011" '
                 f'length="{strut_len:.6f}"/></geometry></collision>')
    parts.append(link('thumb_base', strut_geo))
    parts.append(revolute('thumb_opposition', 'palm', 'thumb_base', opp, '0 -1 0', 0, 90))
    parts += finger('thumb', 'thumb_base', thumb_base, lengths, 0.010, 0.013, ranges, True)
    for name, base in bases.items():
        parts += finger(name, 'palm', base, lengths, 0.010, 0.013, ranges, True)
    return _robot('sah_right', parts)


def tri_finger() -> str:
    """Three fingers of three independent joints (two phalanges) around a box palm."""
    lengths = (0.060, 0.045)
    ranges = [(-20, 20), (-10, 90), (0, 100)]
    parts = [link('palm', box((0.09, 0.09, 0.03), tf()))]
    # Finger base frames: +y of the finger along palm +z, closing towards the palm centre.
    r_a = np.column_stack([[-1.0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]])
    r_t = np.column_stack([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]])
    bases = {
        'thumb': tf(r_t, (0.0, -0.035, 0.02)),
        'finger_a': tf(r_a, (0.025, 0.035, 0.02)),
        'finger_b': tf(r_a, (-0.025, 0.035, 0.02)),
    }
    for name, base in bases.items():
        parts += finger(name, 'palm', base, lengths, 0.008, 0.010, ranges, False)
    return _robot('tri_finger', parts)


def arm6() -> str:
    """Build a 6-DOF arm (UR-like proportions) whose ``hand_mount`` link carries a hand.

    Joints: pan (z), shoulder (y), elbow (y), wrist 1 (y), wrist 2 (z), wrist 3 (y);
    upper arm 0.42 m, forearm 0.39 m; limits +-180 degrees (elbow +-160).
    """
    spec = [  # (joint, axis, offset from the previous joint (m), limit (deg), link length)
        ('arm_pan', '0 0 1', (0, 0, 0.10), 180, 0.10),
        ('arm_shoulder', '0 1 0', (0, 0, 0.10), 180, 0.42),
        ('arm_elbow', '0 1 0', (0, 0, 0.42), 160, 0.39),
        ('arm_wrist1', '0 1 0', (0, 0, 0.39), 180, 0.10),
        ('arm_wrist2', '0 0 1', (0, 0, 0.10), 180, 0.09),
        ('arm_wrist3', '0 1 0', (0, 0, 0.09), 180, 0.06),
    ]
    parts = [link('arm_base', f'<collision>{origin(tf(t=(0, 0, 0.05)))}<geometry>'
                  '<cylinder radius="0.07" length="0.10"/></geometry></collision>')]
    parent = 'arm_base'
    for name, axis, offset, limit, length in spec:
        child = name.replace('arm_', 'arm_link_')
        body = (f'<collision>{origin(tf(t=(0, 0, length / 2)))}<geometry><cylinder '
                f'radius="0.045" length="{length}"/></geometry></collision>')
        parts.append(link(child, body))
        parts.append(revolute(name, parent, child, tf(t=offset), axis, -limit, limit))
        parent = child
    parts.append(link('hand_mount'))
    parts.append(fixed('arm_flange', parent, 'hand_mount', tf(t=(0, 0, 0.06))))
    return _robot('arm6', parts)


def main() -> None:
    """Write the URDFs next to their descriptions."""
    (HANDS / 'sah_right' / 'sah_right.urdf').write_text(sah_right())
    (HANDS / 'tri_finger' / 'tri_finger.urdf').write_text(tri_finger())
    (HANDS.parent / 'arms' / 'arm6' / 'arm6.urdf').write_text(arm6())


if __name__ == '__main__':
    main()
