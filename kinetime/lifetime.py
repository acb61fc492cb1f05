"""A child process's lifetime tied to its parent's (a line's pool workers, a retime's figure
worker, the live viewer's bridge): the one system call the standard library does not offer."""

from __future__ import annotations

import ctypes
import os
import signal
import threading
import time

#: ``prctl`` option: the signal the kernel sends a process when its parent ends (Linux).
PR_SET_PDEATHSIG = 1


def signal_on_parent_death(signum: int) -> bool:
    """Ask the kernel to send this process ``signum`` when its parent ends (Linux
    ``prctl(PR_SET_PDEATHSIG)``); False where that cannot be asked (not Linux): then the
    caller watches the parent itself."""
    try:
        return ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signum) == 0
    except (OSError, AttributeError):
        return False


def end_with_parent(parent: int) -> None:
    """A pool worker's initializer: the worker ends when the process that made the pool
    ``parent`` ends, even by SIGKILL (Linux ``PR_SET_PDEATHSIG`` with SIGKILL; elsewhere a
    thread that checks the parent every second). A worker only computes (the parent writes
    every file), so ending it at once loses nothing."""
    done = signal_on_parent_death(signal.SIGKILL)
    if os.getppid() != parent:  # the parent ended before the request took hold
        os._exit(1)
    if not done:
        threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()


def _watch_parent(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(1.0)
    os._exit(1)
