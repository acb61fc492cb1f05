"""Which columns of a trajectory drive which joints: the redundant, solved and held joints.

A CSV names URDF joints and/or task channels. When it names every joint that is not held, it is
joint-space input: the task channels follow from FK. Otherwise it must give the task channels and
the redundant joints (the paper's input form), and IK gives the others. Joints held still are those
of the cell file's ``hold`` table; for joint-space input, any the CSV does not name; for task-space
input, every joint off the base-to-tool chain (the other arm, a head, gripper fingers), at its CSV
value if the CSV gives it, else at its neutral value.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import RobotError, short
from .model import Robot
from .tasks import TASK_CHANNELS, Task, make_task


@dataclass(frozen=True)
class Roles:
    """The roles of a robot's joints in one retime.

    Attributes:
        task: the task channels.
        redundant: joints given as trajectories and retimed with the task channels.
        solved: the non-redundant joints IK solves (as many as the task's dimension).
        held: joint name -> the value it is held at [m or rad].
        form: "joints" (every driven joint in the CSV) or "task" (task channels + redundant).
    """

    task: Task
    redundant: tuple[str, ...]
    solved: tuple[str, ...]
    held: dict[str, float]
    form: str

    @property
    def channels(self) -> tuple[str, ...]:
        """What is retimed: the task channels, then the redundant joints."""
        return self.task.channels + self.redundant


def resolve_roles(
    robot: Robot,
    columns: tuple[str, ...],
    redundant: tuple[str, ...] | None,
    hold: dict[str, float] | None = None,
    task: tuple[str, ...] | None = None,
    samples: np.ndarray | None = None,
) -> Roles:
    """Decide each joint's role from the CSV's columns and the user's choices.

    Args:
        robot: the model, with its tool frame.
        columns: the trajectory's column names.
        redundant: the redundant joints (retimed with the task channels).
        hold: joint name -> value to hold it at [m or rad]; overrides every other role.
        task: the task channels; default what the robot moves.
        samples: the trajectory's values, shape (n, len(columns)): a joint off the tool's
            chain is held at its CSV value (without them: at its neutral value).

    Raises:
        RobotError: an unknown name (listing the valid ones), a missing column, or a task whose
            dimension differs from the number of joints left to solve (giving the counts).
    """
    joints = robot.joint_names
    redundant, hold = tuple(redundant or ()), dict(hold or {})
    _check_names(robot, columns, redundant, hold)
    the_task = _task(robot, columns, task)
    given_joints = [j for j in joints if j in columns]
    free = [j for j in joints if j not in hold]
    has_task = all(c in columns for c in the_task.columns)
    if has_task and not set(free) <= set(given_joints):
        form = "task"
        missing = [c for c in redundant if c not in columns]
        if missing:
            raise RobotError(
                f"the trajectory gives the task channels but not the redundant joint(s) "
                f"{', '.join(missing)}; add those columns or change --redundant",
                "trajectory",
            )
        hold = {**_off_chain(robot, columns, redundant, samples), **hold}
    elif given_joints:
        form = "joints"
        neutral = dict(zip(joints, robot.neutral_values(), strict=True))
        for j in joints:
            if j not in columns and j not in hold:
                hold[j] = float(neutral[j])
        # a joint off the tool's chain (a gripper, the other arm) follows its own column
        chain = set(robot.chain)
        redundant += tuple(
            j for j in joints if j not in chain and j not in hold and j not in redundant
        )
    else:
        raise RobotError(
            f"the trajectory names no joint of {robot.name} and not all task channels "
            f"({', '.join(the_task.columns)}); give the joints, or the task channels and the "
            "redundant joints",
            "trajectory",
        )
    solved = _solved(joints, the_task, redundant, hold := _mimicked(robot, hold))
    return Roles(the_task, redundant, solved, {k: float(v) for k, v in hold.items()}, form)


def _check_names(robot: Robot, columns, redundant, hold) -> None:
    """Every column, redundant and held joint names something of the robot or the task, and no
    ``<mimic>`` joint (which follows its joint)."""
    _check_mimics(robot, columns, redundant, hold)
    joints = robot.joint_names
    valid = joints + TASK_CHANNELS
    for name in columns:
        if name not in valid:
            raise RobotError(
                f"the trajectory's column {short(name)} is neither a joint of {robot.name} nor a "
                f"task channel; valid names: {', '.join(valid)}",
                "trajectory",
            )
    for names, what, source in ((redundant, "redundant", "--redundant"), (hold, "held", "hold")):
        for name in names:
            if name not in joints:
                raise RobotError(
                    f"{what} joint {short(name)} is not a joint of {robot.name}; its joints are "
                    f"{', '.join(joints)}",
                    source,
                )


def _check_mimics(robot: Robot, columns, redundant, hold) -> None:
    """No ``<mimic>`` joint is driven by the CSV, named redundant or held: it follows its
    joint."""
    for name, m in getattr(robot, "mimics", {}).items():
        for names, where in ((columns, "trajectory"), (redundant, "--redundant"), (hold, "hold")):
            if name in names:
                raise RobotError(
                    f"joint {short(name)} is a <mimic> of {m.joint!r} in {robot.name}'s URDF: it "
                    f"follows that joint, so it cannot be given on its own; drop it from the "
                    f"{where} and give {m.joint!r}",
                    where,
                )


def _mimicked(robot: Robot, hold: dict[str, float]) -> dict[str, float]:
    """``hold`` with every ``<mimic>`` joint held at ``multiplier x its joint's + offset``.

    Raises:
        RobotError: a mimic whose joint moves in this run (kinetime moves joints one by one).
    """
    mimics = dict(getattr(robot, "mimics", {}))
    hold = dict(hold)
    for _ in range(len(mimics)):  # a mimic of a mimic follows once its joint is held
        for name, m in list(mimics.items()):
            if m.joint in hold and m.joint not in mimics:
                hold[name] = m.multiplier * float(hold[m.joint]) + m.offset
                del mimics[name]
    if mimics:
        name, m = next(iter(mimics.items()))
        raise RobotError(
            f"joint {short(name)} is a <mimic> of {m.joint!r}, which this run moves; kinetime "
            f"moves each joint on its own and cannot keep {short(name)} at {m.multiplier:g} x "
            f"{m.joint!r} + {m.offset:g}: hold {m.joint!r} (the cell's hold) or remove the <mimic>",
            str(robot.urdf),
        )
    return hold


def _task(robot: Robot, columns, task) -> Task:
    """The task (given, else what the robot moves); no task column of the CSV left unused."""
    default = robot.default_task()
    the_task = make_task(task, planar_axis=default.plane_axis) if task else default
    unused = [c for c in columns if c in TASK_CHANNELS and c not in the_task.columns]
    if unused:
        raise RobotError(
            f"the trajectory's column {short(unused[0])} is a task channel the task "
            f"{','.join(the_task.columns)} does not use, so it would be dropped; remove it or "
            "choose the task with --task",
            "trajectory",
        )
    return the_task


def _solved(joints, the_task: Task, redundant, hold) -> tuple[str, ...]:
    """The joints IK solves: as many as the task's dimension, else a clear error."""
    clash = [j for j in redundant if j in hold]
    if clash:
        raise RobotError(
            f"joint {short(clash[0])} is both redundant and held; choose one", "--redundant"
        )
    solved = tuple(j for j in joints if j not in redundant and j not in hold)
    if len(solved) != the_task.dim:
        raise RobotError(
            f"the task {','.join(the_task.columns)} has {the_task.dim} dimensions but "
            f"{len(solved)} joints are left for IK ({', '.join(solved) or 'none'}; redundant: "
            f"{', '.join(redundant) or 'none'}; held: {', '.join(hold) or 'none'}); mark "
            f"{abs(len(solved) - the_task.dim)} joint(s) "
            + ("redundant or held" if len(solved) > the_task.dim else "fewer as redundant")
            + " or change --task",
            "--redundant",
        )
    return solved


#: A CSV column of a joint off the tool's chain may vary by this much and still be held [m or rad].
HELD_SPREAD = 1e-9


def _off_chain(
    robot: Robot,
    columns: tuple[str, ...],
    redundant: tuple[str, ...],
    samples: np.ndarray | None,
) -> dict[str, float]:
    """The joints off the base-to-tool chain and the values they are held at.

    Raises:
        RobotError: the CSV moves such a joint (it cannot follow a column it is not retimed
            with), naming it and the fix.
    """
    chain = set(robot.chain)
    neutral = dict(zip(robot.joint_names, robot.neutral_values(), strict=True))
    held = {}
    for name in robot.joint_names:
        if name in chain or name in redundant:
            continue
        held[name] = float(neutral[name])
        if name in columns and samples is not None:
            column = np.asarray(samples)[:, columns.index(name)]
            if np.ptp(column) > HELD_SPREAD:
                raise RobotError(
                    f"joint {short(name)} is not on the chain from the base to the tool "
                    f"{robot.tool_name!r} but moves by {np.ptp(column):.3g} in the trajectory; "
                    "add it to redundant to retime it with the task, or give it a constant column",
                    "trajectory",
                )
            held[name] = float(column[0])
    return held


def joint_matrix(
    robot: Robot, roles: Roles, columns: tuple[str, ...], values: np.ndarray
) -> np.ndarray:
    """Every joint's samples (held ones constant, solved ones NaN when absent), (n, n_joints)."""
    out = np.full((values.shape[0], len(robot.joints)), np.nan)
    for i, name in enumerate(robot.joint_names):
        if name in roles.held:
            out[:, i] = roles.held[name]
        elif name in columns:
            out[:, i] = values[:, columns.index(name)]
    return out


#: Kinds of joints as a report counts the held ones: a kind, and the name fragments that mark it
#: (the first kind that matches; else "other").
JOINT_KINDS = (
    ("fingers", ("finger", "gripper", "thumb", "hand", "jaw", "palm")),
    ("wheels", ("wheel", "caster")),
    ("head", ("head", "neck", "eye")),
    ("torso", ("torso", "waist", "chest")),
    ("legs", ("leg", "hip", "knee", "ankle", "foot")),
    ("arm", ("arm", "shoulder", "elbow", "wrist")),
)


def joint_kinds(names) -> dict[str, int]:
    """How many of the joints ``names`` are of each kind (:data:`JOINT_KINDS` by their names),
    the most common kind first."""
    counts: dict[str, int] = {}
    for name in names:
        low = name.lower()
        kind = next((k for k, marks in JOINT_KINDS if any(m in low for m in marks)), "other")
        counts[kind] = counts.get(kind, 0) + 1
    return dict(sorted(counts.items(), key=lambda kv: -kv[1]))


def links_moved_by(robot: Robot, joint: str) -> set[str]:
    """The links a joint moves: those after it on the kinematic tree (Pinocchio's subtree)."""
    model = robot.model
    subtree = set(model.subtrees[model.getJointId(joint)])
    return {
        f.name for f in model.frames if f.parentJoint in subtree and str(f.type).endswith("BODY")
    }
