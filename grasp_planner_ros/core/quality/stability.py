"""Force closure (paper 3.6.2): point contacts with friction, as a linear program.

Each friction cone is linearised with m edges. An edge force f at contact p gives
the wrench (f, (p - c) x f / L), c the object's centre of mass and L a
characteristic length (largest vertex distance to c) that makes torques
comparable with forces. The grasp is force closure iff the wrenches positively
span R^6: rank 6 and max t s.t. W lambda = 0, sum lambda = 1, lambda_i >= t has
t* > 0 (HiGHS, lp.py). A non-negative least-squares screen settles almost
every grasp in a fraction of the LP's time: if some lambda > 0 has W lambda = 0,
scaled so that lambda >= 1 it gives mu = lambda - 1 >= 0 with W mu = -W 1, so a
residual of that system above round-off proves "not force closure"; conversely a
solution mu gives the null vector 1 + mu, hence a lower bound on t*.
"""
from __future__ import annotations

import numpy as np

from ..base.lazy import lazy_module
from .lp import INF, Columns, minimise, minimise_columns

optimize = lazy_module('scipy.optimize')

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


def closure_bound(wrenches: np.ndarray) -> tuple[bool, float]:
    """Screen a wrench matrix without the LP: (closure possible, lower bound on t*).

    Not possible when the rank is below 6 or -W 1 is outside the cone of the columns
    (module doc). Otherwise lambda = 1 + mu, corrected for the NNLS residual r by at
    most |r| / sigma_min, is a strictly positive null vector, so t* >= (1 - drift) /
    (n + sum(mu) + sqrt(n) drift); the bound is 0 when that correction is too large
    to trust.
    """
    sigma = np.linalg.svd(wrenches, compute_uv=False)
    if len(sigma) < 6 or sigma[5] <= 1e-9:
        return False, 0.0
    target = -wrenches.sum(axis=1)
    mu, residual = optimize.nnls(wrenches, target)
    if residual > _NNLS_RESIDUAL * max(float(np.linalg.norm(target)), 1.0):
        return False, 0.0
    drift = residual / sigma[5]
    if drift >= 0.5:
        return True, 0.0
    n = wrenches.shape[1]
    return True, float((1.0 - drift) / (n + float(mu.sum()) + np.sqrt(n) * drift))


def force_closure_margin(wrenches: np.ndarray) -> float:
    """t* of the LP above (0 when the wrenches do not span R^6)."""
    return _lp_margin(wrenches) if closure_bound(wrenches)[0] else 0.0


def _lp_margin(wrenches: np.ndarray) -> float:
    """t* of the LP (module doc) for wrenches the screen found possibly closing."""
    n = wrenches.shape[1]
    # Variables (lambda_1..n, t); maximise t: W lambda = 0, sum lambda = 1, t - lambda <= 0.
    cost = np.zeros(n + 1)
    cost[-1] = -1.0
    rows = np.zeros((7 + n, n + 1))
    rows[:6, :n] = wrenches
    rows[6, :n] = 1.0
    rows[7:, :n] = -np.eye(n)
    rows[7:, n] = 1.0
    lower = np.r_[np.zeros(6), 1.0, np.full(n, -INF)]
    upper = np.r_[np.zeros(6), 1.0, np.zeros(n)]
    res = minimise(cost, rows, lower, upper, np.r_[np.zeros(n), -INF], np.full(n + 1, INF))
    return -res.objective if res.optimal else 0.0


def is_force_closure(points: np.ndarray, normals: np.ndarray, mu: float, centre: np.ndarray,
                     length: float, edges: int = 8, tol: float = 1e-4) -> bool:
    """Tell whether point contacts with friction form a force-closure grasp.

    Contacts at ``points`` (m) with outward ``normals``; the LP margin must exceed
    ``tol`` so that a grasp only marginally closed by this cone linearisation is not
    accepted. The LP runs only when the screen (closure_bound) cannot decide.
    """
    if len(points) < 2:
        return False
    return closes(primitive_wrenches(np.asarray(points), np.asarray(normals), mu, centre,
                                     length, edges), tol)


def closes(wrenches: np.ndarray, tol: float = 1e-4) -> bool:
    """Tell whether primitive wrenches (6 x n) are force closure with a margin over ``tol``."""
    possible, bound = closure_bound(wrenches)
    if not possible:
        return False
    return bool(bound > tol or _lp_margin(wrenches) > tol)


LOADS = np.vstack([np.eye(3), -np.eye(3)])  # unit forces at the centre: +-x, +-y, +-z


def peak_contact_force(points: np.ndarray, normals: np.ndarray, mu: float,
                       centre: np.ndarray, length: float, edges: int = 8) -> float:
    """Smallest peak normal contact force (N) that resists each 1 N load of LOADS.

    For each unit force at ``centre`` (the object frame's +-x, +-y, +-z) the contact
    forces (inside the linearised cones) must cancel it; one LP minimises the largest
    normal force any contact needs over the six. The physics check pushes along the same
    six directions, so this is the grasp's robustness in the terms the simulator tests:
    a grasp needing 1.5 N per newton of load holds with modest squeezing, one needing
    50 N does not. inf when some load cannot be resisted.
    """
    w = primitive_wrenches(np.asarray(points), np.asarray(normals), mu, centre, length, edges)
    return peak_force_of(w, len(points), mu)


def peak_force_of(w: np.ndarray, contacts: int, mu: float) -> float:
    """peak_contact_force from the primitive wrenches (6 x contacts * edges, by contact)."""
    n, k = w.shape[1], len(LOADS)
    edges = n // contacts
    normal_of_edge = 1.0 / np.sqrt(1.0 + mu * mu)  # normal component of a unit edge force
    # Variables: lambda (k blocks of n edge magnitudes), then s; minimise s. Rows: the
    # k wrench balances (W lambda_i = -load_i), then each contact's normal force per
    # load at most s. Built by columns: column i * n + c (edge c % edges of contact
    # c // edges under load i) holds w[:, c] in rows 6 i .. 6 i + 5 and normal_of_edge
    # in row 6 k + i * contacts + c // edges; column s holds -1 in each force row.
    wrench_rows = np.broadcast_to(6 * np.arange(k)[:, None, None] + np.arange(6), (k, n, 6))
    force_row = 6 * k + np.arange(k)[:, None] * contacts + np.arange(n) // edges
    index = np.concatenate([wrench_rows, force_row[:, :, None]], axis=2).ravel()
    value = np.concatenate([np.broadcast_to(w.T, (k, n, 6)),
                            np.full((k, n, 1), normal_of_edge)], axis=2).ravel()
    columns = Columns(np.r_[np.arange(0, 7 * k * n + 1, 7), 7 * k * n + k * contacts],
                      np.r_[index, 6 * k + np.arange(k * contacts)],
                      np.r_[value, np.full(k * contacts, -1.0)], 6 * k + k * contacts)
    cost = np.zeros(k * n + 1)
    cost[-1] = 1.0
    balance = np.zeros(6 * k)
    balance.reshape(k, 6)[:, :3] = -LOADS
    res = minimise_columns(cost, columns, np.r_[balance, np.full(k * contacts, -INF)],
                           np.r_[balance, np.zeros(k * contacts)], np.zeros(k * n + 1),
                           np.full(k * n + 1, INF))
    return res.objective if res.optimal else float('inf')


def lift_capacity(points: np.ndarray, normals: np.ndarray, mu: float, centre: np.ndarray,
                  up: np.ndarray, edges: int = 8) -> float:
    """Largest force (N) along ``up`` the contacts can exert, per newton of normal force.

    The contact forces (inside the linearised cones) must add up to a force along
    ``up`` (unit, object frame) alone, with no torque about ``centre`` (the centre of
    mass, m), each contact's normal force at most 1 N; the LP maximises that force.
    What carries an object's weight off a table in the resting pose whose table normal
    is ``up``: contacts that press down on it from above carry little (a lump pinched
    on its upper slopes stays on the table when lifted), contacts under its widest
    section carry the most. 0 when no such forces exist.
    """
    w = primitive_wrenches(np.asarray(points, float), np.asarray(normals, float), mu,
                           np.asarray(centre, float), 1.0, edges)
    n, contacts = w.shape[1], len(points)
    normal_of_edge = 1.0 / np.sqrt(1.0 + mu * mu)  # normal component of a unit edge force
    # Variables (lambda_1..n, s); maximise s: W lambda - s (up, 0) = 0, normal forces <= 1.
    rows = np.zeros((6 + contacts, n + 1))
    rows[:6, :n] = w
    rows[:3, n] = -np.asarray(up, float) / np.linalg.norm(up)
    rows[6 + np.arange(n) // edges, np.arange(n)] = normal_of_edge
    cost = np.zeros(n + 1)
    cost[-1] = -1.0
    res = minimise(cost, rows, np.r_[np.zeros(6), np.full(contacts, -INF)],
                   np.r_[np.zeros(6), np.ones(contacts)], np.zeros(n + 1), np.full(n + 1, INF))
    return max(0.0, -res.objective) if res.optimal else 0.0
