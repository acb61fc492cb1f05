"""Collision geometry as coal objects: a URDF's collision elements and the dies.

Each :class:`Body` is one collision element: a coal shape (boxes, cylinders, spheres) or a BVH
mesh (meshes read with trimesh), its fixed transform in its link's frame, a bounding sphere and
an oriented bounding box for the sweep's screening, and the points of its hull. A mesh also
carries its convex hull as a ``coal.Convex`` (exact distances by GJK; a lower bound of the mesh's
distance, equal to it where the mesh is convex) and whether it is convex.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import RobotError, short
from ..reading import MAX_MAGNITUDE
from ..robot.model import package_search_dirs
from ..robot.urdf import UrdfDocument, read_urdf
from .mesh import MeshShape, load_mesh, mesh_path, mesh_shape
from .model import MAX_SIZE, Solid

#: The most collision elements of one URDF: each is a body that standard II sweeps against
#: every other body over the whole line period.
MAX_COLLISION_ELEMENTS = 256


@dataclass(frozen=True)
class Body:
    """One collision element.

    Attributes:
        name: "link" for a robot's element (with a suffix when a link has several), or the
            die's name ("press-1.lower_die").
        link: the URDF link it moves with, or None for a die.
        kind: "box", "cylinder", "sphere" or "mesh".
        geometry: the coal collision geometry.
        local: 4x4 transform of the geometry in the link (or placement) frame.
        center: bounding sphere centre in the link frame [m], shape (3,).
        radius: bounding sphere radius [m].
        points: points on the hull in the link frame [m], shape (m, 3).
        size: box edge lengths [m] (boxes only), for exact screening.
        vertices: a mesh's vertices in its geometry frame [m], (m, 3) (meshes only).
        faces: a mesh's triangles, (k, 3) (meshes only).
        dims: a primitive's dimensions: box size, (radius, length), (radius,) [m].
        hull: a mesh's convex hull as a ``coal.Convex`` in the geometry frame (None otherwise).
        convex: the geometry is convex (primitives; a mesh equal to its hull).
        box: an oriented bounding box of the body in the link frame: its frame (4, 4) and half
            extents (3,) [m].
        file: a mesh's file (None for a primitive or a mesh made in code).
    """

    name: str
    link: str | None
    kind: str
    geometry: object = field(repr=False)
    local: np.ndarray = field(repr=False)
    center: np.ndarray = field(repr=False)
    radius: float = 0.0
    points: np.ndarray = field(repr=False, default=None)
    size: np.ndarray | None = field(repr=False, default=None)
    vertices: np.ndarray | None = field(repr=False, default=None)
    faces: np.ndarray | None = field(repr=False, default=None)
    dims: tuple | None = None
    hull: object = field(repr=False, default=None)
    convex: bool = True
    box: tuple[np.ndarray, np.ndarray] | None = field(repr=False, default=None)
    file: Path | None = None

    @property
    def geometry_kind(self) -> str:
        """What the sweep measures this body with: the primitive, the convex mesh's hull, or
        the hull with the exact mesh near contact."""
        if self.kind != "mesh":
            return self.kind
        n = len(self.faces)
        return f"convex mesh ({n} triangles)" if self.convex else f"hull + mesh ({n} triangles)"


def _box_corners(size) -> np.ndarray:
    s = 0.5 * np.asarray(size, dtype=float)
    return np.array(
        [[x, y, z] for x in (-s[0], s[0]) for y in (-s[1], s[1]) for z in (-s[2], s[2])]
    )


def _cylinder_points(radius: float, length: float, count: int = 12) -> np.ndarray:
    a = np.linspace(0, 2 * np.pi, count, endpoint=False)
    ring = np.column_stack([radius * np.cos(a), radius * np.sin(a), np.zeros(count)])
    return np.vstack([ring + [0, 0, 0.5 * length], ring - [0, 0, 0.5 * length]])


def _sphere_points(radius: float) -> np.ndarray:
    return radius * np.vstack([np.eye(3), -np.eye(3)])


def _transform(points: np.ndarray, tf: np.ndarray) -> np.ndarray:
    return points @ tf[:3, :3].T + tf[:3, 3]


def make_body(name, link, kind, dims, local, mesh=None) -> Body:
    """Build a body from a primitive (``dims``: box size, (radius, length), (radius,)) or a
    mesh (a trimesh mesh, or a :class:`MeshShape` several bodies share), at ``local`` in its
    frame."""
    import coal

    local = np.asarray(local, dtype=float)
    size = vertices = faces = hull = shape = None
    convex = True
    if kind == "box":
        geometry = coal.Box(*(float(v) for v in dims))
        pts = _box_corners(dims)
        size = np.asarray(dims, dtype=float)
    elif kind == "cylinder":
        geometry = coal.Cylinder(float(dims[0]), float(dims[1]))
        pts = _cylinder_points(dims[0], dims[1])
    elif kind == "sphere":
        geometry = coal.Sphere(float(dims[0]))
        pts = _sphere_points(dims[0])
    elif kind == "mesh":
        shape = mesh if isinstance(mesh, MeshShape) else mesh_shape(mesh)
        geometry, hull, convex, pts = shape.geometry, shape.hull, shape.convex, shape.points
        vertices, faces = shape.vertices, shape.faces
    else:  # pragma: no cover - callers pass known kinds
        raise ValueError(kind)
    pts_link = _transform(pts, local)
    lo, hi = pts_link.min(axis=0), pts_link.max(axis=0)
    center = 0.5 * (lo + hi)
    if kind == "sphere":
        center, radius = local[:3, 3].copy(), float(dims[0])
    elif kind == "cylinder":
        center = local[:3, 3].copy()
        radius = float(np.hypot(dims[0], 0.5 * dims[1]))
    else:
        radius = float(np.linalg.norm(pts_link - center, axis=1).max())
    box = _oriented_box(kind, dims, local, pts_link, shape)
    dims = None if kind == "mesh" else tuple(float(v) for v in dims)
    return Body(
        name,
        link,
        kind,
        geometry,
        local,
        center,
        radius,
        pts_link,
        size,
        vertices,
        faces,
        dims,
        hull,
        convex,
        box,
        None if shape is None else shape.file,
    )


def _oriented_box(kind: str, dims, local: np.ndarray, pts_link: np.ndarray, shape=None):
    """A tight oriented box of the body in the link frame: (frame (4, 4), half extents (3,)):
    a primitive's own; a mesh's minimal box (made once, in the mesh's frame) placed at
    ``local``, unless the link frame's axis-aligned box is as tight."""
    if kind == "box":
        return local.copy(), 0.5 * np.asarray(dims, dtype=float)
    if kind == "cylinder":
        return local.copy(), np.array([dims[0], dims[0], 0.5 * dims[1]])
    if kind == "sphere":
        return local.copy(), np.full(3, float(dims[0]))
    frame, half = shape.box
    aligned_lo, aligned_hi = pts_link.min(axis=0), pts_link.max(axis=0)
    if np.prod(aligned_hi - aligned_lo) <= np.prod(2 * half):  # the link frame's box is as tight
        frame = np.eye(4)
        frame[:3, 3] = 0.5 * (aligned_lo + aligned_hi)
        return frame, 0.5 * (aligned_hi - aligned_lo)
    return local @ frame, half


def robot_bodies(
    urdf: str | Path | UrdfDocument, package_dirs: tuple[Path, ...] = ()
) -> list[Body]:
    """Every collision element of a URDF, in its link's frame (read from the XML; meshes with
    trimesh, each file at a scale once); made once per version of the file and package folders,
    then shared (bodies are not changed after they are made). Give the robot's
    :attr:`~kinetime.robot.Robot.document` (a path is read and parsed again).

    Raises:
        RobotError: a mesh file that cannot be found or read.
    """
    return list(_robot_bodies(read_urdf(urdf), tuple(Path(p) for p in package_dirs)))


@functools.lru_cache(maxsize=16)
def _robot_bodies(doc: UrdfDocument, package_dirs: tuple[Path, ...]) -> tuple[Body, ...]:
    """Read the collision elements of a URDF (see :func:`robot_bodies`)."""
    urdf = doc.key[0]  # resolved: relative mesh paths from the URDF's real folder
    dirs = package_search_dirs(doc, package_dirs)
    bodies = []
    shapes: dict[tuple, MeshShape] = {}  # a file at a scale read once (links share meshes)
    for link, elements in collision_elements(doc):
        for i, (local, kind, dims, mesh_file) in enumerate(elements):
            name = link if len(elements) == 1 else f"{link}#{i}"
            if kind == "mesh":
                path = mesh_path(mesh_file, urdf, dirs)
                key = (path.resolve(), None if dims is None else tuple(np.broadcast_to(dims, 3)))
                if key not in shapes:
                    shapes[key] = mesh_shape(load_mesh(path, dims, str(urdf)), path)
                bodies.append(make_body(name, link, "mesh", None, local, shapes[key]))
            else:
                bodies.append(make_body(name, link, kind, dims, local))
    return tuple(bodies)


def collision_elements(urdf: Path | UrdfDocument) -> list[tuple[str, list[tuple]]]:
    """The collision elements of every link of a URDF, in file order.

    Returns:
        (link name, [(origin (4, 4), kind, dims, mesh file or None), ...]) per link; kind is
        "box" (dims: size), "cylinder" (radius, length), "sphere" (radius,) or "mesh" (dims: the
        scale, or None).

    Raises:
        RobotError: XML that does not parse, a number that does not read, a mesh without a
            file, more than :data:`MAX_COLLISION_ELEMENTS` elements.
    """
    doc = read_urdf(urdf)
    root, urdf = doc.root, doc.path
    out, count = [], 0
    for link in root.findall("link"):
        elements = []
        for col in link.findall("collision"):
            geometry = col.find("geometry")
            shape = None if geometry is None else next(iter(geometry), None)
            if shape is None:
                raise RobotError(
                    f"link {link.get('name')!r} has a <collision> with no shape in its "
                    "<geometry>; give a box, cylinder, sphere or mesh, or remove it",
                    str(urdf),
                )
            if shape.tag not in ("box", "cylinder", "sphere", "mesh"):
                continue
            local = _origin(col.find("origin"), urdf)
            if shape.tag == "box":
                dims = _numbers(shape.get("size"), 3, urdf)
            elif shape.tag == "cylinder":
                dims = (_number(shape.get("radius"), urdf), _number(shape.get("length"), urdf))
            elif shape.tag == "sphere":
                dims = (_number(shape.get("radius"), urdf),)
            else:
                scale = shape.get("scale")
                dims = None if scale is None else _scale(scale, urdf)
            if shape.tag != "mesh" and not all(0 < v <= MAX_SIZE for v in dims):
                raise RobotError(
                    f"link {link.get('name')!r}: a collision {shape.tag} of size {list(dims)}; "
                    f"sizes must be positive and at most {MAX_SIZE:g} m",
                    str(urdf),
                )
            if shape.tag == "mesh" and not shape.get("filename"):
                raise RobotError(
                    f"link {link.get('name')!r}: a collision <mesh> with no filename; give the "
                    "mesh file's path or package:// URI",
                    str(urdf),
                )
            elements.append((local, shape.tag, dims, shape.get("filename")))
            count += 1
        out.append((link.get("name"), elements))
    if count > MAX_COLLISION_ELEMENTS:
        raise RobotError(
            f"has {count} collision elements, more than the {MAX_COLLISION_ELEMENTS} kinetime "
            "checks per robot; merge a link's boxes into fewer, larger ones",
            str(urdf),
        )
    return out


def _origin(element, urdf) -> np.ndarray:
    """An <origin xyz rpy> as a 4x4 transform (rpy: fixed-axis XYZ, R = Rz Ry Rx)."""
    out = np.eye(4)
    if element is None:
        return out
    xyz = _numbers(element.get("xyz", "0 0 0"), 3, urdf)
    r, p, y = _numbers(element.get("rpy", "0 0 0"), 3, urdf)
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    out[:3, :3] = [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
    out[:3, 3] = xyz
    return out


def _numbers(text, count: int, urdf) -> tuple[float, ...]:
    values = [_number(v, urdf) for v in (text or "").split()]
    if len(values) != count:
        raise RobotError(
            f"expected {count} numbers in a collision element, read {short(text)}", str(urdf)
        )
    return tuple(values)


def _number(text, urdf) -> float:
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise RobotError(
            f"a collision element has {short(text)} where a number is needed", str(urdf)
        ) from None
    if not abs(value) <= MAX_MAGNITUDE:
        raise RobotError(
            f"a collision element has {short(text)}, not a finite number of plausible size "
            f"(at most {MAX_MAGNITUDE:g})",
            str(urdf),
        )
    return value


def _scale(text: str, urdf):
    values = [_number(v, urdf) for v in text.split()]
    if len(values) not in (1, 3) or not all(1e-6 <= abs(v) <= 1e6 for v in values):
        raise RobotError(
            f"a collision mesh has scale={short(text)}; give one or three nonzero factors between "
            '1e-6 and 1e6 in size (e.g. scale="0.001 0.001 0.001")',
            str(urdf),
        )
    return values[0] if len(values) == 1 else np.array(values)


def solid_body(solid: Solid, moving: bool = False) -> Body:
    """A die as a body. A box's frame is its centre; a moving (upper) box's frame is its
    underside's centre, so its placement's z is the press's underside height."""
    if solid.mesh is not None:
        path = Path(solid.mesh).resolve()
        body = _mesh_die(path, float(solid.scale), path.stat().st_mtime_ns)
        return dataclasses.replace(body, name=solid.name)
    local = np.eye(4)
    if moving:
        local[2, 3] = 0.5 * solid.size[2]
    return make_body(solid.name, None, "box", solid.size, local)


@functools.lru_cache(maxsize=16)
def _mesh_die(path: Path, scale: float, _mtime: int) -> Body:
    """A mesh die's body (its hull, oriented box and BVH made once per file: dies of a line
    often share one mesh); named by the caller."""
    mesh = load_mesh(path, scale, str(path))
    return make_body("", None, "mesh", None, np.eye(4), mesh_shape(mesh, path))
