"""The interference diagram's robot tops: the highest robot hull point inside each upper die's
footprint at each sample, its bodies' points placed in parts (only the parts that reach a
footprint and could raise the top) and checked here against every point placed."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from helpers import ROOT

from kinetime import retime
from kinetime.cell.interference import PART_POINTS, interference, parts
from kinetime.cell.reader import read_cell
from kinetime.cell.scene import Scene
from kinetime.method.trajectory import read_trajectory

FEEDER = ROOT / "examples" / "feeder5"


def test_parts_split_a_body_s_points_and_bound_them():
    rng = np.random.default_rng(3)
    points = rng.normal(size=(1000, 3)) * [0.3, 0.05, 0.1]
    split = parts(points, most=PART_POINTS)
    assert sum(len(p.points) for p in split) == 1000 and len(split) == 8  # 1000 > 4 x 128 halves
    together = np.concatenate([p.points for p in split])
    assert np.array_equal(np.unique(together, axis=0), np.unique(points, axis=0))
    for p in split:
        assert np.max(np.linalg.norm(p.points - p.center, axis=1)) <= p.radius
        lo, hi = p.corners.min(axis=0), p.corners.max(axis=0)  # the part's box holds them
        assert np.all(p.points >= lo) and np.all(p.points <= hi)
    assert parts(points[:8])[0].corners is None  # 8 points or fewer: placed as they are


def test_the_tops_of_bodies_in_parts_are_those_of_every_point_placed():
    """The feeder's bodies given 400 points each in their boxes (so each goes in parts):
    the diagram's tops equal the highest inside point of every point placed, at every sample."""
    result = retime(
        read_trajectory(FEEDER / "traj.csv"),
        read_cell(FEEDER / "cell.toml"),
        robot=ROOT / "robots/feeder5.urdf",
    )
    scene, grid = result.collision.scene, result.grid
    rng = np.random.default_rng(7)
    place = scene.placements(grid)
    tracks = list(scene.tracks)
    for i in scene.robot:
        frame, half = tracks[i].body.box
        local = rng.uniform(-1.0, 1.0, size=(400, 3)) * half
        points = local @ frame[:3, :3].T + frame[:3, 3]
        tracks[i] = replace(tracks[i], body=replace(tracks[i].body, points=points))
        assert len(parts(points)) == 4
    dense = Scene(tracks, None)
    found = interference(dense, grid, place)
    for d in dense.upper_dies:
        die = dense.tracks[d].body
        frames = place[d] @ die.local  # the die's frame at each sample
        half = 0.5 * die.size
        best = np.full(len(grid), -np.inf)
        for i in dense.robot:
            body = dense.tracks[i].body
            world = np.einsum("nij,kj->nki", place[i][:, :3, :3], body.points)
            world += place[i][:, None, :3, 3]  # (n, k, 3)
            loc = np.einsum("nji,nkj->nki", frames[:, :3, :3], world - frames[:, None, :3, 3])
            inside = np.all(np.abs(loc[:, :, :2]) <= half[:2], axis=2)
            best = np.maximum(best, np.where(inside, world[:, :, 2], -np.inf).max(axis=1))
        expected = np.where(np.isfinite(best), best, np.nan)
        top = found[die.name]["robot_top"]
        assert np.isfinite(top).sum() > 100  # the robot reaches under the die
        np.testing.assert_allclose(top, expected, rtol=0, atol=1e-12)
        assert np.array_equal(np.isnan(top), np.isnan(expected))
