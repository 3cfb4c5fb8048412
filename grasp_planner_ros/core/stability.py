"""Force closure (paper 3.6.2): point contacts with friction, as a linear program.

Each friction cone is linearised with m edges. An edge force f at contact p gives
the wrench (f, (p - c) x f / L), c the object's centre of mass and L a
characteristic length (largest vertex distance to c) that makes torques
comparable with forces. The grasp is force closure iff the wrenches positively
span R^6: rank 6 and max t s.t. W lambda = 0, sum lambda = 1, lambda_i >= t has
t* > 0 (scipy linprog, HiGHS). Before the LP, a necessary condition settles most
negatives in a fraction of its time: if some lambda > 0 has W lambda = 0, scaled so
that lambda >= 1 it gives mu = lambda - 1 >= 0 with W mu = -W 1, so a non-negative
least-squares residual of that system above round-off proves "not force closure".
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import linprog, nnls

_NNLS_RESIDUAL = 1e-7  # relative to |W 1|: far above round-off, far below any real gap


def primitive_wrenches(points: np.ndarray, normals: np.ndarray, mu: float, centre: np.ndarray,
                       length: float, edges: int = 8) -> np.ndarray:
    """6 x (n * edges) wrench matrix of the cone edges; forces push along -normal."""
    inward = -normals / np.linalg.norm(normals, axis=1, keepdims=True)       # (n,3)
    helper = np.where(np.abs(inward[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    a = np.cross(inward, helper)
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    b = np.cross(inward, a)
    ang = 2.0 * np.pi * np.arange(edges) / edges
    f = (inward[:, None, :] + mu * (np.cos(ang)[None, :, None] * a[:, None, :]
                                    + np.sin(ang)[None, :, None] * b[:, None, :]))
    f /= np.linalg.norm(f, axis=2, keepdims=True)                         # (n,m,3)
    torque = np.cross(np.broadcast_to((points - centre)[:, None, :], f.shape), f) / length
    return np.concatenate([f, torque], axis=2).reshape(-1, 6).T


def in_positive_span(wrenches: np.ndarray) -> bool:
    """Whether -W 1 is a non-negative combination of the columns (module doc).

    Necessary for force closure; with rank 6 and a strictly positive solution it is
    also sufficient, which the LP then decides with a margin.
    """
    target = -wrenches.sum(axis=1)
    residual = nnls(wrenches, target)[1]
    return bool(residual <= _NNLS_RESIDUAL * max(float(np.linalg.norm(target)), 1.0))


def force_closure_margin(wrenches: np.ndarray) -> float:
    """t* of the LP above (0 when the wrenches do not span R^6)."""
    n = wrenches.shape[1]
    if np.linalg.matrix_rank(wrenches, tol=1e-9) < 6 or not in_positive_span(wrenches):
        return 0.0
    # Variables (lambda_1..n, t); maximise t.
    c = np.zeros(n + 1)
    c[-1] = -1.0
    a_eq = np.zeros((7, n + 1))
    a_eq[:6, :n] = wrenches
    a_eq[6, :n] = 1.0
    b_eq = np.zeros(7)
    b_eq[6] = 1.0
    a_ub = np.hstack([-np.eye(n), np.ones((n, 1))])
    res = linprog(c, A_ub=a_ub, b_ub=np.zeros(n), A_eq=a_eq, b_eq=b_eq,
                  bounds=[(0, None)] * n + [(None, None)], method='highs')
    return float(-res.fun) if res.status == 0 else 0.0


def is_force_closure(points: np.ndarray, normals: np.ndarray, mu: float, centre: np.ndarray,
                     length: float, edges: int = 8, tol: float = 1e-4) -> bool:
    """Tell whether point contacts with friction form a force-closure grasp.

    Contacts at ``points`` (m) with outward ``normals``; the LP margin must exceed
    ``tol`` so that a
    grasp only marginally closed by this cone linearisation is not accepted.
    """
    if len(points) < 2:
        return False
    w = primitive_wrenches(np.asarray(points), np.asarray(normals), mu, centre, length, edges)
    return force_closure_margin(w) > tol
