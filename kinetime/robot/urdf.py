"""A URDF's XML read and checked before any C++ parser sees it.

Pinocchio's and urdfdom's parsers trust their input: a tree thousands of links deep overflows
their stack, a joint origin at 1e300 or NaN reaches the kinematics, a joint whose lower limit
lies above its upper one reaches ``numpy.random``. :func:`check_urdf` refuses each with one line
naming the file, the link or joint and the fix, and returns what the model's reader cannot say
itself: the ``<mimic>`` joints.

A command reads a URDF once (:func:`read_urdf`): the model (Pinocchio from the text), the
checks, the package folders and the collision elements all take that :class:`UrdfDocument`.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import RobotError
from ..reading import MAX_MAGNITUDE, MAX_TEXT_BYTES, parser_error, read_text

#: The most links (and joints) of a URDF: deeper trees overflow the C++ parsers' stack.
MAX_LINKS = 1000
#: The most driven (moving) joints of a URDF.
MAX_DRIVEN_JOINTS = 64
#: Joint types that move (one degree of freedom each).
DRIVEN = ("revolute", "continuous", "prismatic")


@dataclass(frozen=True)
class Mimic:
    """A ``<mimic>`` joint: its value is ``multiplier * value(joint) + offset``."""

    name: str
    joint: str
    multiplier: float
    offset: float


@dataclass(frozen=True)
class UrdfDocument:
    """A URDF file read once: its text and XML tree. Two readings of one version of a file
    (its resolved path and modification time) are equal, so what is made from one (the
    collision bodies) serves the other.

    Attributes:
        path: the file as given.
        key: (resolved path, modification time [ns]).
        text: its text.
        root: its XML tree's root (``<robot>``); read it, never change it.
    """

    path: Path = field(compare=False)
    key: tuple[Path, int]
    text: str = field(compare=False, repr=False)
    root: ET.Element = field(compare=False, repr=False)


def read_urdf(urdf: str | Path | UrdfDocument) -> UrdfDocument:
    """A URDF file read through :func:`~kinetime.reading.read_text` and parsed (a document
    given is returned as it is).

    Raises:
        RobotError: not a regular readable file of at most MAX_TEXT_BYTES, a DOCTYPE or ENTITY
            (entity expansion), XML that does not parse.
    """
    if isinstance(urdf, UrdfDocument):
        return urdf
    src, path = str(urdf), Path(urdf)
    text = read_text(path, MAX_TEXT_BYTES, what="the robot's .urdf file", error=RobotError)
    if "<!DOCTYPE" in text or "<!ENTITY" in text:
        raise RobotError("declares a DOCTYPE or ENTITY; a URDF needs none: remove it", src)
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        first = str(exc).splitlines()[0][:120] if str(exc) else type(exc).__name__
        raise RobotError(f"does not read as XML ({first}); fix the XML", src) from None
    except (RecursionError, MemoryError) as exc:
        raise parser_error(exc, src, "a URDF needs a few levels", RobotError) from None
    key = (path.resolve(), path.stat().st_mtime_ns)
    return UrdfDocument(path, key, text, root)


def check_urdf(urdf: str | Path | UrdfDocument) -> tuple[Mimic, ...]:
    """Check a URDF's size and its joints' numbers; its ``<mimic>`` joints.

    Raises:
        RobotError: more than MAX_LINKS links or joints, more than MAX_DRIVEN_JOINTS driven
            joints, an origin, axis or limit that is not a finite number of plausible size,
            lower > upper, a mimic of a joint the URDF lacks or of itself.
    """
    doc = read_urdf(urdf)
    src, root = str(doc.path), doc.root
    links, joints = root.findall("link"), root.findall("joint")
    if max(len(links), len(joints)) > MAX_LINKS:
        raise RobotError(
            f"has {len(links)} links and {len(joints)} joints, more than the {MAX_LINKS} "
            "kinetime reads; merge fixed links",
            src,
        )
    driven = [j for j in joints if j.get("type") in DRIVEN]
    if len(driven) > MAX_DRIVEN_JOINTS:
        raise RobotError(
            f"has {len(driven)} moving joints, more than the {MAX_DRIVEN_JOINTS} kinetime "
            'takes; fix the joints that do not move (type="fixed")',
            src,
        )
    for joint in joints:
        _check_joint(joint, src)
    names = {j.get("name") for j in driven}
    # a fixed joint's <mimic> (a simulator plugin's) moves nothing
    return tuple(_mimic(j, names, src) for j in driven if j.find("mimic") is not None)


def _check_joint(joint: ET.Element, src: str) -> None:
    name = joint.get("name")
    origin = joint.find("origin")
    if origin is not None:
        for key in ("xyz", "rpy"):
            _numbers(origin.get(key, "0 0 0"), 3, f"joint {name!r} <origin {key}>", src)
    axis = joint.find("axis")
    if axis is not None:
        xyz = _numbers(axis.get("xyz", "1 0 0"), 3, f"joint {name!r} <axis xyz>", src)
        if joint.get("type") in DRIVEN and not any(xyz):
            raise RobotError(f"joint {name!r} has the axis 0 0 0; give a direction", src)
    limit = joint.find("limit")
    if limit is None or joint.get("type") not in DRIVEN:
        return
    values = {}
    for key in ("lower", "upper", "velocity", "effort"):
        if limit.get(key) is not None:
            values[key] = _numbers(limit.get(key), 1, f"joint {name!r} <limit {key}>", src)[0]
    lower, upper = values.get("lower", 0.0), values.get("upper", 0.0)
    if joint.get("type") != "continuous" and lower > upper:
        raise RobotError(
            f"joint {name!r} has lower = {lower:g} above upper = {upper:g}; swap the limits",
            src,
        )


def _mimic(joint: ET.Element, names: set, src: str) -> Mimic:
    name, mimic = joint.get("name"), joint.find("mimic")
    master = mimic.get("joint")
    if master == name or master not in names:
        what = "itself" if master == name else f"{master!r}, not a moving joint of the URDF"
        raise RobotError(
            f"joint {name!r} is a <mimic> of {what}; name another joint of the robot", src
        )
    where = f"joint {name!r} <mimic>"
    multiplier = _numbers(mimic.get("multiplier", "1"), 1, where, src)[0]
    offset = _numbers(mimic.get("offset", "0"), 1, where, src)[0]
    return Mimic(name, master, multiplier, offset)


def _numbers(text: str, count: int, where: str, src: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split())
    except ValueError:
        values = ()
    if len(values) != count or not all(
        math.isfinite(v) and abs(v) <= MAX_MAGNITUDE for v in values
    ):
        raise RobotError(
            f"{where} = {text[:40]!r}: expected {count} finite number(s) of at most "
            f"{MAX_MAGNITUDE:g} in size",
            src,
        )
    return values
