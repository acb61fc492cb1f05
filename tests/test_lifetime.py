"""A child's lifetime tied to its parent's (kinetime.lifetime): a line's pool workers."""

import os
import signal
import subprocess
import sys
import time

import pytest

from kinetime.lifetime import signal_on_parent_death

#: A parent that starts a pool worker (the line's initializer) and prints the worker's pid.
PARENT = """
import os, sys, time
from kinetime.lifetime import end_with_parent
from concurrent.futures import ProcessPoolExecutor
pool = ProcessPoolExecutor(1, initializer=end_with_parent, initargs=(os.getpid(),))
print(pool.submit(os.getpid).result(), flush=True)
time.sleep(60)
"""


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="prctl is Linux's")
def test_a_pool_worker_ends_when_its_parent_is_killed():
    assert signal_on_parent_death(0)  # 0: asks for no signal, and the call is accepted
    parent = subprocess.Popen([sys.executable, "-c", PARENT], stdout=subprocess.PIPE, text=True)
    worker = int(parent.stdout.readline())
    assert _alive(worker)
    parent.send_signal(signal.SIGKILL)  # no clean-up of its own runs
    parent.wait()
    deadline = time.monotonic() + 10
    while _alive(worker) and time.monotonic() < deadline:
        time.sleep(0.05)
        try:
            os.waitpid(worker, os.WNOHANG)  # reaped by init, not us; harmless
        except ChildProcessError:
            pass
    assert not _alive(worker)
