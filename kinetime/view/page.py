"""The standalone replay page: one self-contained HTML file, made without any server.

meshcat builds its static page on its server from the scene the visualizer sent it. Here the
visualizer sends to a :class:`RecordingWindow` instead, which keeps the scene tree the way the
server does and writes the same page: the viewer script inline, every scene command as a
``data:`` URL, no network. The ids three.js needs are numbered in order of appearance instead of
meshcat's ``uuid1`` (which carry the host's MAC address and the time), so the same replay gives
a byte-identical page.
"""

from __future__ import annotations

import base64
import re
from pathlib import Path

_UUID = re.compile(r"^[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}$")

#: What every page kinetime writes holds in its first 512 bytes: an existing file without it is
#: never replaced by a page (it may be an input: a mesh, a URDF).
PAGE_MARK = b"<title>kinetime replay</title>"

_PAGE = """<!DOCTYPE html>
<html>
    <head> <meta charset=utf-8> <title>kinetime replay</title> </head>
    <body>
        <div id="meshcat-pane">
        </div>
        <script>
            {viewer}
        </script>
        <script>
            var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
            {commands}
        </script>
         <style>
            body {{margin: 0; }}
            #meshcat-pane {{
                width: 100vw;
                height: 100vh;
                overflow: hidden;
            }}
        </style>
        <script id="embedded-json"></script>
    </body>
</html>
"""

_COMMAND = """
fetch("data:application/octet-binary;base64,{}")
    .then(res => res.arrayBuffer())
    .then(buffer => viewer.handle_command_bytearray(new Uint8Array(buffer)));
"""


class _Node(dict):
    def __init__(self) -> None:
        super().__init__()
        self.object: bytes | None = None
        self.transform: bytes | None = None
        self.properties: list[bytes] = []
        self.animation: bytes | None = None


class RecordingWindow:
    """A stand-in for meshcat's server connection that keeps the scene in memory."""

    def __init__(self) -> None:
        self.tree = _Node()
        self._ids: dict[str, str] = {}

    def send(self, command) -> None:
        """Take one meshcat command (set_object, set_transform, set_property, set_animation,
        delete) as the server would."""
        import umsgpack

        data = self._numbered(command.lower())
        path = [p for p in data["path"].split("/") if p]
        kind, packed = data["type"], umsgpack.packb(data)
        if kind == "delete":
            if path:
                self._node(path[:-1]).pop(path[-1], None)
            else:
                self.tree = _Node()
            return
        node = self._node(path)
        if kind == "set_object":
            node.object, node.properties = packed, []
        elif kind == "set_transform":
            node.transform = packed
        elif kind == "set_property":
            node.properties.append(packed)
        elif kind == "set_animation":
            node.animation = packed

    def _node(self, path: list[str]) -> _Node:
        node = self.tree
        for part in path:
            node = node.setdefault(part, _Node())
        return node

    def _numbered(self, value):
        """The command with every uuid replaced by its number of appearance."""
        if isinstance(value, dict):
            return {k: self._numbered(v) for k, v in value.items()}
        if isinstance(value, list):
            return [self._numbered(v) for v in value]
        if isinstance(value, str) and _UUID.match(value):
            return self._ids.setdefault(value, f"00000000-0000-4000-8000-{len(self._ids):012d}")
        return value

    def html(self) -> str:
        """The page: meshcat's viewer script and every recorded command, in tree order."""
        from meshcat.servers.zmqserver import VIEWER_ROOT

        commands = []
        stack = [self.tree]
        while stack:  # depth first, children in insertion order, as meshcat's walk
            node = stack.pop()
            for blob in (node.object, *node.properties, node.transform, node.animation):
                if blob is not None:
                    commands.append(_COMMAND.format(base64.b64encode(blob).decode("ascii")))
            stack.extend(reversed(list(node.values())))
        viewer = (Path(VIEWER_ROOT) / "main.min.js").read_text(encoding="utf-8")
        return _PAGE.format(viewer=viewer, commands="".join(commands))


def recording_visualizer():
    """A meshcat visualizer whose commands a :class:`RecordingWindow` keeps (no server)."""
    import meshcat

    return meshcat.Visualizer(window=RecordingWindow())
