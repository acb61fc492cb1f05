"""The live viewer's meshcat server: bound to one address (127.0.0.1 unless asked), and never
outliving kinetime.

meshcat 0.3.2's own server binds its web port on every interface (tornado's default) while it
prints a 127.0.0.1 URL, and keeps running when its parent is killed. Here the server is run by
``python -m kinetime.view.server --host HOST``: the same bridge with its web port bound to
``HOST`` only, asking the kernel to end it when its parent dies (Linux ``PR_SET_PDEATHSIG``) and
checking for its parent every second besides.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import re
import subprocess
import sys
from pathlib import Path

#: The address the live viewer listens on unless the user asks for another (``--host``).
DEFAULT_HOST = "127.0.0.1"
#: Seconds to wait for the server to say where it listens.
START_TIMEOUT = 20.0


def start_server(host: str = DEFAULT_HOST):
    """A meshcat visualizer connected to a server of its own on ``host`` (free ports).

    Returns:
        ``meshcat.Visualizer``; its ``window.server_proc`` is the server (see :func:`stop`).
    """
    import meshcat

    package_root = Path(__file__).resolve().parents[2]  # so no file of the user's folder
    proc = subprocess.Popen(  # shadows a module the server imports
        [sys.executable, "-m", "kinetime.view.server", "--host", host],
        cwd=package_root,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        stdin=subprocess.DEVNULL,
        text=True,
    )
    zmq_url = web_url = None
    for line in proc.stdout:  # the server prints both before it serves
        zmq_url = _value("zmq_url", line) or zmq_url
        web_url = _value("web_url", line) or web_url
        if zmq_url and web_url:
            break
    if not (zmq_url and web_url):
        stop_process(proc)
        raise RuntimeError("the meshcat server did not start")
    with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL itself
        vis = meshcat.Visualizer(zmq_url=zmq_url)
    vis.window.server_proc, vis.window.web_url = proc, web_url
    return vis


def _value(key: str, line: str) -> str | None:
    m = re.match(rf"^{key}=(.*)$", line.strip())
    return m.group(1) if m else None


def stop(vis) -> None:
    """Terminate a visualizer's server process and wait for it."""
    proc = getattr(getattr(vis, "window", None), "server_proc", None)
    if proc is not None:
        stop_process(proc)


def stop_process(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:  # pragma: no cover - a stuck server
            proc.kill()
            proc.wait()


def _die_with_parent() -> None:
    """Ask Linux to send SIGTERM when the parent exits; elsewhere the poll below serves."""
    try:
        import ctypes
        import signal

        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        pass


def serve(host: str) -> None:
    """Run the bridge with its web port on ``host``; print where it listens."""
    import tornado.ioloop
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class LocalBridge(ZMQWebSocketBridge):
        def make_app(self):
            app = super().make_app()
            listen = app.listen
            app.listen = lambda port, **kw: listen(port, address=self.host, **kw)
            return app

    parent = os.getppid()
    _die_with_parent()
    bridge = LocalBridge(host=host)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)

    def check_parent() -> None:
        if os.getppid() != parent:
            bridge.ioloop.stop()

    tornado.ioloop.PeriodicCallback(check_parent, 1000).start()
    bridge.run()


if __name__ == "__main__":  # pragma: no cover - run as the server's own process
    parser = argparse.ArgumentParser(description="kinetime's local meshcat server")
    parser.add_argument("--host", default=DEFAULT_HOST)
    serve(parser.parse_args().host)
