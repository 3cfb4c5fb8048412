"""Surface curvature of a mesh (paper 3.6.3): the ranking's curvature score per vertex.

Units: 1/m for the mean curvature, [0, 1] for the normalised score.
"""
from __future__ import annotations

import numpy as np

from ..base.lazy import lazy_module

trimesh = lazy_module('trimesh')


def vertex_mean_curvature(mesh: trimesh.Trimesh) -> np.ndarray:
    """Compute the per-vertex mean curvature |H| (1/m).

    Cotangent Laplacian over mixed Voronoi areas (Meyer, Desbrun, Schroeder,
    Barr 2003), H = |K(x)| / 2.
    """
    v, f = mesh.vertices, mesh.faces
    tri = v[f]                                        # (F,3,3)
    e = [tri[:, (i + 2) % 3] - tri[:, (i + 1) % 3] for i in range(3)]  # edge opposite i
    cot = np.empty((len(f), 3))
    for i in range(3):
        a, b = tri[:, (i + 1) % 3] - tri[:, i], tri[:, (i + 2) % 3] - tri[:, i]
        cross = np.linalg.norm(np.cross(a, b), axis=1)
        cot[:, i] = np.einsum('ij,ij->i', a, b) / np.maximum(cross, 1e-300)
    lap = np.zeros_like(v)
    area = np.zeros(len(v))
    face_area = mesh.area_faces
    obtuse = cot < 0
    for i in range(3):
        j, k = (i + 1) % 3, (i + 2) % 3
        xi, xj, xk = tri[:, i], tri[:, j], tri[:, k]
        contrib = 0.5 * (cot[:, k, None] * (xi - xj) + cot[:, j, None] * (xi - xk))
        np.add.at(lap, f[:, i], contrib)
        voronoi = (np.einsum('ij,ij->i', e[k], e[k]) * cot[:, k]
                   + np.einsum('ij,ij->i', e[j], e[j]) * cot[:, j]) / 8.0
        mixed = np.where(obtuse.any(axis=1),
                         np.where(obtuse[:, i], face_area / 2, face_area / 4), voronoi)
        np.add.at(area, f[:, i], mixed)
    return np.linalg.norm(lap, axis=1) / np.maximum(area, 1e-300) / 2.0


def normalised_curvature(curvature: np.ndarray) -> np.ndarray:
    """Map curvature to [0, 1] over the mesh.

    Min-max after clipping the top 1 percent (a few near-degenerate vertices
    would otherwise squash every other value to 0).
    """
    hi = float(np.percentile(curvature, 99))
    lo = float(curvature.min())
    if hi - lo <= 0:
        return np.zeros_like(curvature)
    return np.clip((curvature - lo) / (hi - lo), 0.0, 1.0)
