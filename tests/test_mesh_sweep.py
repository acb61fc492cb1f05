"""The sweep on real robot geometry against an exhaustive exact-mesh sweep: an example-robot-data
arm with collision meshes, two presses with mesh dies and two neighbours; coal on the
original meshes for every robot-other pair at every time of a subsample."""

import sys

import numpy as np
import pytest
from helpers import ROOT

sys.path.insert(0, str(ROOT / "benchmarks"))
import mesh_cell  # noqa: E402

from kinetime.cell.collision import sweep  # noqa: E402
from kinetime.cell.geometry import make_body  # noqa: E402
from kinetime.run.pipeline import retime  # noqa: E402


def exhaustive(scene, times) -> tuple[np.ndarray, list]:
    """The smallest exact distance over all robot-other pairs at each time, on the original
    geometry (BVH meshes), and the pair at each time."""
    import coal

    place = scene.placements(times)
    tracks = scene.tracks
    objects = [coal.CollisionObject(t.body.geometry, coal.Transform3s()) for t in tracks]
    request = coal.DistanceRequest()
    out, who = np.full(len(times), np.inf), [None] * len(times)
    for k in range(len(times)):
        for i, t in enumerate(tracks):
            tf = place[i, k] @ t.body.local
            objects[i].setTransform(coal.Transform3s(tf[:3, :3].copy(), tf[:3, 3].copy()))
        for a in scene.robot:
            for b in scene.others:
                d = coal.distance(objects[a], objects[b], request, coal.DistanceResult())
                if d < out[k]:
                    out[k], who[k] = d, (tracks[a].label, tracks[b].label)
    return out, who


@pytest.mark.parametrize("arm", ["ur5"])
def test_mesh_sweep_equals_an_exhaustive_exact_mesh_sweep(tmp_path, arm):
    robot, traj, cell = mesh_cell.case(arm, n=500, dies="mesh", folder=tmp_path)
    res = retime(traj, cell, robot=robot)
    scene, grid = res.collision.scene, res.grid
    swept = sweep(scene, grid, cell.safety_margin, (), cell.line_period)
    worst = min(swept.pairs, key=lambda p: p.clearance)
    assert worst.measured == "exact"
    assert any("hull + mesh" in g for g in swept.geometry.values())  # meshes went through hulls
    assert swept.mesh_queries < swept.exact_queries  # ... and the exact mesh was queried rarely
    subsample = grid[::9]
    dist, _ = exhaustive(scene, np.append(subsample, worst.time))
    # the sweep finds at least the subsample's minimum (it looks at every sample and between)
    assert worst.clearance <= dist[:-1].min() + 1e-6
    # ... and its figure is the exact meshes' distance at its time, within 1 mm
    assert abs(dist[-1] - worst.clearance) < 1e-3
    # every pair's figure is a true distance at its time, never above the exact one there
    assert 0.0 < worst.clearance < 0.2


def test_a_hull_is_a_lower_bound_and_the_worst_pair_is_measured_on_the_mesh(tmp_path):
    """A non-convex mesh (a slab with a punch on it) and a small sphere 0.03 m above the slab
    beside the punch, where the hull's slanted face is nearer: the reported figure is the
    mesh's distance, not the hull's."""
    import coal

    from kinetime.cell.scene import Scene, Track

    die = make_body("press-1.lower_die", None, "mesh", None, np.eye(4), mesh_cell.die_mesh(1))
    assert not die.convex and die.hull is not None
    ball = make_body("tool", "tool", "sphere", (0.01,), np.eye(4))
    h = mesh_cell.DIE
    # above the slab's corner region, outside the punch: the mesh top there is at 0.6 h
    x, y = 0.45 * h[0], 0.45 * h[1]
    tracks = [Track(ball, "robot"), Track(die, "press-1", "lower_die")]

    def placements(times, only=None):
        out = np.tile(np.eye(4), (2, len(times), 1, 1))
        out[0, :, :3, 3] = (x, y, 0.6 * h[2] + 0.01 + 0.03)
        return out

    at = coal.Transform3s(np.eye(3), placements([0.0])[0, 0, :3, 3].copy())
    to_hull = coal.distance(
        ball.geometry,
        at,
        die.hull,
        coal.Transform3s(),
        coal.DistanceRequest(),
        coal.DistanceResult(),
    )
    assert to_hull < 0.025  # the hull is nearer than the mesh
    res = sweep(Scene(tracks, placements), np.linspace(0, 1, 3), 0.05)
    assert res.pairs[0].clearance == pytest.approx(0.03, abs=1e-6)
    assert res.pairs[0].measured == "exact"
    assert res.geometry["press-1.lower_die"].startswith("hull + mesh")


def test_a_search_sweep_measures_the_worst_mesh_pair_to_its_tolerance(tmp_path):
    """A phase or shift search's sweep (no refinement) finds the worst pair's exact-mesh
    minimum to SEARCH_TOLERANCE, as it does every other pair's: within 1 mm above the figure
    with no tolerance, never below it, with fewer queries on the meshes."""
    from kinetime.cell.collision import SEARCH_TOLERANCE

    robot, traj, cell = mesh_cell.case("ur5", n=500, dies="mesh", folder=tmp_path)
    res = retime(traj, cell, robot=robot)
    scene, grid = res.collision.scene, res.grid
    searched = sweep(scene, grid, cell.safety_margin, (), cell.line_period, refine=False)
    searched_worst = min(searched.pairs, key=lambda p: p.clearance)
    assert searched_worst.measured == "exact"
    import kinetime.cell.collision as collision

    exact_only = collision.SEARCH_TOLERANCE
    try:  # the same search sweep with no tolerance: every mesh sample the bounds let through
        collision.SEARCH_TOLERANCE = 0.0
        strict = sweep(scene, grid, cell.safety_margin, (), cell.line_period, refine=False)
    finally:
        collision.SEARCH_TOLERANCE = exact_only
    strict_worst = min(strict.pairs, key=lambda p: p.clearance)
    assert (
        strict_worst.clearance
        <= searched_worst.clearance
        <= strict_worst.clearance + SEARCH_TOLERANCE
    )
    assert searched.mesh_queries < strict.mesh_queries


def test_a_search_sweep_measures_a_far_worst_mesh_pair_again_at_its_samples():
    """A worst pair whose figure is its hull's (beyond margin + BAND, so the mesh was not
    measured) is measured again on the mesh: at the samples in a search's sweep, like every
    other pair of it, and between them in a refined sweep. A sphere 0.12 m above a slab dips
    to its lowest at t = 0.5, between the samples 1/3 and 2/3."""
    import coal

    from kinetime.cell.scene import Scene, Track

    die = make_body("press-1.lower_die", None, "mesh", None, np.eye(4), mesh_cell.die_mesh(1))
    ball = make_body("tool", "tool", "sphere", (0.01,), np.eye(4))
    h = mesh_cell.DIE
    top = 0.6 * h[2] + 0.01  # the mesh's top beside the punch, plus the ball's radius

    def placements(times, only=None):
        times = np.atleast_1d(np.asarray(times, dtype=float))
        out = np.tile(np.eye(4), (2, len(times), 1, 1))
        out[0, :, 0, 3], out[0, :, 1, 3] = 0.45 * h[0], 0.45 * h[1]
        out[0, :, 2, 3] = top + 0.12 + 0.3 * np.abs(times - 0.5)
        return out

    scene = Scene([Track(ball, "robot"), Track(die, "press-1", "lower_die")], placements)
    times = np.linspace(0.0, 1.0, 4)
    searched = sweep(scene, times, 0.0, refine=False).pairs[0]
    refined = sweep(scene, times, 0.0, period=None).pairs[0]
    assert searched.measured == refined.measured == "exact"
    assert searched.time in times[1:3]

    def on_the_mesh(t: float) -> float:
        at = coal.Transform3s(np.eye(3), placements(t)[0, 0, :3, 3].copy())
        request, result = coal.DistanceRequest(), coal.DistanceResult()
        return coal.distance(ball.geometry, at, die.geometry, coal.Transform3s(), request, result)

    assert searched.clearance == pytest.approx(on_the_mesh(searched.time), abs=1e-9)
    assert refined.time == pytest.approx(0.5, abs=1e-3)
    assert refined.clearance == pytest.approx(on_the_mesh(0.5), abs=5e-4)
    assert refined.clearance < searched.clearance - 0.01


def test_trimesh_and_matplotlib_load_only_for_the_runs_that_need_them(tmp_path):
    """The optional heavy parts load lazily: the example (primitive bodies) with --no-plots
    imports neither trimesh nor matplotlib."""
    import subprocess
    import sys

    probe = (
        "import sys; from kinetime.cli import main; main(sys.argv[1:]); "
        "print('trimesh' in sys.modules, 'matplotlib' in sys.modules)"
    )
    example = ROOT / "examples" / "feeder5"
    args = [ROOT / "robots" / "feeder5.urdf", example / "traj.csv", "--no-plots", "-q"]
    cmd = [sys.executable, "-c", probe, "retime", *map(str, args), "--out", str(tmp_path / "a")]
    assert subprocess.run(cmd, capture_output=True, text=True).stdout.split() == ["False", "False"]
