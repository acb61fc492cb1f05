"""One executor interface for work that fans out (a line's robots, period candidates, several
line files): a ``concurrent.futures`` executor, a local process pool by default, one process
with ``workers=1``, or an existing Dask distributed cluster (``client.get_executor()``).

The work is deterministic and each task is independent, so results do not depend on which
executor runs it or on how many workers it has. Tasks are module-level functions of picklable
arguments (a :class:`~kinetime.line.model.Line` holds paths: on a cluster, every worker must see
the same files at the same paths).
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Iterator
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from contextlib import contextmanager

from ..errors import ConfigError
from ..lifetime import end_with_parent

#: The most local worker processes.
MAX_WORKERS = 256


class InProcess(Executor):
    """Runs each task at once, in this process (``--workers 1``)."""

    def submit(self, fn, /, *args, **kwargs) -> Future:
        future: Future = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # handed to the caller's result(), as a pool would
            future.set_exception(exc)
        return future


def default_workers() -> int:
    """The machine's cores (at least 1)."""
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 1)


@contextmanager
def executor(
    workers: int | None = None, scheduler: str | None = None
) -> Iterator[tuple[Executor, int]]:
    """The executor a line run fans out on, and how many tasks it runs at once.

    Args:
        workers: local worker processes (default: the machine's cores; 1: this process).
        scheduler: a Dask scheduler's address ("tcp://host:8786"); its cluster runs the tasks.

    Raises:
        ConfigError: a worker count below 1, Dask not installed, or no scheduler there.
    """
    if scheduler is not None:
        with _dask(scheduler) as found:
            yield found
        return
    workers = default_workers() if workers is None else workers
    if not 1 <= workers <= MAX_WORKERS:
        raise ConfigError(
            f"= {workers} must be 1 to {MAX_WORKERS} (this machine has {default_workers()} "
            "cores; more workers than tasks only wait)",
            "--workers",
        )
    if workers == 1:
        yield InProcess(), 1
        return
    # fork: the workers start with kinetime, Pinocchio and FCL already imported; each worker
    # retimes in its own process alone (the pool shares out the cores)
    context = multiprocessing.get_context("fork" if os.name == "posix" else "spawn")
    with ProcessPoolExecutor(
        max_workers=workers,
        mp_context=context,
        initializer=end_with_parent,
        initargs=(os.getpid(),),
    ) as pool:
        yield pool, workers


@contextmanager
def _dask(address: str) -> Iterator[tuple[Executor, int]]:
    try:
        from distributed import Client
    except ImportError:
        raise ConfigError(
            "needs Dask: pip install 'kinetime[cluster]' (dask[distributed])", "--scheduler"
        ) from None
    try:
        client = Client(address, timeout=10)
    except (OSError, TimeoutError, ValueError) as exc:
        raise ConfigError(
            f"= {address!r}: no Dask scheduler answers there ({exc}); start one "
            "(dask scheduler) or give its address, e.g. tcp://127.0.0.1:8786",
            "--scheduler",
        ) from None
    try:
        width = max(
            1, sum(w.get("nthreads", 1) for w in client.scheduler_info()["workers"].values())
        )
        yield client.get_executor(), width
    finally:
        client.close()
