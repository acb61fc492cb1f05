"""Work done in a forked process, its result sent back through a pipe.

A retime runs on one core; a second core that nothing else is using can do an independent part
of the work meanwhile (the figures, a share of the search and of the sweep). ``fork`` gives the
child this process's memory as it is (the prepared problem, the robot), so nothing is pickled on
the way in; only results come back pickled. The same calls run in this process instead, with the
same results, where ``fork`` is missing (Windows; macOS, where it is unsafe) or fails, where no
core is idle (another process of ours would only slow this one), inside a child, in a process
with other Python threads (forking those is unsafe: a Dask worker's tasks, a user's threaded
program), where the cores are already shared out (a line's workers: :func:`disable`), or where
the environment says ``KINETIME_FORK=0``. A child dies with this process (Linux's parent-death
signal) and is killed when its result is no longer wanted (an error, an interrupt).
"""

from __future__ import annotations

import ctypes
import os
import pickle
import signal
import sys
import threading
import traceback
import warnings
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
    """Whether a forked process can run work beside this one now (see the module's
    description)."""
    return _enabled and _can_fork() and _idle_cores() >= 1


def _can_fork() -> bool:
    """Whether this process may fork at all: Linux, no other Python thread, and not
    ``KINETIME_FORK=0``."""
    return (
        os.environ.get("KINETIME_FORK", "1") != "0"
        and hasattr(os, "fork")
        and sys.platform.startswith("linux")
        and threading.active_count() == 1
    )


#: Reads of the runnable count: a core is idle if it is at any of them (a process that holds a
#: core holds it at every read; one that only woke up for a moment does not).
READS = 3


def _idle_cores() -> int:
    """Cores beyond this process's that no other process holds (this process's CPUs, within
    its cgroup's CPU quota, less the runnable tasks of /proc/loadavg, this one included; our
    own background workers yield theirs: :class:`Worker` ``background``)."""
    runnable = min(_runnable() for _ in range(READS)) - sum(map(_running, _background))
    return _cores() - max(runnable, 1)


#: The pids of this process's background workers (see :class:`Worker`).
_background: set[int] = set()


def _running(pid: int) -> bool:
    """Whether process ``pid`` is running or runnable now (its state in /proc)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] == "R"
    except (OSError, IndexError):
        return False


def _runnable() -> int:
    try:
        with open("/proc/loadavg") as f:
            return int(f.read().split()[3].split("/")[0])
    except (OSError, ValueError, IndexError):
        return sys.maxsize


def _cores() -> int:
    """The CPUs this process may run on, within its cgroup's quota (``cpu.max``)."""
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        cores = os.cpu_count() or 1
    try:
        with open("/sys/fs/cgroup/cpu.max") as f:
            quota, period = f.read().split()[:2]
        if quota != "max":
            cores = min(cores, max(1, int(int(quota) // int(period))))
    except (OSError, ValueError):
        pass
    return cores


class Tokens:
    """Task numbers ``0 .. n - 1`` that this process and processes forked from it take in
    turn, each the next one no lane has taken (two bytes of a pipe each, all written before any
    is read, so each read takes one whole number): two lanes then share uneven work as it
    comes, whichever runs faster or starts later. A context manager; every lane's :meth:`take`
    ends once all are taken.

    Args:
        n: the tasks' count, at most :data:`MAX_TOKENS`, in the order they are to be taken (the
            largest first balances best).
    """

    def __init__(self, n: int) -> None:
        if not 0 <= n <= MAX_TOKENS:
            raise ValueError(f"0 to {MAX_TOKENS} tasks, not {n}")
        self._read, write = os.pipe()
        try:  # within a pipe's buffer (64 KiB): the write never waits for a reader
            os.write(write, b"".join(i.to_bytes(2, "little") for i in range(n)))
        finally:
            os.close(write)  # no writer left: a read of the empty pipe ends

    def take(self) -> Iterator[int]:
        """The next task numbers, until none is left."""
        while self._read is not None:
            token = os.read(self._read, 2)
            if not token:
                return
            yield int.from_bytes(token, "little")

    def close(self) -> None:
        if self._read is not None:
            os.close(self._read)
            self._read = None

    def __enter__(self) -> Tokens:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


#: The most tasks :class:`Tokens` shares out (two bytes each in a pipe's 64 KiB buffer).
MAX_TOKENS = 32768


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
        background: the worker's work can wait (the figures, needed last): it runs at a lower
            priority (nice 10) and gives way to this process and its other forks, which do
            not count it as holding a core. Until its first call it runs only on idle cores
            (Linux's ``SCHED_IDLE``: a preload overlapping this process's work takes none of
            its time) where it may then leave that class (as root, or with ``RLIMIT_NICE``
            allowing nice 10): a process that cannot leave it could wait for idle cores
            while this one waits for it.

    Calls are pickled by reference (module-level functions) with their arguments; results come
    back in the order sent. Use as a context manager (or :meth:`close`).

    Raises:
        OSError: the fork failed (no worker: do the work here).
    """

    def __init__(self, preload: Callable[[], Any] | None = None, background: bool = False) -> None:
        self.pid, self._conn = _fork(lambda conn: _serve(conn, preload, background))
        self.background = background
        if background:
            _background.add(self.pid)

    def __enter__(self) -> Worker:
        return self

    def __exit__(self, *exc) -> None:
        self.close(kill=exc[0] is not None)

    def submit(self, fn: Callable, *args) -> None:
        """Send a call; :meth:`receive` returns its result, in turn. The send waits while the
        worker is busy (a large message fills the pipe); the worker's answer waits in the pipe
        until received, so send no second call before receiving a large answer. A background
        worker leaves the idle class first (this process waits for it from now on)."""
        if self.background:
            _leave_idle_class(self.pid)
        self._conn.send((fn, args))

    def receive(self) -> Any:
        """The next call's result; re-raises its exception here.

        Raises:
            WorkerLost: the worker died (killed, out of memory) before answering.
        """
        return _received(self._conn, self.pid)

    def close(self, kill: bool = False) -> None:
        """Stop the worker and wait for it; ``kill`` stops it at once, mid-call or mid-preload
        (its answers are no longer wanted): a background worker by SIGTERM, on which it
        unwinds (a lock file it holds, such as matplotlib's font cache's, is removed), another
        by SIGKILL."""
        if self._conn.closed:
            return
        try:
            if kill:
                if self.background:  # its unwinding is waited for: not on idle cores only
                    _leave_idle_class(self.pid)
                os.kill(self.pid, signal.SIGTERM if self.background else signal.SIGKILL)
            else:
                self._conn.send(None)
        except OSError:
            pass
        _background.discard(self.pid)
        _reap(self._conn, self.pid)


class Forked:
    """:func:`fork_call`'s handle: :meth:`result` waits for the call's result. As a context
    manager, leaving it without the result (an error, an interrupt) kills the child; a child
    that serves (``then``) is killed on leaving, its work done."""

    def __init__(
        self, fn: Callable[[], Any], granted: bool = False, then: Callable[[Any], Any] | None = None
    ) -> None:
        self._fn, self._then = fn, then
        self._child: tuple[int, Connection] | None = None
        self._serving = False
        child = (lambda c: _reply(c, fn)) if then is None else (lambda c: _reply_then(c, fn, then))
        if _can_fork() if granted else available():
            try:
                self._child = _fork(child)
            except OSError:  # no fork now (EAGAIN, ENOMEM): the call runs here, when waited for
                self._child = None

    @property
    def forked(self) -> bool:
        return self._child is not None

    def __enter__(self) -> Forked:
        return self

    def __exit__(self, *exc) -> None:
        self._stop()

    def result(self) -> Any:
        """The call's result (computed here when no child runs it, or the child was lost)."""
        if self._child is None:
            return self._fn()
        pid, conn = self._child
        try:
            value = _received(conn, pid)
        except WorkerLost:  # killed (out of memory, say): the same work, here
            self._stop()
            return self._fn()
        except BaseException:
            self._stop()
            raise
        if self._then is None:
            _reap(conn, pid)
            self._child = None
        else:
            self._serving = True
        return value

    def ask(self, message: Any) -> bool:
        """Send ``message`` to the child, which serves it after the call (``then(message)``,
        computed there meanwhile): False when no child serves now (none was forked, its call's
        result was not taken yet, or it was lost), and nothing was sent. :meth:`answer` takes
        the reply; ask again only after that."""
        if not self._serving or self._child is None:
            return False
        try:
            data = pickle.dumps(message)
        except Exception:  # noqa: BLE001 - it cannot be sent: the work is done here, as unforked
            return False
        try:
            self._child[1].send_bytes(data)
        except OSError:
            self._stop()
            return False
        return True

    def answer(self) -> Any:
        """The reply to the message sent (:meth:`ask`); re-raises its exception here.

        Raises:
            WorkerLost: the child died before it answered (it serves no more).
        """
        pid, conn = self._child
        try:
            return _received(conn, pid)
        except WorkerLost:
            self._stop()
            raise

    def _stop(self) -> None:
        self._serving = False
        if self._child is not None:
            pid, conn = self._child
            self._child = None
            try:
                os.kill(pid, signal.SIGKILL)
            except OSError:
                pass
            _reap(conn, pid)


def fork_call(
    fn: Callable[[], Any], granted: bool = False, then: Callable[[Any], Any] | None = None
) -> Forked:
    """Start ``fn()`` in a forked process, which sees this process's memory as it is now (so
    ``fn`` may be any closure); ``.result()`` waits for it. Without :func:`available` forks,
    ``fn()`` runs in this process when ``.result()`` is asked for. Use the handle as a context
    manager, so that a child whose result is not taken is stopped.

    ``granted``: the core is this process's already (a worker that was started for work it
    now splits in two, the main process waiting): fork wherever forking is possible, a forked
    process too, without the idle-core check.

    ``then``: once its result is sent, the child goes on serving: each message this process
    sends (:meth:`Forked.ask`, pickled) it answers with ``then(message)`` (a closure too, made
    before the fork), in a process whose memory is warm from ``fn``, until the handle is left.
    """
    return Forked(fn, granted, then)


class WorkerLost(RuntimeError):
    """A forked process died before it answered."""


_PR_SET_PDEATHSIG = 1


def _fork(child: Callable[[Connection], None]) -> tuple[int, Connection]:
    """Fork; the child runs ``child(its end of a pipe)`` and ends with ``os._exit`` (none of
    this process's exit handlers or buffered output run twice). Returns the child's pid and
    this process's end.

    Raises:
        OSError: the fork failed (both ends closed).
    """
    ours, theirs = Pipe()
    parent = os.getpid()
    # the signals wait until the child has its own handlers: one that came first would run
    # this process's (the command's: unwind and return), and the child would go on as a copy
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, _STOPPING)
    pid = -1
    try:
        with warnings.catch_warnings():
            # Python 3.12+ warns of any OS thread; ours are OpenBLAS's, which handles fork
            # (pthread_atfork); Python threads are never forked (available())
            warnings.simplefilter("ignore", DeprecationWarning)
            pid = os.fork()
        if pid == 0:
            _child(child, ours, theirs, parent, mask)  # never returns
    except BaseException:
        if os.getpid() != parent:  # the child, stopped by another signal's handler
            _exit(1)
        if pid > 0:  # forked, then interrupted here: the child is not wanted
            _kill(pid)
        ours.close()
        theirs.close()
        raise
    finally:
        if os.getpid() == parent:
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)
    theirs.close()
    return pid, ours


def _child(child: Callable[[Connection], None], ours, theirs, parent: int, mask) -> None:
    """The forked process: its own handlers, then ``child(theirs)``; it exits, whatever
    happens."""
    global _enabled
    _enabled = False  # a child does not fork again
    code = 1
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # the main process handles it
        for sig in (signal.SIGTERM, signal.SIGHUP):
            signal.signal(sig, signal.SIG_DFL)
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        _die_with(parent)
        ours.close()
        child(theirs)
        code = 0
    finally:  # never run on as a copy of the main process
        _exit(code)


def _kill(pid: int) -> None:
    """Kill a child and wait for it (no zombie left)."""
    try:
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
    except OSError:
        pass


#: The signals that stop a process, held back in a fork until the child has its handlers.
_STOPPING = {signal.SIGTERM, signal.SIGHUP, signal.SIGINT}


def _exit(code: int) -> None:
    """``os._exit(code)``, even if a signal handler raises on the way (a stop arriving as the
    child ends: its exception would unwind the copy of the main process's stack)."""
    while True:
        try:
            os._exit(code)
        except BaseException:  # noqa: BLE001, S112 - only exiting matters here
            continue


def _unwind(signum, _frame) -> None:
    raise SystemExit(128 + signum)


def _die_with(parent: int, sig: int = signal.SIGKILL) -> None:
    """In a child: get ``sig`` when the parent dies (killed, out of memory), so no child runs
    on holding a copy of its memory and its files (the output folder's lock)."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, int(sig), 0, 0, 0)
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent:  # the parent died before the signal was asked for
        os._exit(1)


def _serve(conn: Connection, preload: Callable[[], Any] | None, background: bool) -> None:
    """A :class:`Worker`'s loop: calls until told to stop or the main process goes away."""
    _background.clear()  # the main process's, not this one's
    if background:
        os.nice(BACKGROUND_NICE)
        _enter_idle_class()
        signal.signal(signal.SIGTERM, _unwind)  # stopped or orphaned: unwind, then exit
        _die_with(os.getppid(), signal.SIGTERM)
    try:
        if preload is not None:
            preload()
        while (message := conn.recv()) is not None:
            fn, args = message
            _reply(conn, lambda fn=fn, args=args: fn(*args))
    except (EOFError, OSError):  # the main process went away
        pass


#: The nice value a background worker runs at.
BACKGROUND_NICE = 10


def _enter_idle_class() -> None:
    """Put this thread in Linux's ``SCHED_IDLE`` class (it runs where no other task wants the
    core) if the main process may return it to the normal class at :data:`BACKGROUND_NICE`
    (:func:`_leave_idle_class`; an unprivileged process may leave it only within its
    ``RLIMIT_NICE``)."""
    import resource

    if not hasattr(os, "SCHED_IDLE"):
        return
    soft, _ = resource.getrlimit(resource.RLIMIT_NICE)
    if os.geteuid() == 0 or soft == resource.RLIM_INFINITY or soft >= 20 - BACKGROUND_NICE:
        try:
            os.sched_setscheduler(0, os.SCHED_IDLE, os.sched_param(0))
        except OSError:  # refused: nice 10 in the normal class, as elsewhere
            pass


def _leave_idle_class(pid: int) -> None:
    """Process ``pid`` (its main thread) back to the normal class, at the nice value it kept,
    if it is in the idle class (:func:`_enter_idle_class`: it may leave it)."""
    try:
        if os.sched_getscheduler(pid) == os.SCHED_IDLE:
            os.sched_setscheduler(pid, os.SCHED_OTHER, os.sched_param(0))
    except (OSError, AttributeError):  # gone, or no such class here
        pass


def _reply(conn: Connection, fn: Callable[[], Any]) -> None:
    """Send ``(True, fn())``, or ``(False, the exception)`` for it to be raised there, the
    child's traceback in its notes."""
    try:
        conn.send_bytes(pickle.dumps((True, fn())))
        return
    except Exception as exc:  # fn's, or its result would not pickle
        error = exc
    text = "".join(traceback.format_exception(error)).rstrip()
    try:
        data = pickle.dumps((False, error))
        pickle.loads(data)  # an exception whose class cannot be rebuilt from its args
    except Exception as exc:
        message = f"{type(error).__name__}: {str(error)[:500]} (not sent back whole: {exc})"
        data = pickle.dumps((False, RuntimeError(message)))
    conn.send_bytes(data)
    conn.send_bytes(pickle.dumps(text))


def _reply_then(conn: Connection, fn: Callable[[], Any], then: Callable[[Any], Any]) -> None:
    """A serving child (:func:`fork_call` ``then``): ``fn()``'s reply, then ``then``'s to each
    message, until the main process goes away or stops it."""
    _reply(conn, fn)
    try:
        while (message := conn.recv()) is not None:
            _reply(conn, lambda message=message: then(message))
    except (EOFError, OSError):  # the main process went away
        pass


def _received(conn: Connection, pid: int) -> Any:
    try:
        ok, value = pickle.loads(conn.recv_bytes())
        if not ok:
            child_traceback = pickle.loads(conn.recv_bytes())
    except (EOFError, OSError) as exc:
        raise WorkerLost(f"the forked process {pid} ended before it answered") from exc
    if not ok:
        if hasattr(value, "add_note"):
            value.add_note(f"in the forked process {pid}:\n{child_traceback}")
        raise value
    return value


def _reap(conn: Connection, pid: int) -> None:
    conn.close()
    try:
        os.waitpid(pid, 0)
    except ChildProcessError:
        pass
