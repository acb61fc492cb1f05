"""Work done in a forked process, its result sent back through a pipe.

A retime runs on one core; a second core that nothing else is using can do an independent part
of the work meanwhile (the figures, a share of the search and of the sweep). ``fork`` gives the
child this process's memory as it is (the prepared problem, the robot), so nothing is pickled on
the way in; only results come back pickled. Where ``fork`` is missing (Windows; macOS, where it
is unsafe), where no core is idle (another process of ours would only slow this one), inside a
child, in a process with other threads (forking those is unsafe: a Dask worker's tasks), or
where the cores are already shared out (a line's workers: :func:`disable`), the same calls run
in this process instead, with the same results.
"""

from __future__ import annotations

import os
import pickle
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from multiprocessing.connection import Connection, Pipe
from typing import Any

_enabled = True


def disable() -> None:
    """Run everything in this process from now on (a pool's worker: the pool uses the cores)."""
    global _enabled
    _enabled = False


@contextmanager
def disabled() -> Iterator[None]:
    """Run everything in this process while in the context (``kinetime line --workers 1``)."""
    global _enabled
    before, _enabled = _enabled, False
    try:
        yield
    finally:
        _enabled = before


def available() -> bool:
    """Whether a forked process can run work beside this one: on a core no other process is
    running on now (where none is, a second process of ours would only slow this one)."""
    return (
        _enabled
        and hasattr(os, "fork")
        and sys.platform.startswith("linux")
        and threading.active_count() == 1
        and _idle_cores() >= 1
    )


def _idle_cores() -> int:
    """Cores beyond this process's that no runnable process holds now (Linux's count of
    runnable tasks in /proc/loadavg, this one included)."""
    try:
        with open("/proc/loadavg") as f:
            runnable = int(f.read().split()[3].split("/")[0])
    except (OSError, ValueError, IndexError):
        return 0
    return _cores() - max(runnable, 1)


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def balanced(work: list[float], lanes: int = 2) -> list[list[int]]:
    """Indices of work items in ``lanes`` lanes of about equal total work: the largest first,
    each to the lane with the least so far (the first lane on a tie). Each lane's indices are
    in increasing order."""
    out: list[list[int]] = [[] for _ in range(lanes)]
    loads = [0.0] * lanes
    for i in sorted(range(len(work)), key=lambda i: -work[i]):
        lane = loads.index(min(loads))
        out[lane].append(i)
        loads[lane] += work[i]
    return [sorted(lane) for lane in out]


class Worker:
    """A forked process that runs the calls it is sent, one at a time, in order.

    Args:
        preload: run first in the worker (say, imports its calls need), while this process goes
            on; None for nothing.

    Calls are pickled by reference (module-level functions) with their arguments; results come
    back in the order sent. Use as a context manager (or :meth:`close`): the worker exits when
    this process closes it or dies.
    """

    def __init__(self, preload: Callable[[], Any] | None = None) -> None:
        self.pid, self._conn = _fork(lambda conn: _serve(conn, preload))

    def __enter__(self) -> Worker:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def submit(self, fn: Callable, *args) -> None:
        """Send a call; :meth:`receive` returns its result, in turn. (The worker's answer waits
        in the pipe until received: send no second call whose size could fill the pipe before
        receiving the first's.)"""
        self._conn.send((fn, args))

    def receive(self) -> Any:
        """The next call's result; re-raises its exception here.

        Raises:
            WorkerLost: the worker died (killed, out of memory) before answering.
        """
        return _received(self._conn, self.pid)

    def close(self, kill: bool = False) -> None:
        """Stop the worker and wait for it; ``kill`` stops it at once, mid-call or mid-preload
        (its answers are no longer wanted)."""
        if self._conn.closed:
            return
        try:
            if kill:
                os.kill(self.pid, signal.SIGKILL)
            else:
                self._conn.send(None)
        except OSError:
            pass
        _reap(self._conn, self.pid)


def fork_call(fn: Callable[[], Any]) -> Callable[[], Any]:
    """Start ``fn()`` in a forked process, which sees this process's memory as it is now (so
    ``fn`` may be any closure); the returned call waits for its result. Without :func:`available`
    forks, the returned call is ``fn`` itself: it runs when waited for."""
    if not available():
        return fn
    pid, conn = _fork(lambda c: _reply(c, fn))

    def wait() -> Any:
        try:
            return _received(conn, pid)
        finally:
            _reap(conn, pid)

    return wait


class WorkerLost(RuntimeError):
    """A forked process died before it answered."""


def _fork(child: Callable[[Connection], None]) -> tuple[int, Connection]:
    """Fork; the child runs ``child(its end of a pipe)`` and ends with ``os._exit`` (none of
    this process's exit handlers or buffered output run twice). Returns the child's pid and
    this process's end."""
    ours, theirs = Pipe()
    pid = os.fork()
    if pid == 0:
        global _enabled
        _enabled = False  # a child does not fork again
        code = 1
        try:
            ours.close()
            signal.signal(signal.SIGINT, signal.SIG_IGN)  # the main process handles it
            for sig in (signal.SIGTERM, signal.SIGHUP):
                signal.signal(sig, signal.SIG_DFL)
            child(theirs)
            code = 0
        finally:  # whatever happened, never run on as a copy of the main process
            os._exit(code)
    theirs.close()
    return pid, ours


def _serve(conn: Connection, preload: Callable[[], Any] | None) -> None:
    """A :class:`Worker`'s loop: calls until told to stop or the main process goes away."""
    try:
        if preload is not None:
            preload()
        while (message := conn.recv()) is not None:
            fn, args = message
            _reply(conn, lambda fn=fn, args=args: fn(*args))
    except (EOFError, OSError):  # the main process went away
        pass


def _reply(conn: Connection, fn: Callable[[], Any]) -> None:
    """Send ``(True, fn())``, or ``(False, the exception)`` for it to be raised there."""
    try:
        reply = (True, fn())
    except Exception as exc:
        reply = (False, exc)
    try:
        data = pickle.dumps(reply)
        pickle.loads(data)  # an exception whose class cannot be rebuilt from its args
    except Exception as exc:
        data = pickle.dumps((False, RuntimeError(f"{reply[1]!r} (not sent back whole: {exc})")))
    conn.send_bytes(data)


def _received(conn: Connection, pid: int) -> Any:
    try:
        ok, value = pickle.loads(conn.recv_bytes())
    except (EOFError, OSError) as exc:
        raise WorkerLost(f"the forked process {pid} ended before it answered") from exc
    if not ok:
        raise value
    return value


def _reap(conn: Connection, pid: int) -> None:
    conn.close()
    try:
        os.waitpid(pid, 0)
    except ChildProcessError:
        pass
