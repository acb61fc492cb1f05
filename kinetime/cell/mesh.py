"""Mesh files: where a URDF's mesh URI points, the mesh read and checked, its convex hull, and
what every body of one mesh shares (:class:`MeshShape`: its BVH, hull and oriented box, made once).

A mesh is read through :func:`~kinetime.reading.read_bytes` (a regular file of at most
:data:`MAX_MESH_BYTES`), parsed by trimesh without processing, and refused unless every vertex is
finite and of plausible size (at most :data:`~kinetime.reading.MAX_MAGNITUDE` m), it has at
most :data:`MAX_TRIANGLES` triangles and some area. A flat mesh (one triangle, a plate) is real
geometry: its hull is made from its vertices offset by :func:`thin_offset` on both sides of its
plane (or line), so qhull always gets a full-dimensional point set.
"""

from __future__ import annotations

import io
import logging
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ConfigError, RobotError
from ..reading import MAX_MAGNITUDE, read_bytes

#: The largest mesh file [bytes] (a binary STL of MAX_TRIANGLES triangles is 10 MB).
MAX_MESH_BYTES = 64 * 2**20
#: The most triangles of one mesh: more is a visual mesh, not a collision one (simplify it).
MAX_TRIANGLES = 200_000
#: A flat mesh's hull is this thick [m] per metre of its size (at least 1e-6 m).
THIN = 1e-6


def mesh_path(uri: str, urdf: Path, dirs: tuple[Path, ...], what: str = "mesh") -> Path:
    """The file a URDF's mesh URI names: ``package://NAME/path`` in a package folder of ``dirs``,
    ``file://`` or a path relative to the URDF (``what`` names the file in messages: a line
    file's robot's ``urdf`` is found the same way, relative to the line file).

    Raises:
        RobotError: a package name that is not a plain folder name (``..``), a path that leaves
            its package, or no such file.
    """
    src = str(urdf)
    if uri.startswith("package://"):
        rest = uri[len("package://") :]
        package = rest.split("/")[0]
        if package in ("", ".", "..") or "\\" in package:
            raise RobotError(
                f"{what} {uri!r} names the package {package!r}, not a package's folder name; "
                "write package://NAME/path inside the package",
                src,
            )
        for d in dirs:
            cand = Path(d) / rest
            if not cand.resolve().is_relative_to((Path(d) / package).resolve()):
                raise RobotError(
                    f"{what} {uri!r} points outside its package {package!r}; give a path inside "
                    "the package",
                    src,
                )
            if cand.exists():  # a folder or a FIFO is refused by its reading
                return cand
        holders = [Path(d) / package for d in dirs if (Path(d) / package).is_dir()]
        if holders:  # the package is there, the file is not
            inside = rest[len(package) :].lstrip("/")
            raise RobotError(
                f"{what} {uri!r} not found: package {package!r} is {str(holders[0])!r}, which "
                f"has no {inside!r}; fix the path",
                src,
            )
        raise RobotError(
            f"{what} {uri!r} not found; give --package-dir (or a line's package_dirs) with the "
            f"folder that holds package {package!r}",
            src,
        )
    name = uri[len("file://") :] if uri.startswith("file://") else uri
    path = Path(name) if Path(name).is_absolute() else Path(urdf).parent / name
    if not path.exists():
        raise RobotError(f"collision mesh {uri!r} not found (looked at {str(path)!r})", src)
    return path


#: How to mend a mesh file with no triangles.
NO_TRIANGLES_FIX = ": the file is empty or holds no triangle mesh; export the mesh again"


def load_mesh(path: str | Path, scale=None, source: str | None = None):
    """A checked triangle mesh (trimesh) from a file, scaled (see the module's docstring).

    Raises:
        ConfigError: naming the mesh file and what is wrong with it.
    """
    import trimesh

    path = Path(path)
    name = repr(str(path))
    kind = path.suffix.lower().lstrip(".")
    if kind not in trimesh.available_formats():
        raise ConfigError(
            f"mesh {name} has the extension {path.suffix!r}, not a mesh format trimesh reads "
            "(stl, obj, ply, dae, glb, off, ...)",
            source,
        )
    data = read_bytes(path, MAX_MESH_BYTES, what="a mesh file (stl, obj, ply, ...)")
    with warnings.catch_warnings(), _quiet("trimesh"):
        warnings.simplefilter("ignore")
        try:
            raw = trimesh.load(io.BytesIO(data), file_type=kind, force="mesh", process=False)
            vertices = np.asarray(raw.vertices, dtype=float)
            faces = np.asarray(raw.faces, dtype=np.int64)
        except Exception as exc:  # trimesh raises many kinds
            raise ConfigError(f"mesh {name} cannot be read ({_first(exc)})", source) from None
        _check_numbers(vertices, faces, name, source)
        mesh = trimesh.Trimesh(vertices, faces, process=True)
        if scale is not None:
            mesh.apply_scale(np.broadcast_to(np.asarray(scale, dtype=float), 3))
        if mesh.is_empty or not np.all(np.isfinite(mesh.vertices)):
            raise ConfigError(f"mesh {name} has no triangles{NO_TRIANGLES_FIX}", source)
        if not mesh.area > 0:
            raise ConfigError(
                f"mesh {name} has no area: every triangle is a point or a line; give a real mesh",
                source,
            )
    return mesh


def _check_numbers(vertices: np.ndarray, faces: np.ndarray, name: str, source) -> None:
    if len(faces) > MAX_TRIANGLES:
        raise ConfigError(
            f"mesh {name} has {len(faces)} triangles, more than the {MAX_TRIANGLES} a collision "
            "mesh may have; simplify it (e.g. its convex hull or a decimated copy)",
            source,
        )
    if len(faces) == 0 or len(vertices) == 0:
        raise ConfigError(f"mesh {name} has no triangles{NO_TRIANGLES_FIX}", source)
    if not np.all(np.isfinite(vertices)):
        raise ConfigError(f"mesh {name} has a vertex that is not a finite number", source)
    if np.abs(vertices).max() > MAX_MAGNITUDE:
        raise ConfigError(
            f"mesh {name} has a vertex {np.abs(vertices).max():.3g} from its origin, more than "
            f"{MAX_MAGNITUDE:g} m; give the mesh in metres",
            source,
        )
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise ConfigError(f"mesh {name} has a triangle naming a vertex it does not have", source)


def convex_hull(mesh):
    """The convex hull of a mesh (trimesh), and whether the mesh is flat (then the hull is of
    its vertices offset on both sides of its plane or line by :func:`thin_offset`)."""
    import trimesh

    vertices = np.asarray(mesh.vertices, dtype=float)
    offsets = thin_offset(vertices)
    if offsets is None:
        return mesh.convex_hull, False
    points = (vertices[:, None, :] + offsets[None, :, :]).reshape(-1, 3)
    return trimesh.convex.convex_hull(points), True


def thin_offset(vertices: np.ndarray) -> np.ndarray | None:
    """None for a full-dimensional point set; else the offsets (k, 3) [m] that give a flat one
    thickness: +-t along every direction in which it has no extent (t = THIN x its size, at
    least THIN m). Only the decomposition's directions are used: the thin one (n, 3) of
    ``centred`` gives them all for n >= 3 points, where the full one also makes an (n, n) matrix
    (a 10,000-vertex mesh: 800 MB and seconds)."""
    centred = vertices - vertices.mean(axis=0)
    _, _, axes = np.linalg.svd(centred, full_matrices=len(centred) < 3)
    extent = np.ptp(centred @ axes.T, axis=0)
    size = float(extent.max())
    thin = extent <= 1e-9 * max(size, 1.0)
    if not thin.any():
        return None
    t = THIN * max(size, 1.0)
    offsets = [np.zeros(3)]
    for axis in axes[thin]:
        offsets = [o + s * t * axis for o in offsets for s in (-1.0, 1.0)]
    return np.array(offsets)


@dataclass(frozen=True)
class MeshShape:
    """A mesh read once (one file at one scale), with what every body made of it shares.

    Attributes:
        file: the mesh file, or None (a mesh made in code).
        vertices: its vertices in its frame [m], (m, 3); faces: its triangles, (k, 3).
        geometry: its ``coal.BVHModelOBBRSS``.
        hull: its convex hull as a ``coal.Convex``.
        points: the points a body screens with, in its frame [m], (p, 3): the hull's vertices
            (a large or flat mesh), else the mesh's own.
        convex: the mesh is its hull.
        box: its oriented bounding box in its frame: frame (4, 4), half extents (3,) [m].
    """

    file: Path | None
    vertices: np.ndarray = field(repr=False)
    faces: np.ndarray = field(repr=False)
    geometry: object = field(repr=False)
    hull: object = field(repr=False)
    points: np.ndarray = field(repr=False)
    convex: bool
    box: tuple[np.ndarray, np.ndarray] = field(repr=False)


def mesh_shape(mesh, file: Path | None = None) -> MeshShape:
    """A trimesh mesh's shared collision data: BVH, hull, screening points, oriented box (the
    hull and the box, the costly parts, made here once for every body of the mesh)."""
    vertices = np.asarray(mesh.vertices, dtype=float)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    geometry = _tree(vertices, faces)
    hull_mesh, flat = convex_hull(mesh)
    pts = np.asarray(hull_mesh.vertices if flat or len(vertices) > 64 else vertices, float)
    hull, convex = _convex(hull_mesh), _is_convex(mesh, hull_mesh)
    return MeshShape(file, vertices, faces, geometry, hull, pts, convex, _minimal_box(pts))


def _tree(vertices: np.ndarray, faces: np.ndarray):
    """A coal triangle tree (oriented boxes and swept spheres) of a mesh."""
    import coal

    tree = coal.BVHModelOBBRSS()
    tree.beginModel(len(faces), len(vertices))
    tree.addVertices(vertices)
    tree.addTriangles(faces)
    tree.endModel()
    return tree


def _convex(hull_mesh):
    """A ``coal.Convex`` of a trimesh convex hull (qhull's, with the vertices' neighbours that
    coal's GJK climbs)."""
    tree = _tree(np.asarray(hull_mesh.vertices, dtype=float), np.asarray(hull_mesh.faces, np.int64))
    tree.buildConvexHull(True, "Qt")
    return tree.convex


def _is_convex(mesh, hull_mesh) -> bool:
    """A closed mesh whose volume is its hull's (to 1e-6): distances to it are its hull's."""
    return bool(
        mesh.is_watertight and abs(hull_mesh.volume - mesh.volume) <= 1e-6 * hull_mesh.volume
    )


def _minimal_box(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """trimesh's minimal-volume oriented box of ``points`` (m, 3) [m]: frame (4, 4), half
    extents (3,), in the points' frame; its search over the hull's face normals rounded to
    the nearest radian (``angle_digits=0``): much faster on a hull of a thousand points than to
    0.1 rad, at about the same volume (``benchmarks/README.md``)."""
    import trimesh

    to_origin, extents = trimesh.bounds.oriented_bounds(points, angle_digits=0)
    return np.linalg.inv(to_origin), 0.5 * np.asarray(extents, dtype=float)


class _quiet:
    """Silence a library's logger (trimesh logs its complaints to stderr) within a block."""

    def __init__(self, name: str) -> None:
        self.logger = logging.getLogger(name)

    def __enter__(self):
        self.level = self.logger.level
        self.logger.setLevel(logging.CRITICAL + 1)

    def __exit__(self, *_exc):
        self.logger.setLevel(self.level)


def _first(exc: Exception) -> str:
    text = str(exc).strip().splitlines()
    return (text[0][:120] if text else "") or type(exc).__name__
