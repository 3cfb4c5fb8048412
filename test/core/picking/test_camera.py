"""The simulated depth camera: points on the surfaces, the published noise, edge dropout."""
import mujoco
import numpy as np
import pytest

from grasp_planner_ros.core.picking.camera import DepthCamera, look_at

SCENE = """<mujoco><worldbody>
<geom type="box" size="0.6 0.6 0.02" pos="0.5 0 -0.02"/>
<geom type="box" size="0.03 0.025 0.04" pos="0.5 0 0.04"/>
</worldbody></mujoco>"""
HALF = np.array([0.03, 0.025, 0.04])
CENTRE = np.array([0.5, 0.0, 0.04])


def camera(distance=0.7, tilt=50.0, **kw) -> DepthCamera:
    t = np.deg2rad(tilt)
    eye = np.array([0.5 - distance * np.cos(t), 0.0, distance * np.sin(t)])
    return DepthCamera(look_at(eye, CENTRE), width=160, height=120, **kw)


def box_distance(points: np.ndarray) -> np.ndarray:
    """Unsigned distance (m) to the box's surface or the table top, whichever is nearer."""
    q = np.abs(points - CENTRE) - HALF
    box = np.abs(np.linalg.norm(np.maximum(q, 0), axis=1) + np.minimum(q.max(axis=1), 0))
    return np.minimum(box, np.abs(points[:, 2]))


@pytest.fixture(scope='module')
def scene():
    model = mujoco.MjModel.from_xml_string(SCENE)
    return model, mujoco.MjData(model)


def test_exact_points_lie_on_the_surfaces(scene):
    cloud = camera(noise=False).capture(*scene)
    assert cloud.shape == (120, 160, 3)
    points = cloud.reshape(-1, 3)
    seen = points[np.isfinite(points).all(axis=1)]
    assert len(seen) > 0.8 * len(points)
    assert np.max(box_distance(seen)) < 1e-6
    assert np.sum(seen[:, 2] > 0.01) > 200  # the box is in view


def test_depth_noise_follows_the_kinect_model(scene):
    cam = camera(distance=0.9, tilt=89.0)  # looking straight down: theta near 0 on the table
    exact = camera(distance=0.9, tilt=89.0, noise=False)
    noisy, clean = cam.capture(*scene, seed=3), exact.capture(*scene)
    both = np.isfinite(noisy).all(axis=2) & np.isfinite(clean).all(axis=2) & \
        (np.abs(clean[..., 2]) < 1e-9)  # table pixels
    error = (noisy - clean)[both] @ cam.pose[:3, 2]  # along the optical axis
    expected = 0.0012 + 0.0019 * (0.9 - 0.4) ** 2
    assert np.std(error) == pytest.approx(expected, rel=0.15)
    again = cam.capture(*scene, seed=3)
    assert np.array_equal(np.isnan(again), np.isnan(noisy))
    assert np.allclose(again[both], noisy[both])


def test_the_far_side_of_a_depth_edge_is_missing(scene):
    cloud = camera(noise=False).capture(*scene)
    missing = ~np.isfinite(cloud).all(axis=2)
    clean = camera(noise=False, edge_jump=np.inf).capture(*scene)
    dropped = missing & np.isfinite(clean).all(axis=2)
    assert dropped.sum() > 10
    # every dropped pixel is on the table beside the box's silhouette
    rows, cols = np.nonzero(dropped)
    assert np.all(np.abs(clean[rows, cols, 2]) < 1e-6)
