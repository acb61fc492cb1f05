"""A URDF as a Pinocchio model: its driven joints and their limits, the tool frame, the base in
the world, forward kinematics of the tool and the links.

Any serial manipulator with revolute, continuous and prismatic joints. The task space follows the
robot (:meth:`Robot.default_task`): a planar robot moves in its plane (``x, z, pitch`` for the x-z
plane), a spatial one in 6-D.
"""

from __future__ import annotations

import contextlib
import os
import re
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import RobotError
from .tasks import PLANES, POSITION, TASK_CHANNELS, Task, make_task
from .tool import body_names, chain_joints, default_tool, find_frame
from .urdf import UrdfDocument, check_urdf, read_urdf


@dataclass(frozen=True)
class Joint:
    """A driven (1-DOF) joint of the model.

    Attributes:
        name: URDF joint name.
        kind: "revolute", "continuous" or "prismatic".
        iq: its first index in the configuration q.
        iv: its index in the velocity vector v.
        lower: lower limit [m or rad] (-inf for continuous).
        upper: upper limit [m or rad] (+inf for continuous).
        velocity: velocity limit [m/s or rad/s] (inf if none).
    """

    name: str
    kind: str
    iq: int
    iv: int
    lower: float
    upper: float
    velocity: float

    @property
    def unit(self) -> str:
        return "m" if self.kind == "prismatic" else "rad"


class Robot:
    """A Pinocchio model with its tool frame and the names and limits of its driven joints.

    Args:
        urdf: path of the URDF.
        tool: tool frame name as the URDF spells it (a link's name first, see
            :func:`~kinetime.robot.tool.find_frame`); default the last link of the chain the
            trajectory's ``columns`` drive (:func:`~kinetime.robot.tool.default_tool`), or
            without columns a frame named "tool", else the last link.
        package_dirs: folders where ``package://`` URIs may resolve (besides the URDF's parents).
        base: the robot's base in the world frame (4x4); default the identity.
        columns: the trajectory's column names, for the default tool.
    """

    def __init__(
        self,
        urdf: str | Path,
        tool: str | None = None,
        package_dirs: tuple[Path, ...] = (),
        base: np.ndarray | None = None,
        columns: tuple[str, ...] | None = None,
    ) -> None:
        self.urdf = Path(urdf)
        #: the URDF read once: the checks, the package folders, the model and the collision
        #: bodies (:func:`~kinetime.cell.geometry.robot_bodies`) all take it
        self.document = read_urdf(self.urdf)
        #: the robot's base in the world frame (4x4); task channels are world coordinates
        self.base = np.eye(4) if base is None else np.asarray(base, dtype=float)
        #: whether the caller chose the tool frame and the base (else a cell may set them)
        self.tool_given, self.base_given = tool is not None, base is not None
        self.package_dirs = package_search_dirs(self.document, package_dirs)
        #: joint name -> its ``<mimic>`` (value = multiplier x the other joint's + offset)
        self.mimics = {m.name: m for m in check_urdf(self.document)}
        self.model = load_model(self.document, checked=True)
        self.data = self.model.createData()
        self.joints = self._driven_joints()
        self.name = self.model.name
        self.tool_name, self.tool_id = self._tool_frame(tool, columns)

    def __getstate__(self) -> dict:
        """Pickled without Pinocchio's ``Data`` (a PR2's is 3.9 MB of workspace, 0.16 s to
        pickle and unpickle): a line's retimes and checks cross processes with their robots."""
        return {k: v for k, v in self.__dict__.items() if k != "data"}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self.data = self.model.createData()

    def with_base(self, base: np.ndarray) -> Robot:
        """The same robot (model shared, data of its own) standing at another base (4x4)."""
        other = self._copy()
        other.base = np.asarray(base, dtype=float)
        other.base_given = True
        return other

    def with_tool(self, tool: str) -> Robot:
        """The same robot (model shared, data of its own) with another tool frame."""
        other = self._copy()
        other.tool_name, other.tool_id = self._tool_frame(tool)
        other.tool_given = True
        return other

    def _copy(self) -> Robot:
        other = object.__new__(Robot)
        other.__dict__.update(self.__dict__)
        other.data = self.model.createData()
        return other

    # -- joints -----------------------------------------------------------------------------
    def _driven_joints(self) -> tuple[Joint, ...]:
        m = self.model
        joints = []
        for jid in range(1, m.njoints):
            jm = m.joints[jid]
            name = m.names[jid]
            short = jm.shortname()
            if jm.nv != 1:
                raise RobotError(
                    f"joint {name!r} is a {short} with {jm.nv} degrees of freedom; kinetime takes "
                    "revolute, continuous and prismatic joints",
                    str(self.urdf),
                )
            if jm.nq == 2:
                kind, lo, hi = "continuous", -np.inf, np.inf
            else:
                kind = "prismatic" if "P" in short.replace("JointModel", "")[:1] else "revolute"
                lo, hi = (
                    float(m.lowerPositionLimit[jm.idx_q]),
                    float(m.upperPositionLimit[jm.idx_q]),
                )
            vel = float(m.velocityLimit[jm.idx_v]) or np.inf
            joints.append(Joint(name, kind, jm.idx_q, jm.idx_v, lo, hi, vel))
        return tuple(joints)

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)

    def joint(self, name: str) -> Joint:
        for j in self.joints:
            if j.name == name:
                return j
        raise RobotError(
            f"has no joint {name!r}; its joints are {', '.join(self.joint_names)}", str(self.urdf)
        )

    def with_default_tool(self, columns: tuple[str, ...]) -> Robot:
        """The same robot with the default tool for a trajectory's columns (see
        :func:`~kinetime.robot.tool.default_tool`); still not a tool the caller chose."""
        other = self._copy()
        other.tool_name, other.tool_id = self._tool_frame(None, columns)
        return other

    def _tool_frame(
        self, tool: str | None, columns: tuple[str, ...] | None = None
    ) -> tuple[str, int]:
        m = self.model
        if tool is not None:
            return tool, find_frame(m, tool, str(self.urdf))
        if columns:
            fid = default_tool(m, tuple(columns))
            return m.frames[fid].name, fid
        if "tool" in body_names(m):
            return "tool", find_frame(m, "tool", str(self.urdf))
        name = body_names(m)[-1]
        return name, find_frame(m, name, str(self.urdf))

    @property
    def chain(self) -> tuple[str, ...]:
        """Names of the driven joints from the base to the tool frame, base first."""
        return chain_joints(self.model, self.tool_id)

    def visual_links(self) -> tuple[str, ...]:
        """Links with a visual element in the URDF (the ones a body could hide behind)."""
        links = self.document.root.iter("link")
        return tuple(link.get("name", "") for link in links if link.find("visual") is not None)

    # -- configurations -----------------------------------------------------------------------
    def neutral_values(self) -> np.ndarray:
        """Joint values (one per driven joint) of the neutral pose: 0, or the range's middle
        when 0 is outside the limits. Shape (n_joints,)."""
        out = np.zeros(len(self.joints))
        for i, j in enumerate(self.joints):
            if not j.lower <= 0.0 <= j.upper:
                out[i] = 0.5 * (j.lower + j.upper)
        return out

    def mid_values(self) -> np.ndarray:
        """The middle of each joint's range (0 for continuous joints), shape (n_joints,)."""
        return np.array(
            [0.0 if j.kind == "continuous" else 0.5 * (j.lower + j.upper) for j in self.joints]
        )

    def q(self, values: np.ndarray) -> np.ndarray:
        """Pinocchio configuration from joint values, shape (n_joints,) -> (nq,)."""
        if self.model.nq == len(self.joints):
            return np.asarray(values, dtype=float)
        q = np.zeros(self.model.nq)
        for j, v in zip(self.joints, values, strict=True):
            if j.kind == "continuous":
                q[j.iq], q[j.iq + 1] = np.cos(v), np.sin(v)
            else:
                q[j.iq] = v
        return q

    def angular(self) -> np.ndarray:
        """Which joints are angles [rad] (the others lengths [m]), shape (n_joints,)."""
        return np.array([j.unit == "rad" for j in self.joints])

    def lower(self) -> np.ndarray:
        return np.array([j.lower for j in self.joints])

    def upper(self) -> np.ndarray:
        return np.array([j.upper for j in self.joints])

    # -- kinematics ---------------------------------------------------------------------------
    def tool_poses(self, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Tool frame positions and rotations for many joint vectors (batched, see
        :mod:`~kinetime.robot.kinematics`).

        Args:
            values: joint values, shape (n, n_joints).

        Returns:
            positions (n, 3) [m] and rotation matrices (n, 3, 3), world frame.
        """
        placed = self._chain().frame_placements(values, [self.tool_id], self.base)[0]
        return placed[:, :3, 3], placed[:, :3, :3]

    def to_world(self, pos: np.ndarray, rot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Positions (n, 3) and rotations (n, 3, 3) from the model's frame to the world's."""
        if np.array_equal(self.base, np.eye(4)):
            return pos, rot
        rb, tb = self.base[:3, :3], self.base[:3, 3]
        return pos @ rb.T + tb, np.einsum("ij,njk->nik", rb, rot)

    def link_placements(self, values: np.ndarray, links: list[str]) -> np.ndarray:
        """World placements of links for many joint vectors.

        Args:
            values: joint values, shape (n, n_joints).
            links: link names.

        Returns:
            shape (len(links), n, 4, 4).
        """
        import pinocchio as pin

        ids = [self.model.getFrameId(name, pin.FrameType.BODY) for name in links]
        return self._chain().frame_placements(values, ids, self.base)

    def _chain(self):
        """The batched kinematics of the model (made once, shared by :meth:`with_base`)."""
        chain = self.__dict__.get("_batched")
        if chain is None:
            from .kinematics import Chain

            chain = self.__dict__["_batched"] = Chain(self.model)
        return chain

    def moved_axes(self, samples: int = 12, seed: int = 0) -> np.ndarray:
        """Which of the 6 task directions (vx vy vz wx wy wz, world) any joint moves, shape (6,)."""
        import pinocchio as pin

        rng = np.random.default_rng(seed)
        lo = np.where(np.isfinite(self.lower()), self.lower(), -np.pi)
        hi = np.where(np.isfinite(self.upper()), self.upper(), np.pi)
        moved = np.zeros(6, dtype=bool)
        for _ in range(samples):
            q = self.q(rng.uniform(lo, hi))
            jac = pin.computeFrameJacobian(
                self.model, self.data, q, self.tool_id, pin.LOCAL_WORLD_ALIGNED
            )
            rb = self.base[:3, :3]
            jac = np.vstack([rb @ jac[:3], rb @ jac[3:]])
            moved |= np.abs(jac).max(axis=1) > 1e-9
        return moved

    def default_task(self) -> Task:
        """The task the robot can move: its plane's three channels, or 6-D."""
        moved = self.moved_axes()
        for axis, plane in PLANES.items():
            expected = np.zeros(6, dtype=bool)
            expected[[POSITION[c] for c in plane[:2]]] = True
            expected[3 + axis] = True
            if np.array_equal(moved, expected):
                return make_task(plane, planar_axis=axis)
        return make_task(TASK_CHANNELS)

    def task_values(self, values: np.ndarray, task: Task) -> np.ndarray:
        """Task channels of many joint vectors along a path, angles continuous, (n, task.dim)."""
        pos, rot = self.tool_poses(values)
        return task.values(pos, rot)


def check_urdf_path(urdf: Path) -> None:
    """Raise :class:`RobotError` unless ``urdf`` is a regular file (not missing, a folder, a
    FIFO or a device)."""
    if urdf.is_dir():
        raise RobotError("is a folder; give the robot's .urdf file", str(urdf))
    if urdf.exists() and not urdf.is_file():
        raise RobotError("is not a regular file (a FIFO or device); give a .urdf file", str(urdf))
    if not urdf.is_file():
        raise RobotError("no such URDF file; give the robot's .urdf", str(urdf))


def load_model(urdf: Path | UrdfDocument, checked: bool = False):
    """The Pinocchio model of a URDF (built from the document's text: the file is not read
    again), with the C++ parser's complaints as one clear error.

    The XML is checked first (:func:`~kinetime.robot.urdf.check_urdf`, unless ``checked``: the
    caller did): the parser is never given a tree too deep or numbers it cannot take. urdfdom
    prints its errors to the process's stderr (and may still return a model with a link or joint
    silently dropped); they are captured, and the first one is the message.

    Raises:
        RobotError: the file is not a readable URDF, or the parser reported an error.
    """
    import pinocchio as pin

    doc = read_urdf(urdf)
    if not checked:
        check_urdf(doc)
    failure = None
    with captured_stderr() as said:
        try:
            model = pin.buildModelFromXML(doc.text)
        except (RuntimeError, ValueError) as exc:
            failure = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    errors = [ln.strip() for ln in said() if ln.strip().startswith("Error:")]
    if errors or failure:
        first = errors[0][len("Error:") :].strip() if errors else failure
        raise RobotError(f"is not a valid URDF ({first}); fix the XML", str(doc.path))
    return model


@contextlib.contextmanager
def captured_stderr():
    """Capture what C or C++ code writes to file descriptor 2; yields a callable returning the
    captured lines (after the block)."""
    lines: list[str] = []
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile() as buffer:
        os.dup2(buffer.fileno(), 2)
        try:
            yield lambda: lines
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            buffer.seek(0)
            lines.extend(buffer.read().decode(errors="replace").splitlines())


_PACKAGE_URI = re.compile(r"package://([^/\"'\s]+)/")


def package_search_dirs(urdf: UrdfDocument, given: tuple[Path, ...] = ()) -> tuple[Path, ...]:
    """Folders that contain the packages the URDF's ``package://`` URIs name.

    A package is found among the URDF's parent folders (a folder of that name, or one holding a
    folder of that name), else in ``given`` (each a package itself or a folder holding packages).
    """
    found: list[Path] = []
    for pkg in sorted(set(_PACKAGE_URI.findall(urdf.text))):
        for folder in [*Path(urdf.path).resolve().parents, *map(Path, given)]:
            if folder.name == pkg:
                found.append(folder.parent)
                break
            if (folder / pkg).is_dir():
                found.append(folder)
                break
    return tuple(dict.fromkeys([*found, *map(Path, given)]))
