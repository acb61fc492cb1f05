"""A mesh's flatness test (thin_offset) on large and tiny point sets."""

from __future__ import annotations

import numpy as np

from kinetime.cell.mesh import THIN, thin_offset


def test_a_large_flat_point_set_is_thickened_along_its_normal_only():
    # 30,000 points on the plane z = x + 0.5 y: the full SVD would make a 30,000^2 matrix (7 GB)
    rng = np.random.default_rng(3)
    xy = rng.uniform(-0.2, 0.2, size=(30_000, 2))
    points = np.column_stack([xy, xy[:, 0] + 0.5 * xy[:, 1]])
    offsets = thin_offset(points)
    normal = np.array([1.0, 0.5, -1.0]) / 1.5  # |(1, 0.5, -1)| = 1.5
    assert offsets.shape == (2, 3)
    t = THIN * 1.0  # the set is under 0.9 m across: THIN m
    np.testing.assert_allclose(np.sort(offsets @ normal), [-t, t], rtol=1e-9)
    in_plane = offsets - np.outer(offsets @ normal, normal)
    np.testing.assert_allclose(in_plane, 0.0, atol=1e-15)


def test_a_full_point_set_needs_no_offset_and_two_points_get_all_three_directions():
    corners = np.array([[x, y, z] for x in (0, 1) for y in (0, 2) for z in (0, 3)], float)
    assert thin_offset(corners) is None
    # two points (a segment along x): thin in y and z, 4 offsets +-t in each, none along x
    offsets = thin_offset(np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0]]))
    t = THIN * 2.0
    assert offsets.shape == (4, 3)
    np.testing.assert_allclose(offsets[:, 0], 0.0, atol=1e-18)
    np.testing.assert_allclose(np.sort(np.abs(offsets[:, 1:]).ravel()), np.full(8, t), rtol=1e-9)


def test_a_mesh_s_box_holds_its_hull_and_is_near_the_smallest():
    """The oriented box a mesh's screening takes (trimesh's search over its hull's normals to
    the nearest radian): every hull point inside it, its volume within 10% of the finer
    search's (to 0.1 rad) on a tilted capsule and a tilted, stretched icosphere."""
    import trimesh

    from kinetime.cell.mesh import mesh_shape

    tilt = trimesh.transformations.euler_matrix(0.3, -0.7, 1.1)
    shapes = [trimesh.creation.capsule(height=0.4, radius=0.05, count=[24, 24])]
    shapes.append(trimesh.creation.icosphere(subdivisions=3))
    shapes[1].apply_scale([0.2, 0.08, 0.03])
    for mesh in shapes:
        mesh.apply_transform(tilt)
        shape = mesh_shape(mesh)
        frame, half = shape.box
        local = (shape.points - frame[:3, 3]) @ frame[:3, :3]
        assert np.all(np.abs(local) <= half + 1e-9)
        _, finer = trimesh.bounds.oriented_bounds(shape.points, angle_digits=1)
        assert np.prod(2 * half) <= 1.1 * np.prod(finer)
        assert np.prod(2 * half) < 0.8 * np.prod(np.ptp(shape.points, axis=0))  # not the axes'


def test_a_missing_file_in_a_package_that_is_there_says_so(tmp_path):
    """``package://pkg/meshes/x.stl``: where a package folder holds ``pkg`` but not the file,
    the error names the folder and the path to fix; where none holds ``pkg``, it asks for the
    folder that does."""
    import pytest

    from kinetime.cell.mesh import mesh_path
    from kinetime.errors import RobotError

    (tmp_path / "share" / "pkg" / "meshes").mkdir(parents=True)
    urdf = tmp_path / "r.urdf"
    with pytest.raises(RobotError) as there:
        mesh_path("package://pkg/meshes/x.stl", urdf, (tmp_path / "share",))
    expected = f"package 'pkg' is {str(tmp_path / 'share' / 'pkg')!r}, which has no "
    assert expected + "'meshes/x.stl'; fix the path" in str(there.value)
    with pytest.raises(RobotError) as elsewhere:
        mesh_path("package://other/x.stl", urdf, (tmp_path / "share",))
    assert "with the folder that holds package 'other'" in str(elsewhere.value)


def test_a_mesh_file_with_no_triangles_is_refused_with_its_fix(tmp_path):
    import pytest

    from kinetime.cell.mesh import load_mesh
    from kinetime.errors import ConfigError

    for name, data in (("zero.stl", b""), ("empty.stl", b"solid x\nendsolid x\n")):
        (tmp_path / name).write_bytes(data)
        with pytest.raises(ConfigError) as refused:
            load_mesh(tmp_path / name, source="cell.toml")
        assert "has no triangles: the file is empty or holds no triangle mesh" in str(refused.value)
        assert "export the mesh again" in str(refused.value)
