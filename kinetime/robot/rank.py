"""The task Jacobian's rank (METHOD.md step 4): a task the solved joints cannot meet is refused
before IK runs into it.

:func:`check_rank` measures, at the samples of a cycle, the ratio of the smallest to the
largest singular value of the task's Jacobian with respect to the joints that
:class:`~kinetime.robot.ik.IKSolver` solves; below :data:`RANK_TOLERANCE` the rank is lost. A
bound that needs no SVD (:func:`surely_full_rank`) spares the singular values wherever it
already proves the rank.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..errors import RobotError

if TYPE_CHECKING:
    from .ik import IKSolver

#: A task Jacobian whose smallest singular value is below this times its largest has lost rank
#: (or so nearly that the joints would race); the examples' cycles stay above 0.04.
RANK_TOLERANCE = 1e-4


def check_rank(
    solver: IKSolver, values: np.ndarray, times: np.ndarray, lost_share: float = 0.0
) -> None:
    """Refuse a task the solved joints cannot meet: its Jacobian with respect to them must
    keep full rank at all but at most ``lost_share`` of the samples (0 for a task the user
    gives; joint-space input may cross a singularity, say a wrist's, on its way).

    Args:
        solver: the IK solver of the task and its solved joints.
        values: joint values of the samples (e.g. the original cycle's), (n, n_joints).
        times: their times [s].
        lost_share: the share of samples that may lose the rank.

    Raises:
        RobotError: the rank is lost (at the worst sample: its time, the rank, the channel
            that does not move independently of the others).
    """
    task = solver.task
    jac = solver.task_jacobian(np.atleast_2d(values))
    unsure = np.flatnonzero(~surely_full_rank(jac))  # singular values only there
    if len(unsure) == 0:
        return
    sv = np.linalg.svd(jac[unsure], compute_uv=False)
    ratio = np.full(len(jac), np.inf)  # the others' are above the tolerance
    ratio[unsure] = sv[:, -1] / np.maximum(sv[:, 0], 1e-300)
    lost = ratio < RANK_TOLERANCE
    if not np.any(lost) or lost.mean() <= lost_share:
        return
    i = int(np.argmin(ratio))
    u, sv_i, _ = np.linalg.svd(jac[i])
    rank = int(np.sum(sv_i >= RANK_TOLERANCE * sv_i[0]))
    channel = task.channels[int(np.argmax(np.abs(u[:, -1])))]
    first = float(times[np.argmax(lost)])
    raise RobotError(
        f"the task {','.join(task.columns)} cannot be met by the solved joints "
        f"{', '.join(solver.free)}: its Jacobian has rank {rank} of {task.dim} at "
        f"{int(lost.sum())} of {len(lost)} samples (first at t = {first:.6f} s; {channel} "
        "does not move independently of the other channels); give a task the robot can "
        "move (--task), or other --redundant joints",
        "--task",
    )


def surely_full_rank(jac: np.ndarray) -> np.ndarray:
    """Which Jacobians (n, dim, n_free) keep a ratio of extreme singular values of at least
    RANK_TOLERANCE, by a bound that needs no SVD (shape (n,); False: maybe not).

    The squared ratio is at least det(G) / trace(G)^dim (G = J J^T, whose eigenvalues are the
    squared singular values: det(G) <= s_min^2 s_max^(2 dim - 2), trace(G) >= s_max^2). The
    bound must clear twice the squared tolerance, far more than det's rounding there (about
    1e-8 relative) needs.
    """
    gram = jac @ jac.transpose(0, 2, 1)
    with np.errstate(all="ignore"):
        bound = np.linalg.det(gram) / np.trace(gram, axis1=1, axis2=2) ** jac.shape[1]
    return bound >= 2 * RANK_TOLERANCE**2
