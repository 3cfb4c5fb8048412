"""A MuJoCo model (MJCF text) of a hand and an object, for the physics validation.

The hand comes from its URDF as the planner reads it (cut at the root link, continuous
joints as revolute): one body per link, nested as in the URDF, a hinge or slide joint per
movable joint, a geom per collision shape (box, cylinder, sphere; a mesh becomes a MuJoCo
mesh, whose collision shape is its convex hull: a mesh that is not nearly convex becomes
one geom per convex part of its CoACD decomposition, convex.py, so a concave palm or
finger is not inflated to its hull). Mimic joints are equality constraints
on their leader, held joints equality constraints on their value; every finger joint has
a position actuator. The hand's root body is free and welded to a mocap body (the wrist,
placed at the palm pose). The object is a free body of the given mass made of convex
parts (convex.py) in the object frame. Settings follow shared/SIM_PROTOCOL.md
(DexGraspBench); lengths in metres, angles in radians.
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import trimesh
from scipy.spatial.transform import Rotation

from ..hand.model import HandModel
from ..hand.urdf import CollisionShape
from .convex import HAND_SETTINGS, HAND_THRESHOLD, convex_parts

TIMESTEP = 0.004           # s
FRICTION = (0.6, 0.02, 0.0001)  # tangential, torsional, rolling
HAND_SOLREF = (0.005, 1.0)
HAND_SOLIMP = (0.5, 0.99, 0.0001)
HAND_KP = 5.0              # N m / rad (or N / m) of the position actuators
JOINT_DAMPING = 0.1        # N m s / rad: keeps the position servos from ringing
ARMATURE = 0.001           # kg m^2: rotor inertia per joint, as MuJoCo hand models carry
OBJECT_MASS = 0.1          # kg


@dataclass(frozen=True)
class SimModel:
    """MJCF text and the names the validation reads: actuated joints, fingertip geoms.

    ``finger_geoms``: per finger, the geoms of its pad link (fingertip); ``link_geoms``:
    per hand link with collision geometry, its geoms (a contact names its link).
    """

    xml: str
    actuated: list[str]
    finger_geoms: dict[str, list[str]]
    link_geoms: dict[str, list[str]]


def vec_text(values) -> str:
    """Write numbers as an MJCF attribute ('x y z')."""
    return ' '.join(f'{float(v):.9g}' for v in values)


def quat_text(rotation: np.ndarray) -> str:
    """Write a 3x3 rotation as an MJCF quaternion attribute (w x y z)."""
    x, y, z, w = Rotation.from_matrix(rotation).as_quat()
    return vec_text((w, x, y, z))


def primitive_size(kind: str, params) -> str:
    """MJCF ``size`` of a box (full sizes), cylinder (radius, length) or sphere (radius)."""
    if kind == 'box':
        return vec_text(np.asarray(params) / 2)
    if kind == 'cylinder':
        return vec_text((params[0], params[1] / 2))
    return vec_text(params)


def _origin(elem: ET.Element | None) -> tuple[str, str]:
    if elem is None:
        return '0 0 0', '1 0 0 0'
    rpy = [float(v) for v in elem.get('rpy', '0 0 0').split()]
    xyz = [float(v) for v in elem.get('xyz', '0 0 0').split()]
    return vec_text(xyz), quat_text(Rotation.from_euler('xyz', rpy).as_matrix())


CONVEX_ENOUGH = 0.9  # a watertight mesh with this share of its hull's volume is its hull


Pieces = dict[tuple[str, int], list[trimesh.Trimesh]]  # (link, shape index) -> convex


def mesh_pieces(hand: HandModel, cache_dir: Path | None = None) -> Pieces:
    """Convex pieces of each mesh shape of the hand: its hull, or its CoACD parts if concave.

    Computed once per validator (the MJCF is built twice: before and after the pairs
    touching at rest are known); ``cache_dir`` caches the CoACD parts.
    """
    out = {}
    for link, shapes in hand.urdf.shapes.items():
        for i, shape in enumerate(shapes):
            if shape.kind != 'mesh':
                continue
            mesh = trimesh.Trimesh(shape.vertices, shape.faces, process=True)
            hull = mesh.convex_hull
            if mesh.is_watertight and mesh.volume >= CONVEX_ENOUGH * hull.volume:
                out[link, i] = [hull]
            else:
                out[link, i] = convex_parts(mesh, cache_dir, HAND_THRESHOLD, HAND_SETTINGS)
    return out


def _geom(parent: ET.Element, assets: ET.Element, shape: CollisionShape, name: str,
          pieces: list[trimesh.Trimesh] | None) -> list[str]:
    """Add the geoms of one collision shape (a mesh: its ``pieces``); return their names."""
    attrs = {'name': name, 'pos': vec_text(shape.origin[:3, 3]),
             'quat': quat_text(shape.origin[:3, :3]),
             'solref': vec_text(HAND_SOLREF), 'solimp': vec_text(HAND_SOLIMP)}
    if shape.kind in ('box', 'cylinder', 'sphere'):
        attrs.update(type=shape.kind, size=primitive_size(shape.kind, shape.params))
    else:
        assert pieces is not None
        names = []
        for k, piece in enumerate(pieces):
            piece_name = name if len(pieces) == 1 else f'{name}_{k}'
            ET.SubElement(assets, 'mesh', name=f'{piece_name}_mesh',
                          vertex=vec_text(piece.vertices.ravel()),
                          face=' '.join(str(int(i)) for i in piece.faces.ravel()))
            ET.SubElement(parent, 'geom', {**attrs, 'name': piece_name, 'type': 'mesh',
                                           'mesh': f'{piece_name}_mesh'})
            names.append(piece_name)
        return names
    ET.SubElement(parent, 'geom', attrs)
    return [name]


def free_body(world: ET.Element, assets: ET.Element, name: str,
              parts: list[trimesh.Trimesh], mass: float) -> ET.Element:
    """Add a free body ``name`` (joint ``<name>_root``) of convex ``parts`` and ``mass`` kg.

    Its inertia is its convex hull's scaled to the mass; geoms ``<name>__<i>``, meshes
    ``<name>_part<i>`` (the parts' vertices in the body frame, m).
    """
    body = ET.SubElement(world, 'body', name=name)
    ET.SubElement(body, 'freejoint', name=f'{name}_root')
    whole = trimesh.util.concatenate(parts)
    centre = whole.convex_hull.center_mass
    inertia = whole.convex_hull.moment_inertia * (mass / max(whole.convex_hull.mass, 1e-12))
    ET.SubElement(body, 'inertial', pos=vec_text(centre), mass=str(mass),
                  fullinertia=vec_text((inertia[0, 0], inertia[1, 1], inertia[2, 2],
                                        inertia[0, 1], inertia[0, 2], inertia[1, 2])))
    for i, part in enumerate(parts):
        ET.SubElement(assets, 'mesh', name=f'{name}_part{i}',
                      vertex=vec_text(part.vertices.ravel()),
                      face=' '.join(str(int(k)) for k in part.faces.ravel()))
        ET.SubElement(body, 'geom', name=f'{name}__{i}', type='mesh', mesh=f'{name}_part{i}',
                      mass='0')
    return body


def hand_and_object(hand: HandModel, parts: list[trimesh.Trimesh],
                    mass: float = OBJECT_MASS,
                    exclude: set[tuple[str, str]] | None = None,
                    pieces: Pieces | None = None) -> SimModel:
    """MJCF of the hand (module doc) and an object made of convex ``parts`` (object frame).

    ``exclude``: pairs of hand bodies (links) never to collide with each other (those
    that touch in the rest or open posture by design, as the planner's collider has it).
    ``pieces``: the convex pieces of the hand's mesh shapes (mesh_pieces; computed here,
    uncached, if not given).
    """
    if pieces is None:
        pieces = mesh_pieces(hand)
    urdf = ET.fromstring(hand.urdf.text)
    joints_of = {}
    for j in urdf.findall('joint'):
        joints_of.setdefault(j.find('parent').get('link'), []).append(j)
    root = ET.Element('mujoco', model=f'{hand.name}_validation')
    ET.SubElement(root, 'compiler', angle='radian', autolimits='true', boundmass='0.005',
                  boundinertia='1e-7')
    ET.SubElement(root, 'option', timestep=str(TIMESTEP), integrator='implicitfast',
                  gravity='0 0 0', cone='elliptic', noslip_iterations='2', impratio='10')
    ET.SubElement(root, 'default').append(ET.Element(
        'geom', condim='4', friction=vec_text(FRICTION)))
    assets = ET.SubElement(root, 'asset')
    world = ET.SubElement(root, 'worldbody')
    ET.SubElement(world, 'body', name='wrist', mocap='true')
    tip_links = {f.pad_link: f.name for f in hand.fingers}
    finger_geoms: dict[str, list[str]] = {f.name: [] for f in hand.fingers}
    link_geoms: dict[str, list[str]] = {}

    def add_link(parent: ET.Element, link: str) -> None:
        for i, shape in enumerate(hand.urdf.shapes.get(link, [])):
            names = _geom(parent, assets, shape, f'{link}__{i}', pieces.get((link, i)))
            link_geoms.setdefault(link, []).extend(names)
            if link in tip_links:
                finger_geoms[tip_links[link]].extend(names)
        for joint in joints_of.get(link, []):
            child = joint.find('child').get('link')
            pos, quat = _origin(joint.find('origin'))
            body = ET.SubElement(parent, 'body', name=child, pos=pos, quat=quat)
            kind = joint.get('type')
            if kind in ('revolute', 'prismatic'):
                axis = joint.find('axis')
                lo, hi = hand.urdf.limits[joint.get('name')]
                ET.SubElement(body, 'joint', name=joint.get('name'),
                              type='hinge' if kind == 'revolute' else 'slide',
                              axis=axis.get('xyz', '1 0 0') if axis is not None else '1 0 0',
                              range=vec_text((lo, hi)), damping=str(JOINT_DAMPING),
                              armature=str(ARMATURE))
            add_link(body, child)

    palm = ET.SubElement(world, 'body', name=hand.desc.root_link)
    ET.SubElement(palm, 'freejoint', name='hand_root')
    add_link(palm, hand.desc.root_link)
    free_body(world, assets, 'object', parts, mass)
    if exclude:
        contact = ET.SubElement(root, 'contact')
        for a, b in sorted(exclude):
            ET.SubElement(contact, 'exclude', body1=a, body2=b)
    equality = ET.SubElement(root, 'equality')
    ET.SubElement(equality, 'weld', body1='wrist', body2=hand.desc.root_link)
    for name, mim in hand.mimic.items():
        ET.SubElement(equality, 'joint', joint1=name, joint2=mim.joint,
                      polycoef=vec_text((mim.offset, mim.multiplier, 0, 0, 0)))
    for name, value in hand.fixed_joints.items():
        ET.SubElement(equality, 'joint', joint1=name, polycoef=vec_text((value, 0, 0, 0, 0)))
    actuators = ET.SubElement(root, 'actuator')
    actuated = [j for f in hand.fingers for j in f.joints]
    for name in actuated:
        ET.SubElement(actuators, 'position', name=f'act_{name}', joint=name, kp=str(HAND_KP))
    return SimModel(ET.tostring(root, encoding='unicode'), actuated, finger_geoms, link_geoms)


def touching_pairs(xml: str, hand: HandModel, postures: list[np.ndarray]) -> set[tuple[str, str]]:
    """Pairs of hand bodies (links) whose geoms touch in any of ``postures`` (rad).

    The hand's free root is moved 1 km away, clear of the object and of anything fixed
    in the world; the pairs found are those to exclude from collision (touching by
    design, as the planner's collider has it).
    """
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    qadr = np.array([model.jnt_qposadr[model.joint(n).id] for n in hand.joint_names])
    root = model.jnt_qposadr[model.joint('hand_root').id]
    object_body = model.body('object').id
    out: set[tuple[str, str]] = set()
    for q in postures:
        mujoco.mj_resetData(model, data)
        data.qpos[root:root + 7] = (1e3, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
        data.qpos[qadr] = q
        mujoco.mj_forward(model, data)
        for c in data.contact[:data.ncon]:
            bodies = [int(model.geom_bodyid[g]) for g in (c.geom1, c.geom2)]
            if 0 in bodies or object_body in bodies:
                continue
            a, b = (model.body(i).name for i in bodies)
            out.add((min(a, b), max(a, b)))
    return out


def validation_model(hand: HandModel, parts: list[trimesh.Trimesh], mass: float = OBJECT_MASS,
                     cache_dir: Path | None = None) -> SimModel:
    """Build the hand-and-object model (hand_and_object), the hand's self-contacts excluded.

    The link pairs touching in the rest or open posture (touching_pairs) never collide;
    ``cache_dir`` caches the CoACD parts of concave hand meshes (mesh_pieces).
    """
    pieces = mesh_pieces(hand, cache_dir)
    sim = hand_and_object(hand, parts, mass, pieces=pieces)
    touching = touching_pairs(sim.xml, hand, [hand.rest_q, hand.open_q])
    return hand_and_object(hand, parts, mass, touching, pieces) if touching else sim
