"""Off-screen pictures (PNG) of grasps, of an object's curvature and of finger workspaces.

matplotlib's Agg backend draws without a display. Each view is one Poly3DCollection,
so matplotlib's per-polygon depth sort orders the hand, the object, the contact dots and
the friction cones against each other; faces are Lambert-shaded from a light above the
camera. The figure has exactly the requested size in pixels.
"""
from __future__ import annotations

import io
from pathlib import Path

import matplotlib
import numpy as np
import trimesh
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Patch
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from ..base.errors import PlannerInputError
from ..hand.model import HandModel
from ..lists.grasp_list import GraspList, atomic_write_bytes
from ..search.models.sweeps import column_configs
from ..search.models.workspace import FingerWorkspace
from .scene import GraspScene, grasp_scene, placed_shapes, shape_mesh

matplotlib.use('Agg')

OBJECT_RGB = (0.80, 0.80, 0.83)
HAND_RGBA = (0.30, 0.50, 0.86, 0.38)  # see-through: contacts and cones show
CONTACT_RGB = (0.90, 0.18, 0.14)
CONE_RGBA = (0.98, 0.60, 0.05, 0.85)
DPI = 100


class _Parts:
    """Triangles with one RGBA colour each, gathered for a single depth-sorted collection."""

    def __init__(self) -> None:
        self.triangles: list[np.ndarray] = []
        self.colours: list[np.ndarray] = []

    def add(self, mesh: trimesh.Trimesh, rgba) -> None:
        colours = np.asarray(rgba, dtype=float)
        if colours.ndim == 1:
            colours = np.tile(colours, (len(mesh.faces), 1))
        if colours.shape[1] == 3:
            colours = np.hstack([colours, np.ones((len(colours), 1))])
        self.triangles.append(np.asarray(mesh.triangles))
        self.colours.append(colours)

    def draw(self, ax, elev: float, azim: float) -> None:
        """Shade, add to ``ax`` and frame the view on everything added."""
        tris = np.concatenate(self.triangles)
        rgba = np.concatenate(self.colours)
        normals = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
        normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-15)
        e, a = np.radians(elev + 25.0), np.radians(azim + 20.0)
        light = np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
        lambert = np.abs(normals @ light)  # two-sided: open meshes and cones show both sides
        shaded = rgba.copy()
        shaded[:, :3] *= (0.35 + 0.65 * lambert)[:, None]
        ax.add_collection3d(Poly3DCollection(tris, facecolors=shaded, edgecolors='none'))
        lo, hi = tris.reshape(-1, 3).min(axis=0), tris.reshape(-1, 3).max(axis=0)
        centre, half = (lo + hi) / 2, max(float((hi - lo).max()) / 2, 1e-6)
        for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre):
            setter(c - half, c + half)
        ax.set_box_aspect((1, 1, 1), zoom=1.3)
        ax.view_init(elev=elev, azim=azim)
        ax.set_axis_off()


def _figure(size: tuple[int, int]) -> Figure:
    width, height = size
    if width < 64 or height < 64:
        raise PlannerInputError('picture size', f'must be at least 64 x 64 pixels, got {width} '
                                f'x {height}')
    return Figure(figsize=(width / DPI, height / DPI), dpi=DPI, facecolor='white')


def _save(fig: Figure, path: str | Path) -> None:
    """Write the figure as PNG atomically."""
    buffer = io.BytesIO()
    FigureCanvasAgg(fig).print_png(buffer)
    atomic_write_bytes(path, buffer.getvalue())


def _grid(count: int) -> tuple[int, int]:
    columns = int(np.ceil(np.sqrt(count)))
    return int(np.ceil(count / columns)), columns


def _scene_view(scene: GraspScene) -> tuple[float, float]:
    """Camera (elevation, azimuth in degrees) looking at the contacts past the palm."""
    centre = scene.object_mesh.bounds.mean(axis=0)
    hand = np.concatenate([m.vertices for _, m in scene.hand]).mean(axis=0)
    d = hand - centre
    return 20.0, float(np.degrees(np.arctan2(d[1], d[0]))) + 70.0


def render_grasps(hand: HandModel, grasps: GraspList, object_mesh: trimesh.Trimesh,
                  ranks: list[int], path: str | Path, size: tuple[int, int] = (1200, 900)
                  ) -> None:
    """PNG of the grasps of the given ranks, one view each, titled with rank and quality."""
    if not ranks:
        raise PlannerInputError('grasps to render', 'none given')
    by_rank = {g.rank: g for g in grasps.grasps}
    fig = _figure(size)
    rows, columns = _grid(len(ranks))
    for i, rank in enumerate(ranks):
        scene = grasp_scene(hand, grasps, rank, object_mesh)
        parts = _Parts()
        parts.add(scene.object_mesh, OBJECT_RGB)
        for _, mesh in scene.hand:
            parts.add(mesh, HAND_RGBA)
        for dot in scene.contacts:
            parts.add(dot, CONTACT_RGB)
        for cone in scene.cones:
            parts.add(cone, CONE_RGBA)
        ax = fig.add_subplot(rows, columns, i + 1, projection='3d')
        parts.draw(ax, *_scene_view(scene))
        ax.set_title(f'rank {rank}   quality {by_rank[rank].quality:.3f}   '
                     f'{len(scene.contacts)} contacts', fontsize=10)
    fig.suptitle(f'{grasps.hand.get("name", "hand")} on {grasps.object.get("name", "object")}'
                 f' (mu = {grasps.friction_coefficient:g})', fontsize=12, y=0.985)
    fig.subplots_adjust(left=0, right=1, bottom=0, top=0.90, wspace=0, hspace=0.06)
    _save(fig, path)


def render_curvature(mesh: trimesh.Trimesh, vertex_curvature: np.ndarray, path: str | Path,
                     title: str, size: tuple[int, int] = (900, 800)) -> None:
    """PNG of the curvature score (1 - normalised mean curvature) over the surface."""
    score = 1.0 - np.asarray(vertex_curvature)[mesh.faces].mean(axis=1)
    cmap = matplotlib.colormaps['viridis']
    fig = _figure(size)
    parts = _Parts()
    parts.add(mesh, cmap(score)[:, :3])
    ax = fig.add_subplot(1, 1, 1, projection='3d')
    parts.draw(ax, 25.0, -60.0)
    bar = fig.colorbar(matplotlib.cm.ScalarMappable(cmap=cmap), ax=ax, shrink=0.6, pad=0.0)
    bar.set_label('curvature score (1 = flat, preferred)')
    ax.set_title(title, fontsize=12)
    _save(fig, path)


def render_workspaces(hand: HandModel, workspaces: list[FingerWorkspace], path: str | Path,
                      size: tuple[int, int] = (1000, 800), max_spheres: int = 120,
                      tips: bool = False) -> None:
    """PNG of the hand at rest and each finger's workspace spheres (root frame).

    ``tips``: also draw each fingertip model (the planner's contact sphere) in red. A
    hand with one-motor fingers (fewer than three actuated joints: their contacts come
    from closing sweeps, search/sweeps.py) gets a second view: each such finger at six
    steps of its sweep from the open posture to its closing limits (the middle value of
    an abduction joint), lighter to darker, the rest of the hand at rest.
    """
    cmap = matplotlib.colormaps['tab10']
    sweeping = [i for i, f in enumerate(hand.fingers) if f.low_dof]
    if sweeping:
        size = (size[0] * 2, size[1])
    fig = _figure(size)
    parts = _Parts()
    for s in placed_shapes(hand, hand.rest_q, np.eye(4)):
        parts.add(shape_mesh(s.shape, s.pose), (0.55, 0.55, 0.6))
    if tips:
        poses = hand.link_poses(hand.rest_q)
        for f in hand.fingers:
            ball = trimesh.creation.icosphere(subdivisions=2, radius=f.tip_radius)
            ball.apply_translation(f.tip_centre(poses[f.tip_link]))
            parts.add(ball, (0.85, 0.1, 0.1))
    for i, (finger, ws) in enumerate(zip(hand.fingers, workspaces)):
        for centre, radius in zip(ws.centres[:max_spheres], ws.radii[:max_spheres]):
            ball = trimesh.creation.icosphere(subdivisions=1, radius=float(radius))
            ball.apply_translation(centre)
            parts.add(ball, (*cmap(i % 10)[:3], 0.35))
    ax = fig.add_subplot(1, 2 if sweeping else 1, 1, projection='3d')
    parts.draw(ax, 20.0, -50.0)
    ax.legend(handles=[Patch(color=cmap(i % 10), label=f.name)
                       for i, f in enumerate(hand.fingers)], loc='lower left')
    names = ', '.join(f'{f.name}: {len(w.radii)}' for f, w in zip(hand.fingers, workspaces))
    ax.set_title(f'{hand.name}: workspace spheres per finger ({names}; '
                 f'biggest {max_spheres} drawn)', fontsize=10)
    if sweeping:
        ax = fig.add_subplot(1, 2, 2, projection='3d')
        _sweep_parts(hand, sweeping, cmap).draw(ax, 20.0, -50.0)
        ax.set_title(f'closing sweeps of the one-motor fingers '
                     f'({", ".join(hand.fingers[i].name for i in sweeping)}): '
                     f'{SWEEP_PICTURES} steps each', fontsize=10)
    _save(fig, path)


SWEEP_PICTURES = 6  # postures drawn per sweeping finger


def _sweep_parts(hand: HandModel, fingers: list[int], cmap) -> _Parts:
    """Gather the hand at rest (grey) and each of ``fingers`` along its closing sweep."""
    parts = _Parts()
    moving = {n for i in fingers for n in hand.fingers[i].links}
    for s in placed_shapes(hand, hand.rest_q, np.eye(4)):
        if s.link not in moving:
            parts.add(shape_mesh(s.shape, s.pose), (0.55, 0.55, 0.6))
    for i in fingers:
        finger = hand.fingers[i]
        columns = column_configs(hand, finger)
        column = columns[len(columns) // 2]
        for k, step in enumerate(np.linspace(0, len(column) - 1, SWEEP_PICTURES).round()):
            q = hand.with_finger(hand.rest_q, finger, column[int(step)])
            alpha = 0.15 + 0.75 * k / (SWEEP_PICTURES - 1)
            for s in placed_shapes(hand, q, np.eye(4)):
                if s.link in finger.links:
                    parts.add(shape_mesh(s.shape, s.pose), (*cmap(i % 10)[:3], alpha))
    return parts


def render_meshes_image(meshes: list[tuple[trimesh.Trimesh, tuple]], title: str,
                        size: tuple[int, int] = (320, 260), elev: float = 25.0,
                        azim: float = -50.0) -> np.ndarray:
    """RGB image (height x width x 3, uint8) of coloured meshes (world frame), titled.

    For pictures assembled by the caller (the pick phases' strip, picking/strip.py).
    """
    fig = _figure(size)
    parts = _Parts()
    for mesh, rgba in meshes:
        parts.add(mesh, rgba)
    ax = fig.add_subplot(1, 1, 1, projection='3d')
    parts.draw(ax, elev, azim)
    ax.set_title(title, fontsize=10)
    fig.subplots_adjust(left=0, right=1, bottom=0, top=0.92)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[:, :, :3].copy()
