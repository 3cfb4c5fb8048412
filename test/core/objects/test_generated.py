"""Generated shapes: closed solids of the stated sizes, the same for a seed, sets apart."""
import numpy as np
import pytest
import trimesh

from grasp_planner_ros.core.objects.generated import (FAMILIES, MIN_SIDE, SETS, SIZE_RANGE,
                                                      generate, write_shapes)


@pytest.mark.parametrize('seed', [0, 1, 2, 1003, 1004, 1005])
def test_every_family_gives_a_closed_solid_of_the_sizes(seed):
    shape = generate(seed)
    mesh = shape.mesh
    assert shape.family == FAMILIES[seed % 3] and shape.name == f'{shape.family}_{seed}'
    assert mesh.is_watertight and mesh.is_winding_consistent and mesh.body_count == 1
    assert mesh.volume > 0  # outward normals
    extents = np.sort(mesh.extents)
    # the longest side in range (the smoothing shrinks it by well under a millimetre)
    assert SIZE_RANGE[0] - 1e-3 <= extents[2] <= SIZE_RANGE[1] + 1e-3
    assert extents[0] >= MIN_SIDE - 1e-3
    assert np.allclose(mesh.bounds.mean(axis=0), 0.0, atol=1e-9)
    # star-shaped about its centre: a ray from it leaves the solid once (one crossing)
    rays = trimesh.creation.icosphere(2).vertices
    hits = mesh.ray.intersects_location(np.tile(shape.centre, (len(rays), 1)), rays,
                                        multiple_hits=True)[1]
    assert np.all(np.bincount(hits, minlength=len(rays)) == 1)


def test_the_same_seed_gives_the_same_mesh_and_others_differ():
    a, b, c = generate(4), generate(4), generate(7)
    assert np.array_equal(a.mesh.vertices, b.mesh.vertices)
    assert a.mesh.vertices.shape == c.mesh.vertices.shape
    assert not np.allclose(a.mesh.vertices, c.mesh.vertices)


def test_the_sets_are_apart_and_some_shapes_are_low():
    assert not set(SETS['tuning']) & set(SETS['test'])
    heights = [np.sort(generate(s).mesh.extents)[0] for s in SETS['test']]
    assert min(heights) < 0.05  # flat or low ones are in the test set


def test_written_files_read_back_and_are_left_alone(tmp_path):
    paths = write_shapes(tmp_path, (1, 2))
    assert sorted(paths) == ['blob_1', 'union_2']
    mesh = trimesh.load(paths['blob_1'], force='mesh')
    assert np.allclose(np.sort(mesh.extents), np.sort(generate(1).mesh.extents), atol=1e-6)
    stamp = paths['blob_1'].stat().st_mtime_ns
    paths['union_2'].write_bytes(b'stale')
    again = write_shapes(tmp_path, (1, 2))
    assert again['blob_1'].stat().st_mtime_ns == stamp  # same bytes: not rewritten
    assert trimesh.load(again['union_2'], force='mesh').is_watertight  # stale: rewritten
    assert not list(tmp_path.glob('*.tmp'))


@pytest.mark.parametrize('bad', [-1, 2.5, True, '3'])
def test_bad_seeds_are_named(bad):
    with pytest.raises(ValueError, match='seed'):
        generate(bad)
