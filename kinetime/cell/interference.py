"""The interference diagram's data: each upper die's underside over the line period, and the
highest point of the retimed robot inside the die's footprint (the robot's hull points, placed a
chunk of samples at a time); that of a level die, the same at any phase, made once for the phase
stage and the diagram (:func:`robot_tops`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .scene import Scene
from .screen import components, frames_of, placed_from

#: Samples placed at once (bounds the memory of the robot's placed hull points).
CHUNK = 4096
#: A part's box holds its points to within rounding; one whose box's top is this far [m] below
#: the highest point found at a sample is not placed there.
BOX_SLACK = 1e-6
#: The most hull points of a body placed as one part (:func:`parts`).
PART_POINTS = 128


def interference(
    scene: Scene, times: np.ndarray, place: np.ndarray, known: dict | None = None
) -> dict[str, dict]:
    """For each upper die: its underside over time, and the highest point of the retimed
    robot inside the die's footprint (NaN when none is inside).

    Args:
        known: die name -> its ``robot_top`` at ``times``, where already made (a level die's
            does not depend on its phase: :func:`robot_tops`).

    Returns:
        die name -> {"time": [s], "underside": [m], "robot_top": [m]}.
    """
    known = known or {}
    dies = [i for i in scene.upper_dies if scene.tracks[i].body.name not in known]
    tops = np.full((len(dies), len(times)), -np.inf)
    for s in range(0, len(times) if dies else 0, CHUNK):
        chunk = slice(s, s + CHUNK)
        tops[:, chunk] = _robot_tops(scene, place[:, chunk], dies)
    made = dict(zip(dies, tops, strict=True))
    out = {}
    for i in scene.upper_dies:
        name = scene.tracks[i].body.name
        top = known[name] if name in known else np.where(np.isfinite(made[i]), made[i], np.nan)
        out[name] = {"time": times, "underside": place[i, :, 2, 3], "robot_top": top}
    return out


def _footprint(body) -> np.ndarray:
    """Half extents of a die's footprint in its frame [m], (3,): a box's, or a mesh's bounding
    box."""
    if body.size is None:
        lo, hi = body.points.min(axis=0), body.points.max(axis=0)
        return 0.5 * (hi - lo)
    return 0.5 * body.size


def _robot_tops(scene: Scene, place: np.ndarray, dies: list[int]) -> np.ndarray:
    """The highest robot hull point inside each die's footprint at each sample (-inf if none),
    for placements (n_bodies, c, 4, 4) of a chunk of samples: shape (len(dies), c). Each body's
    hull points go in parts (:func:`parts`), each placed only at the samples where its bounding
    sphere reaches into a footprint and its box's top could raise the highest point found (all
    arithmetic component-major: one copy of each placement, then runs over the samples)."""
    frames = [frames_of(components(place[d]), scene.tracks[d].body.local) for d in dies]
    halves = [_footprint(scene.tracks[d].body) for d in dies]
    top = np.full((len(dies), place.shape[1]), -np.inf)
    for i in reversed(scene.robot):  # from the tool back: the box test then skips more
        comp = components(place[i])  # (3, 4, c)
        for part in parts(scene.tracks[i].body.points):
            _raise(top, comp, part, frames, halves)
    return top


@dataclass(frozen=True)
class Part:
    """Some of a body's hull points, in its link frame: the points (k, 3), their bounding
    sphere and the corners of their axis-aligned box (8, 3), or None for 8 points or fewer."""

    points: np.ndarray
    center: np.ndarray
    radius: float
    corners: np.ndarray | None


def parts(points: np.ndarray, most: int = PART_POINTS) -> list[Part]:
    """A body's hull points split at the median of their box's longest side until each part
    holds at most ``most``: a part under a footprint's edge is then placed alone, not the
    whole body's points."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    if len(points) > most:
        axis = int(np.argmax(hi - lo))
        order = np.argsort(points[:, axis], kind="stable")
        half = len(points) // 2
        return parts(points[order[:half]], most) + parts(points[order[half:]], most)
    centre = 0.5 * (lo + hi)
    radius = float(np.sqrt(np.max(np.sum((points - centre) ** 2, axis=1))))
    signs = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=bool)
    corners = np.where(signs, hi, lo) if len(points) > 8 else None
    return [Part(points, centre, radius, corners)]


def _raise(top: np.ndarray, comp: np.ndarray, part: Part, frames: list, halves: list) -> None:
    """``top`` (dies, c) raised to the highest of ``part``'s points inside each footprint, the
    part placed at ``comp`` ((3, 4, c), :func:`~.screen.components`)."""
    centre = placed_from(comp, part.center[None, :])[0]  # (3, c)
    for k, ((rot, t), half) in enumerate(zip(frames, halves, strict=True)):
        # only where the part's bounding sphere reaches into the footprint
        rel = centre - t
        reach = half[:2] + part.radius
        near = np.ones(rel.shape[1], dtype=bool)
        for j in range(2):
            near &= np.abs(rel[0] * rot[0, j] + rel[1] * rot[1, j] + rel[2] * rot[2, j]) <= reach[j]
        near = np.nonzero(near)[0]
        if not len(near):
            continue
        if part.corners is not None:  # where its box is inside, all its points are: z only
            corners = placed_from(comp[:, :, near], part.corners)
            # where its box's top is below the highest point found, it cannot raise it
            rises = corners[:, 2].max(axis=0) + BOX_SLACK > top[k, near]
            near, corners = near[rises], corners[:, :, rises]
            whole = _inside(corners, rot, t, half, near).all(axis=0)
            top[k, near[whole]] = np.maximum(
                top[k, near[whole]], _heights(comp[:, :, near[whole]], part.points).max(axis=0)
            )
            near = near[~whole]
        pts = placed_from(comp[:, :, near], part.points)  # (k, 3, m)
        inside = _inside(pts, rot, t, half, near)
        z = np.where(inside, pts[:, 2], -np.inf).max(axis=0, initial=-np.inf)
        top[k, near] = np.maximum(top[k, near], z)


def _inside(points: np.ndarray, rot: np.ndarray, t: np.ndarray, half, samples) -> np.ndarray:
    """Whether world points (k, 3, m) at ``samples`` lie inside a footprint of half extents
    ``half`` [m] in the frame (``rot``, ``t``, :func:`frames_of`) -> (k, m)."""
    r = rot if rot.ndim == 2 else rot[:, :, samples]
    t_at = t[:, samples] if t.shape[1] > 1 else t
    rel = [points[:, j] - t_at[j] for j in range(3)]
    loc_x = rel[0] * r[0, 0] + rel[1] * r[1, 0] + rel[2] * r[2, 0]
    loc_y = rel[0] * r[0, 1] + rel[1] * r[1, 1] + rel[2] * r[2, 1]
    return (np.abs(loc_x) <= half[0]) & (np.abs(loc_y) <= half[1])


def _heights(comp: np.ndarray, points: np.ndarray) -> np.ndarray:
    """World heights [m] of points (k, 3) of a body placed component-major (3, 4, m): the z row
    of :func:`placed_from`, made the same way, (k, m)."""
    out = comp[2, 3] + points[:, 0, None] * comp[2, 0]
    out += points[:, 1, None] * comp[2, 1]
    out += points[:, 2, None] * comp[2, 2]
    return out


def robot_tops(scene: Scene, place: np.ndarray, times: np.ndarray) -> dict[str, np.ndarray]:
    """Per upper die whose footprint does not tilt with its stroke (every phase has the same
    footprint), by its body's name: the robot's highest point under it at ``times`` (NaN where
    none is), every such die's made in one pass over the robot's bodies (:func:`interference`):
    what the phase stage and the sweep's interference diagram both take."""
    level = {scene.tracks[i].body.name for i in scene.upper_dies if _level(scene, place, i)}
    if not level:
        return {}
    found = interference(scene, times, place)
    return {name: data["robot_top"] for name, data in found.items() if name in level}


def _level(scene: Scene, place: np.ndarray, i: int) -> bool:
    """Whether upper die ``i``'s footprint axes have no vertical component (its footprint then
    the same at any height)."""
    rot = (place[i, 0] @ scene.tracks[i].body.local)[:3, :3]
    return bool(rot[2, 0] == 0.0 and rot[2, 1] == 0.0)
