"""A child process's lifetime tied to its parent's (a line's pool workers, the live viewer's
bridge): the one system call the standard library does not offer."""

from __future__ import annotations

import ctypes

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
