"""An under-actuated hand of our own for the one-motor tests.

``write_chain_hand(folder)`` writes ``chain_hand_description`` (a plain URDF of boxes
and spheres, and its description YAML): a palm, a thumb with two motors (a rotation
about the palm normal and a flexion) and three fingers with one motor each. Every
finger, thumb included, closes through a mimic chain: the proximal joint is the motor,
the middle joint follows it and the distal joint follows the middle one (a mimic of a
mimic, the later joint first in the file, as published URDFs often have them). The
ring finger's distal phalanx is bent backwards on a fixed joint, its sphere on the back:
that fingertip cannot touch a flat face, only the finger's middle and proximal
phalanges can.

Fingers stand on the palm face (+z) and close about x; the fingers at y = -0.05 close
towards +y, the thumb at y = +0.06 towards -y (11 cm apart: the mug is 8 cm
wide). Lengths in metres, angles in radians.
"""
from __future__ import annotations

from pathlib import Path

PHALANGES = (('prox', 0.05), ('mid', 0.035), ('dist', 0.025))
TIP_RADIUS = 0.009
WIDTH = 0.018  # of the phalanx boxes


def _joint(name: str, kind: str, parent: str, child: str, xyz: str, axis: str = '1 0 0',
           limits: tuple | None = None, mimic: tuple | None = None, rpy: str = '0 0 0') -> str:
    lim = f'<limit lower="{limits[0]}" upper="{limits[1]}" effort="1" velocity="1"/>' \
        if limits else ''
    mim = f'<mimic joint="{mimic[0]}" multiplier="{mimic[1]}" offset="0"/>' if mimic else ''
    return (f'  <joint name="{name}" type="{kind}"><parent link="{parent}"/>'
            f'<child link="{child}"/><origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>'
            f'{lim}{mim}</joint>\n')


def _link(name: str, shapes: list[tuple[str, str]] = ()) -> str:
    cols = ''.join(f'<collision><origin xyz="{xyz}"/><geometry>{g}</geometry></collision>'
                   for g, xyz in shapes)
    return f'  <link name="{name}">{cols}</link>\n'


def _finger(name: str, parent: str, xyz: str, pad: int, bent_tip: bool = False) -> str:
    """One finger: motor ``{name}_prox``, then ``_mid`` and ``_dist`` following in a chain.

    ``pad``: the sign of the axis about x (1 closes towards +y, -1 towards -y);
    ``bent_tip``: the distal phalanx on a fixed joint, bent 1.2 rad backwards.
    """
    out, base = '', parent
    limits = {'prox': (-1.4, 0.1), 'mid': (-1.5, 0.1), 'dist': (-1.3, 0.1)}
    multiplier = {'mid': ('prox', 1.0), 'dist': ('mid', 0.8)}
    joints = []
    for part, length in PHALANGES:
        child = f'{name}_{part}_link'
        if part == 'dist' and bent_tip:
            joints.append(_joint(f'{name}_{part}', 'fixed', base, child, xyz,
                                 rpy=f'{1.2 * pad} 0 0'))
        else:
            mimic = multiplier.get(part)
            joints.append(_joint(f'{name}_{part}', 'revolute', base, child, xyz, f'{pad} 0 0',
                                 limits[part], (f'{name}_{mimic[0]}', mimic[1]) if mimic
                                 else None))
        shapes = [(f'<box size="{WIDTH} {WIDTH} {length - 0.004}"/>', f'0 0 {length / 2}')]
        if part == 'dist':  # the tip sphere, on the pad side; a bent tip has it on its back
            side = (1 if bent_tip else -1) * pad * 0.002
            shapes.append((f'<sphere radius="{TIP_RADIUS}"/>', f'0 {side} {length}'))
        out += _link(child, shapes)
        base, xyz = child, f'0 0 {length}'
    # The chain's later joint first in the file (dist follows mid, which follows prox).
    return ''.join(joints[::-1]) + out


def write_chain_hand(folder: Path) -> Path:
    """Write the package under ``folder``; return the path of its description YAML."""
    root = folder / 'chain_hand_description'
    for sub in ('urdf', 'config'):
        (root / sub).mkdir(parents=True, exist_ok=True)
    body = _link('palm', [('<box size="0.09 0.13 0.02"/>', '0 0 -0.01')])
    body += _joint('thumb_rot', 'revolute', 'palm', 'thumb_base', '0 0.06 0.005', '0 0 1',
                   (-0.6, 0.6))
    body += _link('thumb_base', [('<box size="0.02 0.02 0.01"/>', '0 0 0.005')])
    body += _finger('thumb', 'thumb_base', '0 0 0.01', -1)
    for name, x in (('index', -0.026), ('middle', 0.0), ('ring', 0.026)):
        body += _finger(name, 'palm', f'{x} -0.05 0.005', 1, bent_tip=name == 'ring')
    (root / 'urdf' / 'chain_hand.urdf').write_text(
        f'<?xml version="1.0"?>\n<robot name="chain_hand">\n{body}</robot>\n')
    fingers = ['  - {name: thumb, joints: [thumb_rot, thumb_prox], abduction_joint: thumb_rot,'
               ' tip_link: thumb_dist_link}']
    fingers += [f'  - {{name: {n}, joints: [{n}_prox], tip_link: {n}_dist_link}}'
                for n in ('index', 'middle', 'ring')]
    rest = 'thumb_rot: 0.0, thumb_prox: -0.3, index_prox: -0.3, middle_prox: -0.3, ' \
        'ring_prox: -0.3'
    opened = 'thumb_rot: 0.0, thumb_prox: 0.1, index_prox: 0.1, middle_prox: 0.1, ' \
        'ring_prox: 0.1'
    desc = root / 'config' / 'chain_hand.yaml'
    desc.write_text('name: chain_hand\nurdf: ../urdf/chain_hand.urdf\nroot_link: palm\n'
                    'thumb: thumb\nfingers:\n' + '\n'.join(fingers) +
                    f'\nrest: {{{rest}}}\nopen: {{{opened}}}\n')
    return desc
