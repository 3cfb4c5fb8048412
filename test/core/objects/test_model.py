"""Object model: formats, samples on the surface, bad meshes, size limits, flat patches."""
import numpy as np
import pytest
import trimesh

from grasp_planner_ros.core.base.errors import PlannerInputError
from grasp_planner_ros.core.objects.model import load_mesh, load_object
from grasp_planner_ros.core.objects.sharp_edges import sharp_edges


@pytest.mark.parametrize('ext', ['stl', 'obj', 'ply', 'off', 'glb', 'dae'])
def test_formats_load_with_scale(tmp_path, ext):
    path = tmp_path / f'box.{ext}'
    trimesh.creation.box((50.0, 40.0, 30.0)).export(path)
    mesh = load_mesh(path, 0.001)
    np.testing.assert_allclose(sorted(mesh.extents), [0.03, 0.04, 0.05], atol=1e-9)


def test_textured_obj_loads(tmp_path):
    from PIL import Image
    mesh = trimesh.creation.box((0.05, 0.05, 0.05))
    uv = np.random.default_rng(0).random((len(mesh.vertices), 2))
    mesh.visual = trimesh.visual.TextureVisuals(uv=uv, image=Image.new('RGB', (8, 8)))
    mesh.export(tmp_path / 'tex.obj')
    assert (tmp_path / 'material.png').exists() or list(tmp_path.glob('*.png'))
    assert len(load_mesh(tmp_path / 'tex.obj').faces) == 12


def test_samples_lie_on_surface_with_barycentric(shared_objects):
    obj = load_object(shared_objects / 'horse.off', sample_step=0.004)
    s = obj.samples
    tri = obj.mesh.triangles[s.faces]
    rebuilt = np.einsum('ij,ijk->ik', s.barycentric, tri)
    np.testing.assert_allclose(rebuilt, s.points, atol=1e-9)
    assert len(s.points) > 1000
    spacing = obj.tree(0.013).query(obj.tree(0.013).data, k=2)[0][:, 1]
    assert np.median(spacing) < 0.008
    assert np.all((s.curvature_score >= 0) & (s.curvature_score <= 1))


def test_open_mesh_normals_point_outward(shared_objects):
    mesh = load_mesh(shared_objects / 'bottle.off', 0.001)
    assert not mesh.is_watertight
    out = np.einsum('ij,ij->i', mesh.face_normals, mesh.triangles_center - mesh.centroid)
    assert np.sum(out * mesh.area_faces) > 0


@pytest.mark.parametrize('content,message', [
    ('OFF\n0 0 0\n', 'no triangles'),
    ('OFF\n3 1 0\n0 0 0\n1 0 0\nnan 1 0\n3 0 1 2\n', 'NaN'),
    ('OFF\n3 1 0\n0 0 0\n1 0 0\n2 0 0\n3 0 1 2\n', 'degenerate'),
    ('this is not a mesh', 'cannot read mesh'),
])
def test_bad_meshes(tmp_path, content, message):
    path = tmp_path / 'bad.off'
    path.write_text(content)
    with pytest.raises(PlannerInputError) as err:
        load_mesh(path)
    assert message in str(err.value) and str(path) in str(err.value)


def test_missing_mesh_and_bad_scale(tmp_path):
    with pytest.raises(PlannerInputError, match='not found'):
        load_mesh(tmp_path / 'none.stl')
    trimesh.creation.box().export(tmp_path / 'b.stl')
    for scale in (0.0, -1.0, float('nan')):
        with pytest.raises(PlannerInputError, match='scale'):
            load_mesh(tmp_path / 'b.stl', scale)


def test_huge_surface_is_refused(tmp_path):
    trimesh.creation.box((100.0, 100.0, 100.0)).export(tmp_path / 'big.stl')
    with pytest.raises(PlannerInputError, match='millimetres'):
        load_object(tmp_path / 'big.stl', sample_step=0.004)


def test_duplicate_faces_are_dropped_and_edges_stay_sharp(tmp_path):
    box = trimesh.creation.box((0.1, 0.1, 0.1))
    doubled = trimesh.Trimesh(box.vertices, np.vstack([box.faces, box.faces[:5]]),
                              process=False)
    doubled.export(tmp_path / 'doubled.ply')
    mesh = load_mesh(tmp_path / 'doubled.ply')
    assert len(mesh.faces) == 12 and mesh.is_watertight
    edges = sharp_edges(mesh, 80.0)
    assert np.isclose(np.linalg.norm(edges[:, 1] - edges[:, 0], axis=1).sum(), 12 * 0.1)


def test_mesh_size_limits_name_the_file(tmp_path):
    path = tmp_path / 'sphere.stl'
    trimesh.creation.icosphere(subdivisions=3).export(path)  # 1280 triangles
    with pytest.raises(PlannerInputError, match='1280 triangles, over the limit of 1000'):
        load_mesh(path, max_faces=1000)
    with pytest.raises(PlannerInputError, match=r'bytes, over the limit of 1000 bytes') as err:
        load_mesh(path, max_bytes=1000)
    assert str(path) in str(err.value)
    assert len(load_mesh(path, max_faces=1280).faces) == 1280


def test_mesh_limits_bind_every_computation_not_only_the_node_start(tmp_path):
    """plan() loads the mesh with the limits it is given, not the module's defaults."""
    from grasp_planner_ros.core.search.planner import PlannerParams, plan
    path = tmp_path / 'sphere.stl'
    trimesh.creation.icosphere(subdivisions=3, radius=0.04).export(path)
    with pytest.raises(PlannerInputError, match='over the limit of 1000'):
        plan('sah_right', path, 1.0, PlannerParams(positions=2, orientations=2),
             mesh_limits=(1000, 10 ** 9))
    with pytest.raises(PlannerInputError, match='over the limit of 1000 bytes'):
        plan('sah_right', path, 1.0, PlannerParams(positions=2, orientations=2),
             mesh_limits=(10 ** 6, 1000))


def test_flat_patches_are_planes_up_to_a_crease(tmp_path):
    """A can's flat caps are flat up to the rim; its faceted side and a studded plate are not."""
    path = tmp_path / 'can.stl'
    trimesh.creation.cylinder(0.03, 0.08, sections=32).export(path)
    obj = load_object(path, sample_step=0.003)
    s = obj.samples
    flat = obj.flat_patches(0.013)
    near = s.sharp_distance < 0.013
    cap = np.abs(np.abs(s.normals[:, 2]) - 1.0) < 1e-9
    assert near[cap].sum() > 50 and near[~cap].sum() > 50
    assert flat[near & cap].all()  # a cap is one plane within 13 mm of every point
    assert not flat[~cap].any()  # side strips 11 degrees apart: tessellated curve
    assert not flat[~near].any()  # only the samples the rule asks about
    path = tmp_path / 'studded.stl'
    trimesh.util.concatenate([
        trimesh.creation.box((0.08, 0.08, 0.01)),
        trimesh.creation.cylinder(0.008, 0.004, transform=trimesh.transformations.
                                  translation_matrix([0.0, 0.0, 0.007]))]).export(path)
    obj = load_object(path, sample_step=0.003)
    s, flat = obj.samples, obj.flat_patches(0.013)
    top = (np.abs(s.points[:, 2] - 0.005) < 1e-6) & (s.normals[:, 2] > 0.99)
    by_stud = top & (np.linalg.norm(s.points[:, :2], axis=1) < 0.008 + 0.012)
    assert by_stud.sum() > 10 and not flat[by_stud].any()  # the stud's top is 4 mm higher
