"""The stamping cell as values: poses, die solids, stations, neighbours, pair rules and the
:class:`Cell` that holds them with the retime's settings. :mod:`~kinetime.cell.reader` makes them
from ``cell.toml``; the geometry, scene and collision stages read them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from ..method.timing import DieArea, DistrictParams
from .press import Press

#: The largest size of a die, box, cylinder or sphere [m]: larger is a typo (and breaks FCL's
#: arithmetic).
MAX_SIZE = 1000.0


@dataclass(frozen=True)
class Pose:
    """A placement in the world frame: translation [m] and fixed-axis XYZ rpy [rad] (URDF's:
    Rz(yaw) Ry(pitch) Rx(roll), scipy's ``Rotation.from_euler("xyz", rpy)``)."""

    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def matrix(self) -> np.ndarray:
        """The 4x4 homogeneous transform."""
        out = np.eye(4)
        out[:3, :3] = Rotation.from_euler("xyz", self.rpy).as_matrix()
        out[:3, 3] = self.xyz
        return out


@dataclass(frozen=True)
class Solid:
    """A die body: a box (``size``) or a mesh file, placed in the world.

    Attributes:
        name: e.g. "press-1.lower_die".
        size: box edge lengths [m], or None for a mesh.
        mesh: mesh file path, or None for a box.
        pose: the box centre's (or the mesh frame's) pose; an upper die's z is its underside's
            offset: the body moves with the press.
        scale: mesh scale factor.
    """

    name: str
    size: tuple[float, float, float] | None
    mesh: Path | None
    pose: Pose
    scale: float = 1.0


@dataclass(frozen=True)
class Station:
    """A press with its dies.

    Attributes:
        name: the station's name, used in reports ("press-1").
        die_area_x: the tool's x-range [m] inside this press, or None.
        lower_die: the fixed lower die, or None.
        upper_die: the moving upper die, or None; for a box, ``pose.xyz[2]`` is ignored and the
            underside follows ``press``; for a mesh, its pose is at underside height 0.
        press: the stroke curve of the upper die.
        auto_phase: ``phase_deg = "auto"``: the run chooses the press's phase (see
            :mod:`~kinetime.cell.phase_choice`); ``press.phase_deg`` is 0 until then.
    """

    name: str
    die_area_x: tuple[float, float] | None
    lower_die: Solid | None
    upper_die: Solid | None
    press: Press | None
    auto_phase: bool = False


@dataclass(frozen=True)
class Neighbour:
    """A neighbouring robot running the same cycle, shifted in time.

    Attributes:
        name: used in reports ("feeder-left").
        urdf: its URDF, or None for the same robot as the retimed one.
        base: its base pose in the world.
        time_shift: its joints at line time t are the retimed robot's at t + time_shift [s].
        auto_shift: ``time_shift = "auto"``: the run chooses it (see
            :mod:`~kinetime.cell.shift_choice`); ``time_shift`` is 0 until then.
    """

    name: str
    urdf: Path | None
    base: Pose
    time_shift: float
    auto_shift: bool = False


@dataclass(frozen=True)
class PairRule:
    """A clearance rule for body pairs matching ``a`` and ``b`` (``fnmatch`` patterns).

    ``margin`` replaces the safety margin for those pairs; ``exclude`` drops them from standard II
    (for expected contacts such as the tool on the part). The report lists every rule.
    """

    a: str
    b: str
    margin: float | None
    exclude: bool
    reason: str


@dataclass(frozen=True)
class Payload:
    """A rigid body the tool carries (a panel on a crossbar), from the cell's ``[payload]``.

    Attributes:
        mass: its mass [kg].
        com: its centre of mass in the tool frame [m].
        inertia: its rotational inertia about ``com`` in the tool frame's axes [kg m^2],
            shape (3, 3), symmetric; None for a point mass (or a ``box``).
        box: the edge lengths [m] of a uniform box centred at ``com``, aligned with the tool
            frame (its inertia from them), or None.
        carried: the original cycle's sample windows (pick, drop) that carry it, each
            inclusive, a window with pick > drop running across the cycle's end; None: the
            whole cycle.
    """

    mass: float
    com: tuple[float, float, float]
    inertia: tuple[tuple[float, float, float], ...] | None = None
    box: tuple[float, float, float] | None = None
    carried: tuple[tuple[int, int], ...] | None = None


#: The default ``max_die_move``: the largest change inside the die areas [m, rad].
MAX_DIE_MOVE = (0.01, 0.01)


@dataclass(frozen=True)
class Cell:
    """Everything a cell file says; all optional except what the command needs.

    ``max_die_move`` bounds how far any position (in [m]) and any angle (in [rad]) of the task
    channels and the joints may move inside the die areas (only the ignored samples may move).
    ``limits_outside`` says what an input outside a joint's URDF range does: "refuse" (exit 2)
    or "report" (retimed, IK free to follow it, and reported). ``warp`` lets the search weigh
    each district's path-exact warp against the normal curve (false: the paper's curve only).
    ``payload`` is what the tool carries, for the joint torques (:mod:`~kinetime.dynamics`).
    ``min_speed`` bounds how slowly the retime moves the tool along its path, as a fraction of
    the original's speed there (:mod:`~kinetime.method.path_speed`; None: no bound).
    """

    path: Path | None = None
    line_period: float | None = None
    die_areas: tuple[DieArea, ...] = ()
    tune: bool = True
    warp: bool = True
    districts: tuple[DistrictParams, ...] = ()
    redundant: tuple[str, ...] | None = None
    hold: dict[str, float] = field(default_factory=dict)
    tool: str | None = None
    task: tuple[str, ...] | None = None
    limits: Path | None = None
    safety_margin: float = 0.05
    base: Pose = Pose()
    stations: tuple[Station, ...] = ()
    neighbours: tuple[Neighbour, ...] = ()
    pairs: tuple[PairRule, ...] = ()
    ik_seed: dict[str, float] = field(default_factory=dict)
    max_die_move: tuple[float, float] = MAX_DIE_MOVE
    limits_outside: str = "refuse"
    payload: Payload | None = None
    min_speed: float | None = None
