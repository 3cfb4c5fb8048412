"""Hands made the way published hand URDFs are (shared/REAL_HANDS.md), for the tests.

``write_pad_hand(folder)`` writes a ROS package ``pad_hand_description`` (package.xml,
urdf/pad_hand.urdf.xacro, meshes/fingertip.stl in millimetres with a scale): 16 joints,
four fingers; closing is a negative joint motion (axes such as ``1 0 0`` with ranges
-1.6..0); a root link above the palm; links with several collision elements; mesh
fingertips (capsules) with a fixed tip frame on the pad surface; a continuous joint.

``write_coupled_hand(folder)`` writes ``coupled_hand_description`` (a plain URDF): five
fingers, a thumb opposition joint that also moves a palm segment carrying the ring and
little fingers (through a mimic joint), a spread joint that drives three fingers' ab-
duction (mimics, one of them listed before its master), and a mimic chain at the end of
every finger (a mimic of a mimic, the later one first in the file). Every finger also
has an abduction joint of its own.

Each returns the path of its hand description YAML (the documented format), written
beside the URDF as a user would.
"""
from __future__ import annotations

from pathlib import Path

import trimesh

PACKAGE_XML = '''<?xml version="1.0"?>
<package format="3">
  <name>{name}</name>
  <version>1.0.0</version>
  <description>Test hand, made like published hand description packages.</description>
  <maintainer email="test@example.com">test</maintainer>
  <license>BSD</license>
  <buildtool_depend>ament_cmake</buildtool_depend>
  <export><build_type>ament_cmake</build_type></export>
</package>
'''

TIP_RADIUS = 0.009   # m, the capsule's radius: the true fingertip pad radius


def _package(folder: Path, name: str) -> Path:
    root = folder / name
    for sub in ('urdf', 'meshes', 'config'):
        (root / sub).mkdir(parents=True, exist_ok=True)
    (root / 'package.xml').write_text(PACKAGE_XML.format(name=name))
    # A capsule fingertip in millimetres: radius 9, straight part 14, centred on its axis.
    trimesh.creation.capsule(height=14.0, radius=9.0, count=[24, 24]).export(
        root / 'meshes' / 'fingertip.stl')
    return root


_PAD_XACRO = '''<?xml version="1.0"?>
<robot name="pad_hand" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="prefix" default="r_"/>
  <xacro:property name="p" value="$(arg prefix)"/>
  <xacro:macro name="finger" params="name x y pad opening:=0.15">
    <joint name="${p}${name}_j0" type="revolute">
      <parent link="${p}palm"/><child link="${p}${name}_knuckle"/>
      <origin xyz="${x} ${y} 0.005" rpy="0 0 0"/><axis xyz="0 1 0"/>
      <limit lower="-0.3" upper="0.3" effort="0.8" velocity="1"/>
    </joint>
    <link name="${p}${name}_knuckle"/>
    <joint name="${p}${name}_j1" type="revolute">
      <parent link="${p}${name}_knuckle"/><child link="${p}${name}_proximal"/>
      <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="${pad} 0 0"/>
      <limit lower="-1.5" upper="${opening}" effort="0.8" velocity="1"/>
    </joint>
    <link name="${p}${name}_proximal">
      <collision><origin xyz="0 0 0.012"/><geometry><box size="0.016 0.016 0.02"/></geometry>
      </collision>
      <collision><origin xyz="0 0 0.034"/><geometry><box size="0.016 0.016 0.018"/></geometry>
      </collision>
    </link>
    <joint name="${p}${name}_j2" type="revolute">
      <parent link="${p}${name}_proximal"/><child link="${p}${name}_middle"/>
      <origin xyz="0 0 0.045" rpy="0 0 0"/><axis xyz="${pad} 0 0"/>
      <limit lower="-1.6" upper="0.0" effort="0.8" velocity="1"/>
    </joint>
    <link name="${p}${name}_middle">
      <collision><origin xyz="0 0 0.015"/><geometry><cylinder radius="0.008" length="0.022"/>
      </geometry></collision>
    </link>
    <joint name="${p}${name}_j3" type="revolute">
      <parent link="${p}${name}_middle"/><child link="${p}${name}_distal"/>
      <origin xyz="0 0 0.03" rpy="0 0 0"/><axis xyz="${pad} 0 0"/>
      <limit lower="-1.5" upper="0.0" effort="0.8" velocity="1"/>
    </joint>
    <link name="${p}${name}_distal">
      <collision><origin xyz="0 0 0.016" rpy="0 0 0"/>
        <geometry><mesh filename="package://pad_hand_description/meshes/fingertip.stl"
                        scale="0.001 0.001 0.001"/></geometry>
      </collision>
    </link>
    <joint name="${p}${name}_tip_joint" type="fixed">
      <parent link="${p}${name}_distal"/><child link="${p}${name}_tip"/>
      <origin xyz="0 ${pad * 0.009} 0.023" rpy="0 0 0"/>
    </joint>
    <link name="${p}${name}_tip"/>
  </xacro:macro>
  <link name="${p}base_link">
    <collision><origin xyz="0 0 -0.02"/><geometry><cylinder radius="0.03" length="0.03"/>
    </geometry></collision>
  </link>
  <joint name="${p}base_to_palm" type="fixed">
    <parent link="${p}base_link"/><child link="${p}palm"/><origin xyz="0 0 0.05"/>
  </joint>
  <link name="${p}palm">
    <collision><origin xyz="0 0 -0.01"/><geometry><box size="0.1 0.09 0.02"/></geometry>
    </collision>
  </link>
  <joint name="${p}wrist_roll" type="continuous">
    <parent link="${p}palm"/><child link="${p}camera_mount"/><axis xyz="0 0 1"/>
    <origin xyz="0 0 -0.02"/>
  </joint>
  <link name="${p}camera_mount"/>
  <xacro:finger name="thumb" x="0.0" y="0.04" pad="-1" opening="0.8"/>
  <xacro:finger name="index" x="-0.03" y="-0.03" pad="1"/>
  <xacro:finger name="middle" x="0.0" y="-0.03" pad="1"/>
  <xacro:finger name="ring" x="0.03" y="-0.03" pad="1"/>
</robot>
'''

_PAD_YAML = '''# A published-style hand: tip frames on the pad surface, closing by negative motion.
name: pad_hand
urdf: package://pad_hand_description/urdf/pad_hand.urdf.xacro
urdf_args: {{prefix: "{p}"}}
root_link: {p}palm
thumb: thumb
fingers:
{fingers}
fixed_joints: {{{p}wrist_roll: 0.0}}
rest: {{{rest}}}
open: {{{open}}}
'''


def write_pad_hand(folder: Path, prefix: str = 'rh_') -> Path:
    """Write the pad hand package under ``folder``; return its description path."""
    root = _package(folder, 'pad_hand_description')
    (root / 'urdf' / 'pad_hand.urdf.xacro').write_text(_PAD_XACRO)
    p = prefix
    names = ('thumb', 'index', 'middle', 'ring')
    fingers = '\n'.join(
        f'  - {{name: {n}, joints: [{p}{n}_j0, {p}{n}_j1, {p}{n}_j2, {p}{n}_j3], '
        f'abduction_joint: {p}{n}_j0, tip_link: {p}{n}_tip}}' for n in names)
    rest = ', '.join(f'{p}{n}_j{j}: {v}' for n in names for j, v in
                     ((0, 0.0), (1, -0.3), (2, -0.3), (3, -0.3)))
    opened = ', '.join(f'{p}{n}_j{j}: {v}' for n in names for j, v in
                       ((0, 0.0), (1, 0.1), (2, 0.0), (3, 0.0)))
    desc = root / 'config' / 'pad_hand.yaml'
    desc.write_text(_PAD_YAML.format(p=p, fingers=fingers, rest=rest, open=opened))
    return desc


def _joint(name, kind, parent, child, xyz, axis='1 0 0', limits=None, mimic=None) -> str:
    lim = f'<limit lower="{limits[0]}" upper="{limits[1]}" effort="0.5" velocity="1"/>' \
        if limits else ''
    mim = f'<mimic joint="{mimic[0]}" multiplier="{mimic[1]}" offset="{mimic[2]}"/>' \
        if mimic else ''
    return (f'  <joint name="{name}" type="{kind}"><parent link="{parent}"/>'
            f'<child link="{child}"/><origin xyz="{xyz}" rpy="0 0 0"/><axis xyz="{axis}"/>'
            f'{lim}{mim}</joint>\n')


def _link(name: str, geometry: str = '', xyz: str = '0 0 0') -> str:
    col = f'<collision><origin xyz="{xyz}"/><geometry>{geometry}</geometry></collision>' \
        if geometry else ''
    return f'  <link name="{name}">{col}</link>\n'


_TIP_MESH = ('<mesh filename="package://coupled_hand_description/meshes/fingertip.stl" '
             'scale="0.001 0.001 0.001"/>')


def _coupled_finger(name: str, parent: str, xyz: str, pad: int, spread: tuple | None,
                    opening: float = 0.15) -> str:
    """A finger: spread (actuated, mimic or none), abduction, prox (opening up to
    ``opening`` rad), mid, dist, then a two-joint mimic chain."""
    out = ''
    base = parent
    if spread is not None:
        out += _joint(f'{name}_spread', 'revolute', parent, f'{name}_knuckle', xyz, '0 1 0',
                      (-0.3, 0.3), spread if spread else None)
        out += _link(f'{name}_knuckle')
        base, xyz = f'{name}_knuckle', '0 0 0'
    # Its own abduction: a planar finger (spread held fixed) reaches only a plane.
    out += _joint(f'{name}_abd', 'revolute', base, f'{name}_abd_link', xyz, '0 1 0',
                  (-0.25, 0.25))
    out += _link(f'{name}_abd_link')
    base, xyz = f'{name}_abd_link', '0 0 0'
    lengths = (('prox', 0.045, (-1.5, opening)), ('mid', 0.03, (-1.6, 0.0)),
               ('dist', 0.02, (-1.5, 0.0)))
    for part, length, limits in lengths:
        out += _joint(f'{name}_{part}', 'revolute', base, f'{name}_{part}_link', xyz,
                      f'{pad} 0 0', limits)
        out += _link(f'{name}_{part}_link', f'<box size="0.016 0.016 {length - 0.004}"/>',
                     f'0 0 {length / 2}')
        base, xyz = f'{name}_{part}_link', f'0 0 {length}'
    # The chain: tip2 follows tip1, which follows dist; tip2 comes first in the file.
    out += _joint(f'{name}_tip2', 'revolute', f'{name}_tip1_link', f'{name}_nail', '0 0 0.004',
                  f'{pad} 0 0', (-1.0, 0.0), (f'{name}_tip1', 0.5, 0.0))
    out += _joint(f'{name}_tip1', 'revolute', base, f'{name}_tip1_link', xyz, f'{pad} 0 0',
                  (-1.0, 0.0), (f'{name}_dist', 0.4, 0.0))
    out += _link(f'{name}_tip1_link')
    out += _link(f'{name}_nail', _TIP_MESH, '0 0 0.012')
    return out


def write_coupled_hand(folder: Path, fixed: bool = True) -> Path:
    """Write the coupled hand package under ``folder``; return its description path.

    ``fixed``: the description holds the spread and opposition joints in fixed_joints
    (as it must); False lists them as finger joints (the hand is then refused).
    """
    root = _package(folder, 'coupled_hand_description')
    body = _link('palm', '<box size="0.1 0.09 0.02"/>', '0 0 -0.01')
    body += _joint('thumb_opposition', 'revolute', 'palm', 'thumb_base', '0 0.04 0.0',
                   '0 0 1', (0.0, 1.0))
    body += _link('thumb_base')
    body += _joint('palm_segment_joint', 'revolute', 'palm', 'palm_segment', '0.02 -0.03 0.0',
                   '0 1 0', (0.0, 0.3), ('thumb_opposition', 0.3, 0.0))
    body += _link('palm_segment')
    body += _coupled_finger('thumb', 'thumb_base', '0 0 0.005', -1, None, opening=0.8)
    # ring and little spread follow index_spread, which is defined later in the file.
    body += _coupled_finger('ring', 'palm_segment', '0.01 0 0.005', 1,
                            ('index_spread', -0.5, 0.0))
    body += _coupled_finger('little', 'palm_segment', '0.035 0 0.005', 1,
                            ('index_spread', -1.0, 0.0))
    body += _coupled_finger('index', 'palm', '-0.03 -0.03 0.005', 1, ())
    body += _coupled_finger('middle', 'palm', '0.0 -0.03 0.005', 1, None)
    (root / 'urdf' / 'coupled_hand.urdf').write_text(
        f'<?xml version="1.0"?>\n<robot name="coupled_hand">\n{body}</robot>\n')
    names = ('thumb', 'index', 'middle', 'ring', 'little')
    lines = []
    for n in names:
        joints = [f'{n}_abd', f'{n}_prox', f'{n}_mid', f'{n}_dist']
        if n == 'thumb' and not fixed:
            joints = ['thumb_opposition'] + joints
        if n == 'index' and not fixed:
            joints = ['index_spread'] + joints
        lines.append(f'  - {{name: {n}, joints: [{", ".join(joints)}], abduction_joint: {n}_abd, '
                     f'tip_link: {n}_nail}}')
    held = '{thumb_opposition: 0.2, index_spread: 0.1}' if fixed else '{}'
    rest = ', '.join(f'{n}_{j}: -0.6' for n in names for j in ('prox', 'mid', 'dist'))
    opened = ', '.join(f'{n}_{j}: 0.0' for n in names for j in ('prox', 'mid', 'dist'))
    desc = root / 'config' / 'coupled_hand.yaml'
    desc.write_text('name: coupled_hand\nurdf: ../urdf/coupled_hand.urdf\nroot_link: palm\n'
                    'thumb: thumb\nfingers:\n' + '\n'.join(lines) +
                    f'\nfixed_joints: {held}\nrest: {{{rest}}}\nopen: {{{opened}}}\n')
    return desc
