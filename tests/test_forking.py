"""Work in a forked process (kinetime.forking): results and errors come back, a lost worker is
said, and the two users (the search's second lane, the figure worker) give exactly what the
same work gives in this process."""

import os
import signal
import sys
import threading
import time

import numpy as np
import pytest
from helpers import ROOT, feeder5_problem

from kinetime import forking


@pytest.fixture
def forks(monkeypatch):
    """Forking as on a command's run with a core idle (the mechanics under test, not the
    decision): needs Linux and no other Python thread here."""
    monkeypatch.setattr(forking, "_idle_cores", lambda: 1)
    if not forking.available():
        why = "other threads in this process" if threading.active_count() > 1 else "no fork"
        pytest.skip(f"no fork here ({why})")


@pytest.mark.parametrize(
    "runnable, cores, idle",
    [([1, 1, 1], 2, 1), ([2, 2, 2], 2, 0), ([3, 1, 2], 2, 1), ([4, 3, 5], 4, 1), ([1], 1, 0)],
)
def test_a_core_is_idle_when_no_other_process_holds_it_at_one_of_the_reads(
    monkeypatch, runnable, cores, idle
):
    reads = iter(runnable * 2)
    monkeypatch.setattr(forking, "_runnable", lambda: next(reads))
    monkeypatch.setattr(forking, "_cores", lambda: cores)
    monkeypatch.setattr(forking, "READS", len(runnable))
    assert forking._idle_cores() == idle
    monkeypatch.setattr(forking, "_enabled", True)
    assert forking.available() is (idle >= 1 and threading.active_count() == 1)
    monkeypatch.setenv("KINETIME_FORK", "0")
    assert not forking.available()


@pytest.fixture
def serial(monkeypatch):
    monkeypatch.setattr(forking, "_enabled", False)


def test_a_forked_call_sees_this_process_memory_and_sends_its_result_back(forks):
    data = np.arange(1_000_000, dtype=float)  # not sent: the child has it by fork
    with forking.fork_call(lambda: (os.getpid(), float(data.sum()), data[::250_000] * 2)) as f:
        assert f.forked
        pid, total, part = f.result()
    assert pid != os.getpid()
    assert total == 499999500000.0
    assert np.array_equal(part, [0.0, 500000.0, 1000000.0, 1500000.0])


def test_a_serving_child_answers_each_message_after_its_call(forks):
    """``then``: the child, its call's result sent, answers every message with the closure it
    was forked with (this process's memory as it was), in order, until the handle is left."""
    data = np.arange(10.0)
    with forking.fork_call(lambda: os.getpid(), then=lambda k: (os.getpid(), data[k] * 2)) as f:
        assert not f.ask(1)  # not before the call's result is taken
        pid = f.result()
        assert pid != os.getpid()
        for k in (3, 7):
            assert f.ask(k)
            assert f.answer() == (pid, 2.0 * k)
        assert f.ask("not an index")
        with pytest.raises(IndexError):  # its error, raised here; it serves on
            f.answer()
        assert f.ask(2) and f.answer() == (pid, 4.0)
        assert not f.ask(lambda: 0)  # it cannot be pickled: nothing sent, the work done here
        assert f.ask(5) and f.answer() == (pid, 10.0)
    assert not f.ask(2)  # left: killed and reaped
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)


def test_a_lost_serving_child_is_said_and_no_child_means_no_question(forks, monkeypatch):
    with forking.fork_call(lambda: 1, then=lambda _m: os.kill(os.getpid(), signal.SIGKILL)) as f:
        assert f.result() == 1
        assert f.ask("die")
        with pytest.raises(forking.WorkerLost):
            f.answer()
        assert not f.ask("again")  # lost: nothing is sent
    monkeypatch.setattr(forking, "_enabled", False)
    with forking.fork_call(lambda: 2, then=lambda m: m) as f:
        assert f.result() == 2 and not f.ask("here")  # no child: the caller does the work


def test_a_child_error_is_raised_here_with_its_type_message_and_traceback(forks):
    from kinetime.errors import IKError

    def fails():
        raise IKError("IK failed at t = 1.000000 s", 1.0, 2e-3, "singular")

    with pytest.raises(IKError, match="IK failed") as caught:
        forking.fork_call(fails).result()
    assert (caught.value.time, caught.value.cause) == (1.0, "singular")
    if sys.version_info >= (3, 11):  # exceptions take notes: the child's traceback is one
        assert any("in fails" in note for note in caught.value.__notes__)


class _NeedsTwo(Exception):
    def __init__(self, a, b):
        super().__init__(f"{a} and {b}")


def test_an_error_that_cannot_be_rebuilt_comes_back_as_its_text(forks):
    def fails():
        raise _NeedsTwo("x", "y")

    with pytest.raises(RuntimeError, match="_NeedsTwo: x and y"):
        forking.fork_call(fails).result()


def test_without_fork_the_call_runs_here_when_waited_for(serial):
    ran = []
    call = forking.fork_call(lambda: ran.append(os.getpid()) or 7)
    assert ran == [] and not call.forked  # not yet: it runs when its result is asked for
    assert call.result() == 7 and ran == [os.getpid()]


def test_a_failed_fork_or_a_killed_child_runs_the_work_here(forks, monkeypatch):
    def fork_fails():
        raise BlockingIOError(11, "Resource temporarily unavailable")

    with monkeypatch.context() as m:
        m.setattr(os, "fork", fork_fails)
        call = forking.fork_call(os.getpid)
        assert not call.forked and call.result() == os.getpid()

    parent = os.getpid()

    def dies_in_a_child():  # killed (out of memory, say) in the child; in this process it runs
        if os.getpid() != parent:
            os.kill(os.getpid(), signal.SIGKILL)
        return "ran here"

    call = forking.fork_call(dies_in_a_child)
    assert call.forked and call.result() == "ran here"


def test_leaving_without_the_result_kills_the_child(forks):
    import time

    with pytest.raises(KeyError), forking.fork_call(lambda: time.sleep(30)) as call:
        pid = call._child[0]
        raise KeyError("an error in this process's own lane")
    start = time.perf_counter()
    with pytest.raises(ChildProcessError):
        os.waitpid(pid, 0)  # already reaped: killed, not waited for 30 s
    assert time.perf_counter() - start < 1.0


STOPPED_AT_ONCE = """
import os, signal, sys
from kinetime import forking

class Stop(BaseException):
    pass

def stop(signum, frame):  # as the command's own handler does: unwind
    raise Stop()

signal.signal(signal.SIGTERM, stop)
me = os.getpid()
for _ in range(int(sys.argv[1])):
    try:
        forking.Worker(background=True).close(kill=True)  # stopped as soon as it is forked
    except Stop:
        pass
    if os.getpid() != me:
        print("a child went on as a copy of this process", flush=True)
        os._exit(3)
print("done", flush=True)
"""


def test_a_child_stopped_as_it_is_forked_runs_none_of_this_process_handlers():
    """The stop signals wait in a fork until the child has its own handlers: a worker stopped
    at once (bad input, right after the figure worker started) never runs the command's
    handler, whose exception would unwind the child into a copy of the main process."""
    import subprocess

    proc = subprocess.run(
        [sys.executable, "-c", STOPPED_AT_ONCE, "150"],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
    )
    assert proc.returncode == 0 and proc.stdout == "done\n", proc.stdout + proc.stderr
    assert "Stop" not in proc.stderr, proc.stderr  # no handler ran in a child


def test_tasks_are_taken_once_each_by_whichever_lane_is_free(forks):
    """Two processes take the tokens in turn: every task once, the faster lane more."""
    import time

    def lane(tokens, pause):
        taken = []
        for i in tokens.take():
            taken.append(i)
            time.sleep(pause)
        return taken

    with forking.Tokens(12) as tokens:
        with forking.fork_call(lambda: lane(tokens, 0.04)) as other:
            mine = lane(tokens, 0.01)  # 0.12 s in all: the forked lane has started by then
            theirs = other.result()
    assert sorted(mine + theirs) == list(range(12))
    assert len(mine) > len(theirs) >= 1
    with forking.Tokens(0) as none:
        assert list(none.take()) == []
    with forking.Tokens(forking.MAX_TOKENS) as many:  # the search's tasks have no lower cap
        assert list(many.take()) == list(range(forking.MAX_TOKENS))
    with pytest.raises(ValueError, match="0 to 32768"):
        forking.Tokens(forking.MAX_TOKENS + 1)


def test_a_fork_interrupted_here_leaves_no_child_and_no_signal_held_back(monkeypatch):
    """Whatever interrupts a fork in this process (a failed fork; another signal's handler
    just after fork returned), the stop signals are let through again and a child forked
    meanwhile is killed and reaped."""
    import contextlib
    import warnings

    before = signal.pthread_sigmask(signal.SIG_BLOCK, [])

    def no_fork():
        raise RuntimeError("can't fork at interpreter shutdown")

    monkeypatch.setattr(os, "fork", no_fork)
    with pytest.raises(RuntimeError):
        forking._fork(lambda conn: None)
    assert signal.pthread_sigmask(signal.SIG_BLOCK, []) == before
    monkeypatch.undo()

    children = []
    real_fork = os.fork

    def fork():
        pid = real_fork()
        if pid:
            children.append(pid)
        return pid

    @contextlib.contextmanager
    def interrupted_after():  # as an alarm's handler raising once fork has returned
        yield
        if os.getpid() == me:
            raise TimeoutError("an alarm's handler")

    me = os.getpid()
    monkeypatch.setattr(os, "fork", fork)
    monkeypatch.setattr(warnings, "catch_warnings", interrupted_after)
    with pytest.raises(TimeoutError):
        forking._fork(lambda conn: conn.recv())  # the child would wait for work
    assert signal.pthread_sigmask(signal.SIG_BLOCK, []) == before
    with pytest.raises(ChildProcessError):  # killed and reaped already
        os.waitpid(children[0], os.WNOHANG)


def test_a_worker_runs_calls_in_order_and_a_killed_one_is_said(forks):
    with forking.Worker() as worker:
        worker.submit(divmod, 17, 5)
        worker.submit(os.getpid)
        assert worker.receive() == (3, 2)
        assert worker.receive() == worker.pid != os.getpid()
        os.kill(worker.pid, signal.SIGKILL)
        os.waitpid(worker.pid, 0)
        with pytest.raises(forking.WorkerLost, match=str(worker.pid)):
            worker.receive()


def test_a_line_worker_does_not_fork_and_one_process_only_while_it_runs(monkeypatch):
    from kinetime.line.executor import executor

    monkeypatch.setattr(forking, "_enabled", True)
    with executor(workers=1):
        assert not forking._enabled
    assert forking._enabled
    forking.disable()  # a pool worker's initializer
    assert not forking.available()


@pytest.fixture(scope="module")
def problem():
    return feeder5_problem()


def test_the_search_chooses_the_same_forked_or_not(problem, forks, monkeypatch):
    """The example's two districts' tasks, the largest first, taken by this process and a
    forked one as each is free; the choice, its scores and the counts are those of one
    process."""
    from kinetime.allocation.search import Window, _in_order, _tasks, largest_ignore, search

    prob, cell = problem
    dt = prob.trajectory.dt
    forks_made = []
    fork = forking._fork
    monkeypatch.setattr(forking, "_fork", lambda child: forks_made.append(1) or fork(child))
    asked = []
    ask = forking.Forked.ask
    monkeypatch.setattr(forking.Forked, "ask", lambda f, m: asked.append(m) or ask(f, m))
    forked = search(prob, list(cell.districts), dt)
    assert forks_made == [1]  # the second lane ran in a forked process
    # which then measured the verdict's whole refit, as this process would have
    assert [params for params, _ in asked] == [forked.params]
    from kinetime.method import standards

    chosen = prob.refit(prob.timing(forked.params)).spline  # kept as measure's: finish reuses it
    assert standards.measure_key(chosen, dt) in standards._MEASURED.kept
    monkeypatch.setattr(forking, "_enabled", False)
    alone = search(prob, list(cell.districts), dt)
    assert forked.params == alone.params
    a, b = forked.report, alone.report
    assert a.verdict.f2_score == b.verdict.f2_score
    for name in ("I", "III"):
        assert a.verdict.standards[name].as_dict() == b.verdict.standards[name].as_dict()
    assert (
        (a.candidates, a.candidates_with_ik, a.candidates_judged)
        == (
            b.candidates,
            b.candidates_with_ik,
            b.candidates_judged,
        )
        == (52, 8, 1)
    )
    assert a.f2_score_given == b.f2_score_given and a.f2_score_chosen == b.f2_score_chosen
    assert [r.f2_change_chosen for r in a.districts] == [r.f2_change_chosen for r in b.districts]
    base = prob.timing(list(cell.districts))
    windows = [Window(prob, d, largest_ignore(prob, base, k)) for k, d in enumerate(base.districts)]
    assert [w.district.intervals for w in windows] == [460, 1076]
    assert _in_order(_tasks(windows, True, prob.trajectory.n_samples)) == [
        ("normal", 1),
        ("normal", 0),
        ("warp", 1),
        ("given", 0),
        ("warp", 0),
    ]
    assert _in_order([("a", 2), ("b", 4), ("c", 4), ("d", 3)]) == ["b", "c", "d", "a"]


def test_a_helper_s_figures_of_another_refit_are_not_taken(problem, forks):
    """The verdict's helper answers with another spline's key, or with no figures: the whole
    refit is measured here, and the verdict is the one made without a helper."""
    from kinetime.allocation.verdict import judge, measured_refit

    prob, cell = problem
    dt = prob.trajectory.dt
    params = list(cell.districts)
    alone = judge(prob, params, dt)

    def elsewhere(message):
        key, figures = measured_refit(prob, message)
        return b"another spline", figures

    for then in (elsewhere, lambda message: (b"", None)):
        with forking.fork_call(lambda: None, then=then) as helper:
            helper.result()
            verdict = judge(prob, params, dt, helper=helper)
        assert verdict.f2_score == alone.f2_score
        for name in ("I", "III"):
            assert verdict.standards[name].as_dict() == alone.standards[name].as_dict()


def _fails_to_draw(specs):
    raise TimeoutError("Lock error: Matplotlib failed to acquire the following lock file")


def test_the_figure_worker_draws_what_this_process_draws(forks, monkeypatch):
    from kinetime.cell import read_cell
    from kinetime.figure_workers import FigureWorkers, _render_split
    from kinetime.method.trajectory import read_trajectory
    from kinetime.plots import draw_plots, figure_specs
    from kinetime.run.pipeline import retime

    example = ROOT / "examples" / "feeder5"
    with FigureWorkers() as figures:
        assert figures.worker is not None
        result = retime(
            read_trajectory(example / "traj.csv"),
            read_cell(example / "cell.toml"),
            robot=ROOT / "robots" / "feeder5.urdf",
        )
        drawn = figures.draw(result)()
        here = draw_plots(result)
        assert drawn == here  # byte for byte
        os.kill(figures.worker.pid, signal.SIGKILL)  # lost: the figures are drawn here instead
        os.waitpid(figures.worker.pid, 0)
        assert figures.draw(result)() == here

    import kinetime.figure_workers as workers

    render, workers._render = workers._render, _fails_to_draw  # the worker forks with it
    try:
        with FigureWorkers() as figures:
            assert figures.worker is not None
            assert figures.draw(result)() == here  # failed there: drawn here
    finally:
        workers._render = render

    # the worker draws one share and forks for the other, though it is itself forked
    forks_made = []
    fork = forking._fork
    monkeypatch.setattr(forking, "_fork", lambda child: forks_made.append(1) or fork(child))
    monkeypatch.setattr(forking, "_enabled", False)  # as in a forked process
    specs = figure_specs(result)
    assert _render_split(specs, forking.balanced([s.panels for s in specs])) == here
    assert len(forks_made) == 1


def _sweep_of_the_example():
    from kinetime.cell import read_cell
    from kinetime.method.trajectory import read_trajectory
    from kinetime.run.pipeline import retime

    example = ROOT / "examples" / "feeder5"
    result = retime(
        read_trajectory(example / "traj.csv"),
        read_cell(example / "cell.toml"),
        robot=ROOT / "robots" / "feeder5.urdf",
    )
    return result.collision.sweep


def _same_sweeps(forked, alone) -> None:
    assert (forked.exact_queries, forked.mesh_queries) == (alone.exact_queries, alone.mesh_queries)
    assert forked.pairs == alone.pairs  # every pair: clearance, time, margin, how measured
    assert len(forked.pairs) == 126
    assert forked.interference.keys() == alone.interference.keys()
    for die, data in alone.interference.items():
        for key, values in data.items():
            assert np.array_equal(forked.interference[die][key], values, equal_nan=True)


def test_the_sweep_measures_the_same_forked_or_not(forks, monkeypatch, tmp_path):
    """Standard II of the example: the other bodies' owners (two presses, two neighbours) and
    the interference diagram shared between two lanes, the second forked, each placing and
    screening what it takes; every pair's figure, the query counts and the diagram are those
    of one process."""
    import time

    import kinetime.cell.collision as collision

    forks_made, taken_there = [], tmp_path / "owners"
    fork = forking._fork
    parent = os.getpid()
    monkeypatch.setattr(forking, "_fork", lambda child: forks_made.append(1) or fork(child))
    ready = collision._Bodies.ready

    def said_ready(self, ids):
        owner = self.scene.tracks[ids[0]].owner if ids else "robot"
        if os.getpid() != parent and owner != "robot":  # the forked lane's, written down
            with taken_there.open("a") as f:
                f.write(owner + "\n")
        elif owner != "robot" and not self.placed - set(self.scene.robot):
            time.sleep(0.3)  # this lane's first owner is slow: the forked lane takes others
        return ready(self, ids)

    monkeypatch.setattr(collision._Bodies, "ready", said_ready)
    forked = _sweep_of_the_example()
    assert len(forks_made) == 2  # the search's second lane and the sweep's
    assert 1 <= len(taken_there.read_text().split()) <= 3
    monkeypatch.setattr(forking, "_enabled", False)
    alone = _sweep_of_the_example()
    _same_sweeps(forked, alone)


def test_a_forked_sweep_keeps_the_motions_and_takes_any_placements(forks, monkeypatch):
    """A sweep of two lanes with a motion cache of every body, and with a scene whose
    placements take ``out`` by keyword only or not at all: the figures of one process."""
    from kinetime.cell.collision import MotionCache, sweep
    from kinetime.cell.scene import Scene, build_scene
    from kinetime.method.spline import fit_periodic

    prob, cell = feeder5_problem()
    q = prob.samples[:, prob.n_channels :]
    period = prob.trajectory.dt * len(q)
    times = np.arange(len(q)) * prob.trajectory.dt
    joints = fit_periodic(times, q, period, prob.drift[prob.n_channels :])
    scene = build_scene(prob.robot, joints, cell, period)
    grid = np.arange(0, period, 4 * prob.trajectory.dt)
    place = scene._placements

    def keyword_only(times, only=None, *, out=None):
        return place(times, only, out)

    def without_out(times, only=None):
        return place(times, only)

    def swept(placements, motions=None):
        return sweep(
            Scene(scene.tracks, placements),
            grid,
            cell.safety_margin,
            cell.pairs,
            period,
            motions=motions,
        )

    forks_made = []
    fork = forking._fork
    monkeypatch.setattr(forking, "_fork", lambda child: forks_made.append(1) or fork(child))
    every = MotionCache(range(len(scene.tracks)))
    forked = [swept(place, every), swept(keyword_only), swept(without_out)]
    assert len(forks_made) == 3
    assert set(every.found) >= set(scene.robot)  # the bodies screened here are kept
    monkeypatch.setattr(forking, "_enabled", False)
    alone = swept(place, MotionCache(range(len(scene.tracks))))
    for one in forked:
        assert one.pairs == alone.pairs and one.exact_queries == alone.exact_queries


def test_a_lost_sweep_lane_s_owners_are_measured_here(forks, monkeypatch, tmp_path):
    """The sweep's forked lane killed as it takes an owner: this process measures what it
    took, with the same figures."""
    import kinetime.cell.collision as collision

    parent, marker = os.getpid(), tmp_path / "died"
    ready = collision._Bodies.ready
    here = set()

    def dies_there(self, ids):  # the forked lane dies as it takes its first owner
        owner = self.scene.tracks[ids[0]].owner if ids else "robot"
        if owner != "robot" and os.getpid() != parent:
            marker.write_text(owner)
            os.kill(os.getpid(), signal.SIGKILL)
        here.add(owner)
        return ready(self, ids)

    monkeypatch.setattr(collision._Bodies, "ready", dies_there)
    lost = _sweep_of_the_example()
    assert marker.read_text() in here  # the owner it took was measured here
    assert here - {"robot"} == {"press-1", "press-2", "feeder-upstream", "feeder-downstream"}
    monkeypatch.setattr(forking, "_enabled", False)
    alone = _sweep_of_the_example()
    _same_sweeps(lost, alone)


def test_a_background_worker_gives_its_core_way(monkeypatch):
    """The figure worker, importing matplotlib while the retime runs, does not keep the
    search's second lane from a core: it runs at a lower priority and is not counted."""
    monkeypatch.setattr(forking, "_runnable", lambda: 2)  # this process and the worker
    monkeypatch.setattr(forking, "_cores", lambda: 2)
    monkeypatch.setattr(forking, "_background", {4242})
    monkeypatch.setattr(forking, "_running", lambda pid: pid == 4242)
    assert forking._idle_cores() == 1
    monkeypatch.setattr(forking, "_running", lambda pid: False)  # asleep: another process runs
    assert forking._idle_cores() == 0


def test_the_figure_worker_runs_at_a_lower_priority(forks):
    from kinetime.figure_workers import FigureWorkers

    with FigureWorkers() as figures:
        worker = figures.worker
        assert worker.pid in forking._background
        worker.submit(os.nice, 0)
        assert worker.receive() == os.nice(0) + forking.BACKGROUND_NICE
    assert not forking._background


def _may_leave_the_idle_class() -> bool:
    import resource

    soft, _ = resource.getrlimit(resource.RLIMIT_NICE)
    return os.geteuid() == 0 or soft == resource.RLIM_INFINITY or soft >= 10


@pytest.mark.skipif(not hasattr(os, "SCHED_IDLE"), reason="no SCHED_IDLE here")
def test_a_background_worker_preloads_on_idle_cores_and_works_in_the_normal_class(forks):
    """Its preload takes only idle cores (it overlaps this process's work); the calls this
    process then waits for run in the normal class, at nice 10."""
    if not _may_leave_the_idle_class():
        pytest.skip("this process may not return a worker from the idle class")
    started = time.perf_counter()
    with forking.Worker(lambda: time.sleep(0.3), background=True) as worker:
        while os.sched_getscheduler(worker.pid) != os.SCHED_IDLE:  # set as it starts
            assert time.perf_counter() - started < 5
            time.sleep(0.005)
        worker.submit(os.sched_getscheduler, 0)
        assert worker.receive() == os.SCHED_OTHER
        assert os.sched_getscheduler(worker.pid) == os.SCHED_OTHER
        worker.submit(os.nice, 0)
        assert worker.receive() == os.nice(0) + forking.BACKGROUND_NICE


@pytest.mark.skipif(not hasattr(os, "SCHED_IDLE"), reason="no SCHED_IDLE here")
def test_a_worker_that_could_not_leave_the_idle_class_never_enters_it(forks, monkeypatch):
    """An unprivileged process within RLIMIT_NICE 0 (a desktop's default) cannot take a
    process out of SCHED_IDLE: its worker stays in the normal class, at nice 10."""
    import resource

    monkeypatch.setattr(os, "geteuid", lambda: 1000)
    monkeypatch.setattr(resource, "getrlimit", lambda _which: (0, 0))
    with forking.Worker(lambda: time.sleep(0.1), background=True) as worker:
        time.sleep(0.05)  # in the preload
        assert os.sched_getscheduler(worker.pid) == os.SCHED_OTHER
        worker.submit(os.sched_getscheduler, 0)
        assert worker.receive() == os.SCHED_OTHER


def test_auto_press_phases_are_chosen_the_same_forked_or_not(forks, monkeypatch):
    """Both presses of the example set to "auto": one chosen in each lane; the same phases,
    ranges and binding pairs as in one process."""
    import re

    from kinetime.cell.reader import parse_cell
    from kinetime.cell.toml import tomllib
    from kinetime.method.trajectory import read_trajectory
    from kinetime.run.pipeline import retime

    example = ROOT / "examples" / "feeder5"
    text = re.sub(r"phase_deg = [0-9.]+", 'phase_deg = "auto"', (example / "cell.toml").read_text())
    cell = parse_cell(tomllib.loads(text), example / "cell.toml")

    def phases():
        result = retime(
            read_trajectory(example / "traj.csv"), cell, robot=ROOT / "robots/feeder5.urdf"
        )
        return result.collision.phases

    forks_made = []
    fork = forking._fork
    monkeypatch.setattr(forking, "_fork", lambda child: forks_made.append(1) or fork(child))
    forked = phases()
    assert len(forks_made) == 3  # the search's, the phases', the sweep's second lanes
    monkeypatch.setattr(forking, "_enabled", False)
    assert forked == phases()
    assert [c.station for c in forked] == ["press-1", "press-2"]
