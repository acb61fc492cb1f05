"""The tool frame: a name as the URDF spells it, or the default the trajectory's columns imply,
and the chain of joints from the base to it.

A URDF often gives a joint and a link the same name (a fixed joint ``gripperStator`` with the
link ``gripperStator``); Pinocchio then holds several frames of that name. A tool name means the
link's body frame first, else the one frame of that name (a joint's or an operational frame).

Without a tool name, the tool is the last link of the chain the CSV's joints drive. Of the
links, it is the one whose chain from the base

1. has no gripper joint (:data:`GRIPPER_JOINTS`: a finger or jaw, which moves the part, not
   the tool),
2. holds the most joints the CSV names,
3. for joint-space input, has the fewest joints the CSV does not name; for task-space input
   (the CSV names the redundant joints only), is the longest (every joint the arm has);

ties go to a frame named "tool", then to one named like a tool frame (:data:`TOOL_NAMES`:
``tool0``, ``..._tcp``, ``end_effector``, ``eef``), then to the deepest frame (a flange's fixed
children), then to the last in the URDF's order.
"""

from __future__ import annotations

import difflib
import re

from ..errors import RobotError, short
from .tasks import TASK_CHANNELS

#: Names that say "tool frame" (case-insensitive search), preferred among equal chains.
TOOL_NAMES = re.compile(r"tool|tcp|end_?effector|eef|ee_link", re.IGNORECASE)
#: Joint names that say "finger or jaw" (case-insensitive search).
GRIPPER_JOINTS = re.compile(r"finger|gripper|jaw|claw", re.IGNORECASE)
#: How many close link names an unknown tool name's message lists.
CLOSE_MATCHES = 5


def _pin():
    import pinocchio as pin

    return pin


def body_names(model) -> list[str]:
    """Names of the model's links (body frames), in the URDF's order."""
    body = _pin().FrameType.BODY
    return [f.name for f in model.frames if f.type == body]


def find_frame(model, name: str, source: str) -> int:
    """The frame id of a tool name: the link's body frame first, else the one frame so named.

    Raises:
        RobotError: no frame has that name; the message lists the closest link names.
    """
    pin = _pin()
    for kind in (pin.FrameType.BODY, pin.FrameType.OP_FRAME, pin.FrameType.SENSOR):
        if model.existFrame(name, kind):
            return int(model.getFrameId(name, kind))
    links = body_names(model)
    for kind in (pin.FrameType.FIXED_JOINT, pin.FrameType.JOINT):
        if model.existFrame(name, kind):
            joint = int(model.getFrameId(name, kind))
            child = [f.name for f in model.frames if f.parentFrame == joint and f.name in links]
            hint = f" (the link it moves: {child[0]!r})" if child else ""
            raise RobotError(
                f"names the joint {short(name)} for the tool, not a link; name a link{hint} with "
                "--tool or the cell's tool",
                source,
            )
    close = difflib.get_close_matches(name, links, n=CLOSE_MATCHES, cutoff=0.4)
    listed = (
        f"the closest links are {', '.join(close)}"
        if close
        else f"its links are {', '.join(links[:12])}" + (", ..." if len(links) > 12 else "")
    )
    raise RobotError(
        f"has no frame {short(name)} for the tool (--tool or the cell's tool); {listed}", source
    )


def chain_joints(model, frame_id: int) -> tuple[str, ...]:
    """Names of the joints from the base to a frame, base first."""
    joint = model.frames[frame_id].parentJoint
    return tuple(model.names[j] for j in model.supports[joint] if j != 0)


def frame_depth(model, frame_id: int) -> int:
    """How many frames lie between a frame and the universe."""
    depth, fid = 0, frame_id
    while fid != 0:
        fid = model.frames[fid].parentFrame
        depth += 1
    return depth


def default_tool(model, columns: tuple[str, ...]) -> int:
    """The frame id of the tool the trajectory's columns imply (see the module's docstring).

    Args:
        model: the Pinocchio model.
        columns: the trajectory's column names (joint names and task channels).
    """
    joints = set(model.names[1:])
    named = {c for c in columns if c in joints}
    task_form = any(c in TASK_CHANNELS for c in columns) and not joints <= named
    body = _pin().FrameType.BODY

    def rank(fid: int) -> tuple:
        chain = chain_joints(model, fid)
        grip = sum(GRIPPER_JOINTS.search(j) is not None for j in chain)
        on = sum(j in named for j in chain)
        extent = len(chain) if task_form else on - len(chain)
        name = model.frames[fid].name
        hinted = TOOL_NAMES.search(name) is not None
        return (-grip, on, extent, name == "tool", hinted, frame_depth(model, fid), fid)

    frames = [i for i, f in enumerate(model.frames) if f.type == body]
    return max(frames, key=rank)
