"""The live viewer's meshcat server: bound to one address (127.0.0.1 unless asked), and never
outliving kinetime.

meshcat 0.3.2's own server binds its web port on every interface (tornado's default) while it
prints a 127.0.0.1 URL, and keeps running when its parent is killed. Here the server is run by
``python -m kinetime.view.server --host HOST``: the same bridge with its web port bound to
``HOST`` only, asking the kernel to end it when its parent dies (Linux ``PR_SET_PDEATHSIG``) and
checking for its parent every second besides.

Its web port answers only requests whose ``Host`` (and ``Origin``, when a browser sends one)
names this machine's loopback ("localhost", 127.0.0.1, ::1) or the address it was asked to
bind: a page of another site whose name was made to point at 127.0.0.1 (DNS rebinding) gets
403, not the scene.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import ipaddress
import os
import re
import signal
import socket
import subprocess
import sys
from pathlib import Path
from urllib.parse import urlsplit

from ..lifetime import signal_on_parent_death

#: The address the live viewer listens on unless the user asks for another (``--host``).
DEFAULT_HOST = "127.0.0.1"
#: Seconds to wait for the server to say where it listens.
START_TIMEOUT = 20.0


def check_host(host: str) -> None:
    """The live viewer's ``--host``: an address (or a name of one) this machine can listen on.

    Raises:
        ConfigError: empty, not an address nor a known name, or not this machine's (one line).
    """
    from ..errors import ConfigError

    fix = "give an address of this machine, e.g. 127.0.0.1 (the default: this machine only)"
    if not host.strip():
        raise ConfigError(f"= {host!r} is empty; {fix}", "--host")
    try:
        infos = socket.getaddrinfo(host, 0, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)
        family, kind, proto, _, address = infos[0]
    except (OSError, UnicodeError, ValueError, IndexError) as exc:
        reason = getattr(exc, "strerror", None) or type(exc).__name__
        raise ConfigError(
            f"= {host!r} is not an address nor a known host name ({reason}); {fix}", "--host"
        ) from None
    try:
        with socket.socket(family, kind, proto) as sock:
            sock.bind(address)
    except OSError as exc:
        reason = (exc.strerror or type(exc).__name__).lower()
        raise ConfigError(f"= {host!r}: cannot listen there ({reason}); {fix}", "--host") from None


def allowed_name(name: str, bound: str) -> bool:
    """Whether a request's Host or Origin host ``name`` may reach a server bound to ``bound``:
    loopback ("localhost", 127.0.0.0/8, ::1), the bound name itself, or any address literal
    when bound to every interface (a literal cannot be a rebound name)."""
    name, bound = name.strip("[]").lower().rstrip("."), bound.strip("[]").lower()
    if name == "localhost" or name.endswith(".localhost") or (name and name == bound):
        return True
    try:
        address = ipaddress.ip_address(name)
    except ValueError:
        return False
    return address.is_loopback or bound in ("0.0.0.0", "::")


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


def serve(host: str) -> None:
    """Run the bridge with its web port on ``host``; print where it listens."""
    import tornado.ioloop
    import tornado.web
    from meshcat.servers import zmqserver

    class LocalOnly:
        """Refuses (403) a request whose Host names another machine."""

        def prepare(self):
            if not allowed_name(self.request.host_name, host):
                raise tornado.web.HTTPError(403)
            return super().prepare()

    class Files(LocalOnly, zmqserver.StaticFileHandlerNoCache):
        pass

    class Socket(LocalOnly, zmqserver.WebSocketHandler):
        def check_origin(self, origin: str) -> bool:  # called when a browser sends Origin
            return allowed_name(urlsplit(origin).hostname or "", host)

    class LocalBridge(zmqserver.ZMQWebSocketBridge):
        def make_app(self):
            static = {"path": zmqserver.VIEWER_ROOT, "default_filename": zmqserver.VIEWER_HTML}
            app = tornado.web.Application(
                [(r"/static/(.*)", Files, static), (r"/", Socket, {"bridge": self})]
            )
            listen = app.listen
            app.listen = lambda port, **kw: listen(port, address=self.host, **kw)
            return app

    parent = os.getppid()
    signal_on_parent_death(signal.SIGTERM)  # elsewhere than Linux, the poll below serves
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
