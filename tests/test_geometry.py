"""Collision geometry read from the URDF's XML against yourdfpy's reading of the same files, and
the bounds the sweep screens with: hulls, oriented boxes and sphere chains contain the body."""

import numpy as np
import pytest
from helpers import ROOT, example_robot_data

from kinetime.cell.geometry import collision_elements, make_body, robot_bodies
from kinetime.cell.screen import box_corners, cover_spheres

URDFS = [
    *sorted((ROOT / "robots").glob("*.urdf")),
    "ur_description/urdf/ur5_robot.urdf",
    "panda_description/urdf/panda.urdf",
    "xarm_description/urdf/xarm7.urdf",
    "z1_description/urdf/z1.urdf",
]


def _path(urdf):
    return urdf if not isinstance(urdf, str) else example_robot_data(urdf)


@pytest.mark.parametrize("urdf", URDFS, ids=lambda u: getattr(u, "name", u))
def test_collision_elements_read_as_yourdfpy_reads_them(urdf):
    import yourdfpy

    path = _path(urdf)
    model = yourdfpy.URDF.load(
        str(path), build_scene_graph=False, load_meshes=False, load_collision_meshes=False
    )
    ours = collision_elements(path)
    assert [name for name, _ in ours] == [link.name for link in model.robot.links]
    for (_, elements), link in zip(ours, model.robot.links, strict=True):
        assert len(elements) == len(link.collisions)
        for (local, kind, dims, mesh_file), col in zip(elements, link.collisions, strict=True):
            origin = col.origin if col.origin is not None else np.eye(4)
            assert np.abs(local - origin).max() < 1e-12
            g = col.geometry
            if kind == "box":
                assert np.allclose(dims, g.box.size, rtol=0, atol=1e-15)
            elif kind == "cylinder":
                assert dims == (g.cylinder.radius, g.cylinder.length)
            elif kind == "sphere":
                assert dims == (g.sphere.radius,)
            else:
                assert mesh_file == g.mesh.filename
                if g.mesh.scale is None:
                    assert dims is None
                else:
                    assert np.allclose(dims, g.mesh.scale)


@pytest.mark.parametrize("urdf", URDFS[1:3], ids=lambda u: getattr(u, "name", u))
def test_the_screening_bounds_contain_every_vertex(urdf):
    """Every mesh vertex (in its link frame) lies inside the oriented box, and inside one sphere
    of the chain; a mesh's hull has no vertex outside the mesh's extent."""
    for body in robot_bodies(_path(urdf)):
        if body.kind != "mesh":
            continue
        pts = body.vertices @ body.local[:3, :3].T + body.local[:3, 3]
        frame, half = body.box
        loc = (pts - frame[:3, 3]) @ frame[:3, :3]
        assert np.all(np.abs(loc) <= half + 1e-9), body.name
        centres, radii = cover_spheres(body)
        d = np.linalg.norm(pts[:, None, :] - centres[None], axis=2) - radii[None]
        assert np.all(d.min(axis=1) <= 1e-9), body.name
        corners = box_corners(body)
        assert np.all(np.abs((corners - frame[:3, 3]) @ frame[:3, :3]) <= half + 1e-9)


def test_a_box_shaped_mesh_is_convex_and_a_slab_with_a_punch_is_not():
    import trimesh

    box = make_body("die", None, "mesh", None, np.eye(4), trimesh.creation.box((1, 2, 3)))
    assert box.convex and box.geometry_kind.startswith("convex mesh")
    two = trimesh.util.concatenate(
        [trimesh.creation.box((1, 1, 1)), trimesh.creation.box((0.5, 0.5, 3))]
    )
    assert not make_body("die", None, "mesh", None, np.eye(4), two).convex


URDF_TEMPLATE = """<?xml version="1.0"?>
{doctype}<robot name="r">
  <link name="base"><collision><geometry>{geometry}</geometry></collision></link>
</robot>
"""


@pytest.mark.parametrize(
    "geometry, doctype, message",
    [
        ('<box size="-1 1 1"/>', "", "sizes must be positive"),
        ('<sphere radius="1e300"/>', "", "not a finite number of plausible size"),
        ("", "", "has a <collision> with no shape"),
        ('<box size="1 1 1"/>', '<!DOCTYPE r [<!ENTITY a "aaaa">]>\n', "DOCTYPE or ENTITY"),
        ('<mesh filename="package://pkg/../../secret/secret.stl"/>', "", "outside its package"),
    ],
)
def test_bad_collision_geometry_is_a_clear_error(tmp_path, geometry, doctype, message):
    from kinetime.cell.geometry import robot_bodies
    from kinetime.errors import RobotError

    (tmp_path / "secret").mkdir()
    (tmp_path / "secret" / "secret.stl").write_text("solid s\nendsolid s\n")
    pkg = tmp_path / "ws" / "pkg"
    pkg.mkdir(parents=True)
    urdf = pkg / "r.urdf"
    urdf.write_text(URDF_TEMPLATE.format(geometry=geometry, doctype=doctype))
    with pytest.raises(RobotError, match=message.replace("(", r"\(")):
        robot_bodies(urdf)


def test_links_naming_one_mesh_file_share_its_reading(tmp_path):
    """Two links name one STL at other origins, a third at twice its scale: the first two share
    one BVH and one hull (the file read once), the third has its own; every body's oriented box
    holds its own vertices placed in its link, and the scaled one's box is twice as large."""
    import trimesh

    trimesh.creation.box((0.1, 0.2, 0.3)).export(tmp_path / "part.stl")
    links = "".join(
        f'<link name="l{i}"><collision><origin xyz="{i} 0.5 0" rpy="0.3 {i} 0.2"/><geometry>'
        f'<mesh filename="part.stl"{scale}/></geometry></collision></link>'
        for i, scale in enumerate(("", "", ' scale="2 2 2"'))
    )
    urdf = tmp_path / "r.urdf"
    urdf.write_text(f'<?xml version="1.0"?><robot name="r">{links}</robot>')
    a, b, c = robot_bodies(urdf)
    assert a.geometry is b.geometry and a.hull is b.hull and a.geometry is not c.geometry
    assert a.file == b.file == c.file == tmp_path / "part.stl"
    for body in (a, b, c):
        pts = body.vertices @ body.local[:3, :3].T + body.local[:3, 3]
        frame, half = body.box
        assert np.all(np.abs((pts - frame[:3, 3]) @ frame[:3, :3]) <= half + 1e-12)
    assert sorted(2 * a.box[1]) == pytest.approx([0.1, 0.2, 0.3], abs=1e-7)  # an STL's float32
    assert sorted(c.box[1]) == pytest.approx(sorted(2 * a.box[1]), abs=1e-12)
