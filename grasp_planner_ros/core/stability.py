"""Force closure (paper 3.6.2): point contacts with friction, as a linear program.

Each friction cone is linearised with m edges. An edge force f at contact p gives
the wrench (f, (p - c) x f / L), c the object's centre of mass and L a
characteristic length (largest vertex distance to c) that makes torques
comparable with forces. The grasp is force closure iff the wrenches positively
span R^6: rank 6 and max t s.t. W lambda = 0, sum lambda = 1, lambda_i >= t has
t* > 0 (scipy linprog, HiGHS).
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import linprog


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


def force_closure_margin(wrenches: np.ndarray) -> float:
    """t* of the LP above (0 when the wrenches do not span R^6)."""
    n = wrenches.shape[1]
    if np.linalg.matrix_rank(wrenches, tol=1e-9) < 6:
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
