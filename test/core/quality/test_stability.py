"""Force closure LP on grasps whose answer is known."""
import numpy as np

from grasp_planner_ros.core.quality.stability import (force_closure_margin, is_force_closure,
                                                      lift_capacity, primitive_wrenches)

C = np.zeros(3)


def test_three_contacts_on_a_sphere_equator():
    a = np.radians([0, 120, 240])
    p = np.stack([np.cos(a), np.sin(a), 0 * a], 1)
    assert is_force_closure(p, p, 0.5, C, 1.0)


def test_antipodal_pair_cannot_resist_torsion():
    p = np.array([[1.0, 0, 0], [-1.0, 0, 0]])
    assert not is_force_closure(p, p, 0.5, C, 1.0)


def test_contacts_on_one_side_are_not_closure():
    a = np.radians([0, 30, 60])
    p = np.stack([np.cos(a), np.sin(a), 0 * a], 1)
    assert not is_force_closure(p, p, 0.5, C, 1.0)


def test_friction_matters_for_a_pinch():
    p = np.array([[0.03, 0.02, 0], [0.03, -0.02, 0], [-0.03, 0, 0.0]])
    n = np.array([[1.0, 0, 0], [1.0, 0, 0], [-1.0, 0, 0]])
    assert is_force_closure(p, n, 0.5, C, 0.05)
    assert not is_force_closure(p, n, 0.0, C, 0.05)
    assert force_closure_margin(primitive_wrenches(p, n, 0.1, C, 0.05)) > 1e-4


def test_wrench_shape_and_rank_deficiency():
    p = np.array([[0.0, 0, 1.0]])
    w = primitive_wrenches(p, p, 0.5, C, 1.0, edges=6)
    assert w.shape == (6, 6)
    assert force_closure_margin(w) == 0.0


def _lp_margin(w):
    """The LP of the module doc, written out here without any screen."""
    from scipy.optimize import linprog
    n = w.shape[1]
    res = linprog(np.r_[np.zeros(n), -1.0], A_ub=np.hstack([-np.eye(n), np.ones((n, 1))]),
                  b_ub=np.zeros(n), A_eq=np.vstack([np.hstack([w, np.zeros((6, 1))]),
                                                    np.r_[np.ones(n), 0.0]]),
                  b_eq=np.r_[np.zeros(6), 1.0], bounds=[(0, None)] * n + [(None, None)])
    return -res.fun if res.status == 0 else 0.0


def test_screen_agrees_with_the_plain_lp():
    """On random 3-4 contact grasps the screen rejects only grasps the plain LP rejects,
    its bound never exceeds the LP's margin, and the answers agree."""
    from grasp_planner_ros.core.quality.stability import closure_bound
    rng = np.random.default_rng(11)
    rejected = closed = certified = 0
    for _ in range(400):
        k = int(rng.integers(3, 5))
        p = rng.normal(size=(k, 3))
        p /= np.linalg.norm(p, axis=1, keepdims=True)
        n = p + rng.normal(scale=0.4, size=(k, 3))
        w = primitive_wrenches(p, n, 0.5, C, 1.0)
        margin = _lp_margin(w)
        closed += margin > 1e-4
        possible, bound = closure_bound(w)
        if not possible:
            rejected += 1
            assert margin < 1e-9
        assert bound <= margin + 1e-9
        certified += bound > 1e-4
        assert (force_closure_margin(w) > 1e-4) == (margin > 1e-4)
        assert is_force_closure(p, n, 0.5, C, 1.0) is bool(margin > 1e-4)
    assert rejected > 50 and closed > 50 and certified > 0.8 * closed


def _peak_scipy(p, n, mu, length, edges=8):
    """peak_contact_force's LP written out for scipy's linprog (its own HiGHS set-up)."""
    from scipy.optimize import linprog

    from grasp_planner_ros.core.quality.stability import LOADS
    w = primitive_wrenches(p, n, mu, C, length, edges)
    m, k, contacts = w.shape[1], len(LOADS), len(p)
    a_eq = np.zeros((6 * k, k * m + 1))
    b_eq = np.zeros(6 * k)
    a_ub = np.zeros((k * contacts, k * m + 1))
    for i, load in enumerate(LOADS):
        a_eq[6 * i:6 * i + 6, i * m:(i + 1) * m] = w
        b_eq[6 * i:6 * i + 3] = -load
        for j in range(contacts):
            a_ub[i * contacts + j, i * m + j * edges:i * m + (j + 1) * edges] = \
                1.0 / np.sqrt(1.0 + mu * mu)
    a_ub[:, -1] = -1.0
    res = linprog(np.r_[np.zeros(k * m), 1.0], A_ub=a_ub, b_ub=np.zeros(k * contacts),
                  A_eq=a_eq, b_eq=b_eq, bounds=[(0, None)] * (k * m + 1))
    return res.fun if res.status == 0 else np.inf


def test_peak_force_matches_scipy_linprog():
    """The highspy LP (lp.py) gives scipy's optimum, finite or not, on random grasps."""
    from grasp_planner_ros.core.quality.stability import peak_contact_force
    rng = np.random.default_rng(5)
    finite = 0
    for _ in range(150):
        k = int(rng.integers(3, 6))
        p = rng.normal(size=(k, 3))
        p /= np.linalg.norm(p, axis=1, keepdims=True)
        n = p + rng.normal(scale=0.2, size=(k, 3))
        ours, theirs = peak_contact_force(p, n, 0.5, C, 1.0), _peak_scipy(p, n, 0.5, 1.0)
        if np.isinf(theirs):
            assert np.isinf(ours)
        else:
            finite += 1
            assert abs(ours - theirs) <= 1e-7 * theirs
    assert finite > 50


UP = np.array([0.0, 0.0, 1.0])


def _ring(elevation_deg: float, count: int = 3) -> np.ndarray:
    """Unit-sphere points (= outward normals) at one elevation, evenly around."""
    a = np.radians(np.arange(count) * 360.0 / count)
    e = np.radians(elevation_deg)
    return np.stack([np.cos(a) * np.cos(e), np.sin(a) * np.cos(e), np.full(count, np.sin(e))], 1)


def test_lift_capacity_of_a_pinch_at_the_equator_is_its_friction():
    """Two contacts of 1 N at the equator carry at most mu N each upwards (a cone edge
    points up: the linearisation is exact there)."""
    p = np.array([[1.0, 0, 0], [-1.0, 0, 0]])
    assert np.isclose(lift_capacity(p, p, 0.5, C, UP), 1.0)
    assert np.isclose(lift_capacity(p, p, 0.3, C, UP), 0.6)


def test_lift_capacity_grows_below_the_widest_section_and_vanishes_on_top():
    """Three contacts on a sphere: under the equator they cradle it (normal force helps),
    over it they press it down (only friction helps, less than the push), on its top
    they cannot carry it at all."""
    mu = 0.5
    below, equator, above = (lift_capacity(_ring(e), _ring(e), mu, C, UP) for e in (-30, 0, 30))
    assert below > equator > above
    # Analytic for a symmetric ring at elevation e, normal force 1 N and friction up at mu:
    # each contact carries mu cos(e) - sin(e) N upwards (for e = 30 deg: 0.433 - 0.5 < 0,
    # so friction cannot even cancel the push: nothing carried).
    assert np.isclose(below, 3 * (mu * np.cos(np.radians(30)) + np.sin(np.radians(30))),
                      rtol=0.05)
    assert above == 0.0
    top = np.array([[0.0, 0, 1.0], [0.3, 0, 0.95], [-0.3, 0, 0.95]])
    assert lift_capacity(top, top / np.linalg.norm(top, axis=1, keepdims=True), mu, C, UP) == 0.0
