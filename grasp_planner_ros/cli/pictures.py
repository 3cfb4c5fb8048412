"""Commands that draw: render, render-curvature, render-workspace, export (glTF)."""
from __future__ import annotations

import argparse
from pathlib import Path

from .arguments import (DEFAULT_CACHE, Command, chosen_ranks, list_parts, non_negative_int,
                        output_path, positive_float, positive_int)


def add_parsers(sub: argparse._SubParsersAction) -> dict[str, Command]:
    """Add render, render-curvature, render-workspace and export to ``sub``."""
    ren = sub.add_parser('render', help='PNG of the best grasps (hand, contacts, cones)')
    ren.add_argument('list', help='grasp list JSON')
    ren.add_argument('--top', type=positive_int, default=4, help='best N grasps (default 4)')
    ren.add_argument('--grasp', type=non_negative_int, help='only the grasp of this rank')
    ren.add_argument('--size', nargs=2, type=positive_int, default=[1200, 900],
                     metavar=('W', 'H'), help='picture size in pixels (default 1200 900)')
    ren.add_argument('--output', '-o', required=True, help='PNG file to write')
    cur = sub.add_parser('render-curvature', help="PNG of an object's curvature score")
    cur.add_argument('object', help='object mesh')
    cur.add_argument('--scale', type=positive_float, default=1.0, help='mesh units to metres')
    cur.add_argument('--size', nargs=2, type=positive_int, default=[900, 800],
                     metavar=('W', 'H'))
    cur.add_argument('--output', '-o', required=True, help='PNG file to write')
    wsp = sub.add_parser('render-workspace', help="PNG of a hand's finger workspace spheres")
    wsp.add_argument('hand', help="hand description YAML or shipped hand ('sah_right')")
    wsp.add_argument('--size', nargs=2, type=positive_int, default=[1000, 800],
                     metavar=('W', 'H'))
    wsp.add_argument('--cache-dir', default=str(DEFAULT_CACHE), help='cache folder')
    wsp.add_argument('--output', '-o', required=True, help='PNG file to write')
    exp = sub.add_parser('export', help='glTF binary (GLB) of a grasp: object and posed hand')
    exp.add_argument('list', help='grasp list JSON')
    exp.add_argument('--grasp', type=non_negative_int, default=0, help='rank (default 0)')
    exp.add_argument('--output', '-o', required=True, help='GLB file to write')
    return {'render': render_command, 'render-curvature': render_curvature_command,
            'render-workspace': render_workspace_command, 'export': export_command}


def render_command(args: argparse.Namespace) -> int:
    """Draw the best grasps of a list (hand, contacts, friction cones) to a PNG."""
    out = output_path(args.output, '.png')
    from ..core.pictures.render import render_grasps

    grasp_list, hand, mesh = list_parts(args.list)
    ranks = chosen_ranks(grasp_list, args.top, args.grasp)
    render_grasps(hand, grasp_list, mesh, ranks, out, tuple(args.size))
    print(f'wrote {out} ({len(ranks)} grasps)')
    return 0


def render_curvature_command(args: argparse.Namespace) -> int:
    """Draw an object's curvature score to a PNG."""
    out = output_path(args.output, '.png')
    from ..core.objects.curvature import normalised_curvature, vertex_mean_curvature
    from ..core.objects.model import load_mesh
    from ..core.pictures.render import render_curvature

    mesh = load_mesh(args.object, args.scale)
    render_curvature(mesh, normalised_curvature(vertex_mean_curvature(mesh)), out,
                     f'{Path(args.object).stem}: curvature score', tuple(args.size))
    print(f'wrote {out}')
    return 0


def render_workspace_command(args: argparse.Namespace) -> int:
    """Draw a hand's finger workspace spheres to a PNG."""
    out = output_path(args.output, '.png')
    from ..core.hand.model import load_hand
    from ..core.pictures.render import render_workspaces
    from ..core.search.models.workspace import WorkspaceParams
    from ..core.search.models.workspace_cache import load_workspaces

    hand = load_hand(args.hand)
    workspaces = load_workspaces(hand, WorkspaceParams(), Path(args.cache_dir))
    render_workspaces(hand, workspaces, out, tuple(args.size))
    print(f'wrote {out}')
    return 0


def export_command(args: argparse.Namespace) -> int:
    """Write one grasp (object and posed hand) as glTF binary."""
    out = output_path(args.output, '.glb')
    from ..core.lists.grasp_list import atomic_write_bytes
    from ..core.pictures.scene import export_glb, grasp_scene

    grasp_list, hand, mesh = list_parts(args.list)
    [rank] = chosen_ranks(grasp_list, 1, args.grasp)
    scene = grasp_scene(hand, grasp_list, rank, mesh)
    atomic_write_bytes(out, export_glb(scene))
    print(f'wrote {out} (object, {len(scene.hand)} hand shapes, {len(scene.contacts)} '
          'contacts with friction cones)')
    return 0
