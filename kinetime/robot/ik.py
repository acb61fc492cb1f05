"""Numerical IK of the non-redundant joints (METHOD.md steps 4-5), with Pinocchio.

Damped least squares on the joints being solved, the redundant and held joints fixed, joint limits
enforced by clamping; converged when every task residual is at most 1e-9 (m or rad; a 6-D task's
rotation error is the angle of ``log3(R R_target^T)``). The task form (:mod:`.tasks`) gives the
errors and their Jacobian rows; the solver never asks which form it holds. Many samples
are solved together: each iteration makes one pass of Pinocchio calls (Jacobian and tool placement
per sample) and one batched linear solve. Warm starts keep the solution on the original's branch.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import IKError, RobotError
from .model import Robot
from .tasks import Task

#: A sample has converged when every task residual is at most this [m or rad]...
TOLERANCE = 1e-9
#: ...but iterations go on (Newton is quadratic: usually no extra step) to this, so the joints,
#: not only the task, are within 1e-9 of the exact solution.
POLISH = 1e-12
MAX_ITERATIONS = 60
#: Damping of the least-squares step (relative to the Jacobian's scale).
DAMPING = 1e-10
#: Largest step of one iteration, per joint [m or rad].
MAX_STEP = 0.3
#: A task Jacobian whose smallest singular value is below this times its largest has lost rank
#: (or so nearly that the joints would race); the examples' cycles stay above 0.04.
RANK_TOLERANCE = 1e-4


@dataclass(frozen=True)
class IKResult:
    """Joint values solved for many samples.

    Attributes:
        values: every joint, shape (n, n_joints).
        residual: max |task residual| per sample, shape (n,) [m or rad].
        iterations: iterations of the batch.
    """

    values: np.ndarray
    residual: np.ndarray
    iterations: int


class IKSolver:
    """Solves the task for the ``free`` joints, the others fixed at the values they are given.

    Args:
        robot: the model.
        task: the task channels the targets are given in.
        free: names of the joints to solve; their count must equal the task's dimension.
    """

    @classmethod
    def for_roles(cls, robot: Robot, roles) -> IKSolver:
        """The solver of a run's non-redundant joints (:class:`~kinetime.robot.roles.Roles`)."""
        return cls(robot, roles.task, roles.solved)

    def __init__(self, robot: Robot, task: Task, free: tuple[str, ...]) -> None:
        self.robot, self.task = robot, task
        self.free = tuple(free)
        self.free_index = np.array([robot.joint_names.index(n) for n in free], dtype=int)
        self.free_v = np.array([robot.joint(n).iv for n in free], dtype=int)
        self.lower = robot.lower()[self.free_index]
        self.upper = robot.upper()[self.free_index]

    def _kinematics(self, values: np.ndarray):
        """Tool positions (n, 3) [m], rotations (n, 3, 3) and world-aligned frame Jacobians
        restricted to the free joints (n, 6, n_free), in the world, at joint values (n, n_joints).
        """
        import pinocchio as pin

        robot = self.robot
        m, d, fid = robot.model, robot.data, robot.tool_id
        n = len(values)
        jac6 = np.empty((n, 6, m.nv))
        pos = np.empty((n, 3))
        rot = np.empty((n, 3, 3))
        lwa, frames = pin.LOCAL_WORLD_ALIGNED, d.oMf
        # joint values are Pinocchio's configuration unless a continuous joint takes (cos, sin)
        configs = values if m.nq == len(robot.joints) else [robot.q(v) for v in values]
        for i, q in enumerate(configs):
            jac6[i] = pin.computeFrameJacobian(m, d, q, fid, lwa)
            placement = frames[fid]
            pos[i] = placement.translation
            rot[i] = placement.rotation
        jac6 = jac6[:, :, self.free_v]
        if not np.array_equal(robot.base, np.eye(4)):  # world-frame task: rotate all by the base
            pos, rot = robot.to_world(pos, rot)
            rb = robot.base[:3, :3]
            jac6 = np.concatenate(
                [
                    np.einsum("ij,njk->nik", rb, jac6[:, :3]),
                    np.einsum("ij,njk->nik", rb, jac6[:, 3:]),
                ],
                axis=1,
            )
        return pos, rot, jac6

    def _evaluate(self, values: np.ndarray, targets: np.ndarray):
        """Errors (n, dim) and their Jacobians (n, dim, n_free) at joint values (n, n_joints)."""
        pos, rot, jac6 = self._kinematics(values)
        return self.task.error(pos, rot, targets), self.task.jacobian(pos, rot, jac6, targets)

    def solve(
        self, targets: np.ndarray, seed: np.ndarray, times: np.ndarray | None = None
    ) -> IKResult:
        """Solve every sample from its own seed.

        Args:
            targets: task channel values, shape (n, task.dim) [m, rad].
            seed: joint values to start from, shape (n, n_joints); non-free joints stay as given.
            times: sample times [s] for error messages.

        Raises:
            IKError: a sample did not converge; names its time, residual and likely cause.
        """
        targets = np.atleast_2d(np.asarray(targets, dtype=float))
        values = np.array(seed, dtype=float, copy=True)
        active = np.arange(len(values))
        residual = np.full(len(values), np.inf)
        iterations = 0
        for iteration in range(1, MAX_ITERATIONS + 1):
            iterations = iteration
            err, jac = self._evaluate(values[active], targets[active])
            res = self.task.residual(err)
            residual[active] = res
            done = res <= POLISH
            active, err, jac = active[~done], err[~done], jac[~done]
            if len(active) == 0:
                break
            values[active[:, None], self.free_index] += _dls_step(jac, err)
            values[:, self.free_index] = np.clip(values[:, self.free_index], self.lower, self.upper)
        else:
            err, jac = self._evaluate(values[active], targets[active])
            residual[active] = self.task.residual(err)
            if np.any(residual[active] > TOLERANCE):
                worst = int(np.argmax(residual[active]))
                bad = active[worst]
                raise self._failure(bad, values[bad], residual[bad], jac[worst], times)
        return IKResult(values, residual, iterations)

    def check_rank(self, values: np.ndarray, times: np.ndarray, lost_share: float = 0.0) -> None:
        """Refuse a task the solved joints cannot meet: its Jacobian with respect to them must
        keep full rank at all but at most ``lost_share`` of the samples (0 for a task the user
        gives; joint-space input may cross a singularity, say a wrist's, on its way).

        Args:
            values: joint values of the samples (e.g. the original cycle's), (n, n_joints).
            times: their times [s].
            lost_share: the share of samples that may lose the rank.

        Raises:
            RobotError: the rank is lost (at the worst sample: its time, the rank, the channel
                that does not move independently of the others).
        """
        pos, rot, jac6 = self._kinematics(np.atleast_2d(values))
        jac = self.task.jacobian(pos, rot, jac6)
        sv = np.linalg.svd(jac, compute_uv=False)
        ratio = sv[:, -1] / np.maximum(sv[:, 0], 1e-300)
        lost = ratio < RANK_TOLERANCE
        if not np.any(lost) or lost.mean() <= lost_share:
            return
        i = int(np.argmin(ratio))
        rank = int(np.sum(sv[i] >= RANK_TOLERANCE * sv[i, 0]))
        u = np.linalg.svd(jac[i])[0]
        channel = self.task.channels[int(np.argmax(np.abs(u[:, -1])))]
        first = float(times[np.argmax(lost)])
        raise RobotError(
            f"the task {','.join(self.task.columns)} cannot be met by the solved joints "
            f"{', '.join(self.free)}: its Jacobian has rank {rank} of {self.task.dim} at "
            f"{int(lost.sum())} of {len(lost)} samples (first at t = {first:.6f} s; {channel} "
            "does not move independently of the other channels); give a task the robot can "
            "move (--task), or other --redundant joints",
            "--task",
        )

    def solve_path(
        self,
        targets: np.ndarray,
        fixed: np.ndarray,
        start: np.ndarray,
        times: np.ndarray,
        stride: int = 32,
    ) -> IKResult:
        """Solve a sampled path without seeds: a continuation along every ``stride``-th sample
        from ``start`` (each warm-started from the one before), then all samples seeded by
        interpolating those, so the whole path stays on ``start``'s branch.

        Args:
            targets: task values, shape (n, dim).
            fixed: joint values with the non-free joints set, shape (n, n_joints).
            start: joint values whose branch to follow (free joints used as the first seed).
            times: sample times [s].
        """
        n = len(targets)
        coarse = np.arange(0, n, stride)
        seeds = np.array(fixed, dtype=float, copy=True)
        current = np.array(start, dtype=float)
        solved = np.empty((len(coarse), len(self.free_index)))
        for j, i in enumerate(coarse):
            guess = seeds[i].copy()
            if j >= 2:
                guess[self.free_index] = 2 * solved[j - 1] - solved[j - 2]
            else:
                guess[self.free_index] = current[self.free_index]
            guess[self.free_index] = np.clip(guess[self.free_index], self.lower, self.upper)
            r = self.solve(targets[i : i + 1], guess[None, :], times[i : i + 1])
            solved[j] = r.values[0, self.free_index]
            current = r.values[0]
        for c in range(len(self.free_index)):
            seeds[:, self.free_index[c]] = np.interp(np.arange(n), coarse, solved[:, c])
        seeds[coarse[:, None], self.free_index] = solved
        return self.solve(targets, seeds, times)

    def _failure(self, i, values, residual, jac, times) -> IKError:
        """The error for sample ``i``: its joint values (n_joints,), residual and Jacobian
        (dim, n_free) after the last iteration."""
        t = float(times[i]) if times is not None else float("nan")
        free = values[self.free_index]
        at_limit = [
            self.free[k]
            for k in range(len(free))
            if np.isclose(free[k], self.lower[k], atol=1e-9)
            or np.isclose(free[k], self.upper[k], atol=1e-9)
        ]
        sv = np.linalg.svd(jac, compute_uv=False)
        if at_limit:
            cause = f"joint limit ({', '.join(at_limit)} at its limit)"
        elif sv[-1] < 1e-6 * max(sv[0], 1e-12):
            cause = "singular (the Jacobian loses rank)"
        else:
            cause = "out of reach"
        return IKError(
            f"IK failed at t = {t:.6f} s: residual {residual:.3g} after {MAX_ITERATIONS} "
            f"iterations; likely cause: {cause}; check the pose is reachable with the redundant "
            "joints' values there",
            t,
            float(residual),
            cause.split(" (")[0],
        )


def _dls_step(jac: np.ndarray, err: np.ndarray) -> np.ndarray:
    """Damped least-squares steps dq = -J^T (J J^T + l^2 I)^-1 e, batched, clipped to MAX_STEP."""
    n, dim, _ = jac.shape
    scale = np.abs(jac).max(axis=(1, 2))[:, None, None] + 1e-12
    jjt = jac @ jac.transpose(0, 2, 1) + (DAMPING * scale) ** 2 * np.eye(dim)
    try:
        weights = np.linalg.solve(jjt, err[:, :, None])[:, :, 0]
    except np.linalg.LinAlgError:  # an exactly singular Jacobian: least squares instead
        weights = np.einsum("nij,nj->ni", np.linalg.pinv(jjt), err)
    step = -np.einsum("nji,nj->ni", jac, weights)
    big = np.abs(step).max(axis=1, keepdims=True)
    return step * np.minimum(1.0, MAX_STEP / np.maximum(big, 1e-300))
