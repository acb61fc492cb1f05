"""Numerical IK of the non-redundant joints (METHOD.md steps 4-5), with Pinocchio.

Damped least squares on the joints being solved, the redundant and held joints fixed, joint limits
enforced by clamping; converged when every task residual is at most 1e-9 (m or rad; a 6-D task's
rotation error is the angle of ``log3(R R_target^T)``). The task form (:mod:`.tasks`) gives the
errors and their Jacobian rows; the solver never asks which form it holds. Many samples
are solved together: each iteration evaluates the tool poses and Jacobians of all of them at once
(:meth:`~kinetime.robot.kinematics.Chain.frame_jacobian`; a few samples call Pinocchio one by one,
which is faster there) and makes one batched linear solve. Warm starts keep the solution on the
original's branch.

A path without seeds is solved by a continuation along every ``stride``-th sample, each step's
guess extrapolated from the two before. The steps depend on one another; they are not taken one
at a time but guessed (a coarser continuation, interpolated) and then checked all at once: every
step is solved from the guess the steps before it give, and the guesses are kept up to the first
step whose solution differs from them; from there the guessing starts again. The result is the
step-by-step continuation's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import IKError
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
#: Batches of at least this many samples take the batched kinematics; smaller ones (a
#: continuation's single steps) call Pinocchio sample by sample, faster for so few (measured:
#: the two cost the same at about 30 samples on feeder5, 100 on press7).
BATCHED_FROM = 48
#: A continuation is first guessed along every this-many-th of its steps (see the module)...
SPECULATION = 4
#: ...each of those solved only this far [m or rad] (the guesses need the branch, not digits)...
GUESS_TOLERANCE = 1e-6
#: ...and the guesses, then the check, solved in at most this many iterations at once; a step
#: the check leaves unsolved is solved alone, as the step-by-step continuation solves it.
SPECULATIVE_ITERATIONS = 8
#: A continuation step's solution agrees with its guess when no free joint differs by more than
#: this [m or rad] (the solutions of one root differ by about 1e-12; distinct roots by far more).
AGREEMENT = 1e-9


#: Identity matrices: the base of a robot at the world's origin (4, 4), the damping's (6, 6).
_NO_BASE, _IDENTITY = np.eye(4), np.eye(6)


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
        bounds: (lower, upper) of every joint [m or rad], (n_joints,) each, that the solution is
            kept inside; default the URDF's ranges.
    """

    @classmethod
    def for_roles(cls, robot: Robot, roles, bounds=None) -> IKSolver:
        """The solver of a run's non-redundant joints (:class:`~kinetime.robot.roles.Roles`);
        ``bounds``: (lower, upper) of every joint, (n_joints,) each, in place of the URDF's."""
        return cls(robot, roles.task, roles.solved, bounds)

    def __init__(
        self,
        robot: Robot,
        task: Task,
        free: tuple[str, ...],
        bounds: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> None:
        self.robot, self.task = robot, task
        self.free = tuple(free)
        self.free_index = np.array([robot.joint_names.index(n) for n in free], dtype=int)
        self.free_v = np.array([robot.joint(n).iv for n in free], dtype=int)
        self.free_ids = [int(robot.model.getJointId(n)) for n in free]
        lower, upper = bounds if bounds is not None else (robot.lower(), robot.upper())
        self.lower = np.asarray(lower, dtype=float)[self.free_index]
        self.upper = np.asarray(upper, dtype=float)[self.free_index]

    def _kinematics(self, values: np.ndarray):
        """Tool positions (n, 3) [m], rotations (n, 3, 3) and world-aligned frame Jacobians
        restricted to the free joints (n, 6, n_free), in the world, at joint values (n, n_joints).
        """
        robot = self.robot
        n = len(values)
        if n >= BATCHED_FROM:
            return robot._chain().frame_jacobian(values, robot.tool_id, self.free_ids, robot.base)
        import pinocchio as pin

        m, d, fid, free = robot.model, robot.data, robot.tool_id, self.free_v
        jac6 = np.empty((n, 6, len(free)))
        pos = np.empty((n, 3))
        rot = np.empty((n, 3, 3))
        lwa, frames = pin.LOCAL_WORLD_ALIGNED, d.oMf
        # joint values are Pinocchio's configuration unless a continuous joint takes (cos, sin)
        configs = values if m.nq == len(robot.joints) else [robot.q(v) for v in values]
        for i, q in enumerate(configs):
            jac6[i] = pin.computeFrameJacobian(m, d, q, fid, lwa)[:, free]
            placement = frames[fid]
            pos[i] = placement.translation
            rot[i] = placement.rotation
        if not (robot.base == _NO_BASE).all():  # world-frame task: rotate all by the base
            pos, rot = robot.to_world(pos, rot)
            rb = robot.base[:3, :3]
            jac6 = np.concatenate([rb @ jac6[:, :3], rb @ jac6[:, 3:]], axis=1)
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
        values, residual, iterations, stuck, jac = self._newton(targets, seed)
        if np.any(residual[stuck] > TOLERANCE):
            worst = int(np.argmax(residual[stuck]))
            bad = stuck[worst]
            raise self._failure(bad, values[bad], residual[bad], jac[worst], times)
        return IKResult(values, residual, iterations)

    def _newton(
        self,
        targets: np.ndarray,
        seed: np.ndarray,
        iterations_at_most: int = MAX_ITERATIONS,
        polish: float = POLISH,
    ):
        """The iterations of :meth:`solve`, without the verdict: joint values (n, n_joints),
        residuals (n,), the iterations made, the samples still above ``polish`` after
        ``iterations_at_most`` (indices, (k,)) and their last Jacobians (k, dim, n_free)."""
        values = np.array(seed, dtype=float, copy=True)
        active = np.arange(len(values))
        residual = np.full(len(values), np.inf)
        iterations = 0
        for iteration in range(1, iterations_at_most + 1):
            iterations = iteration
            err, jac = self._evaluate(values[active], targets[active])
            res = self.task.residual(err)
            residual[active] = res
            done = res <= polish
            active, err, jac = active[~done], err[~done], jac[~done]
            if len(active) == 0:
                return values, residual, iterations, active, jac
            values[active[:, None], self.free_index] += _dls_step(jac, err)
            values[:, self.free_index] = np.clip(values[:, self.free_index], self.lower, self.upper)
        err, jac = self._evaluate(values[active], targets[active])
        residual[active] = self.task.residual(err)
        return values, residual, iterations, active, jac

    def task_jacobian(self, values: np.ndarray) -> np.ndarray:
        """The task's Jacobian with respect to the free joints at joint values (n, n_joints),
        shape (n, dim, n_free) (its rank: :func:`~kinetime.robot.rank.check_rank`)."""
        pos, rot, jac6 = self._kinematics(values)
        return self.task.jacobian(pos, rot, jac6)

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
        solved = self._continuation(targets[coarse], seeds[coarse], start, times[coarse])
        for c in range(len(self.free_index)):  # straight lines: the same seeds as step by step
            seeds[:, self.free_index[c]] = np.interp(np.arange(n), coarse, solved[:, c])
        seeds[coarse[:, None], self.free_index] = solved
        return self.solve(targets, seeds, times)

    def _continuation(
        self, targets: np.ndarray, fixed: np.ndarray, start: np.ndarray, times: np.ndarray
    ) -> np.ndarray:
        """The free joints (m, n_free) of a continuation along m samples: sample 0 solved from
        ``start``, sample 1 from sample 0, sample j from ``2 q[j-1] - q[j-2]`` (clipped to the
        limits), the non-free joints as ``fixed`` (m, n_joints) gives them.

        The steps are guessed, then checked together (see the module): a round keeps the
        guesses up to the first step that does not reproduce its guess, and that step's solution
        (it was solved from kept steps); so every round keeps at least one step, and the result
        is the step-by-step continuation's.

        Raises:
            IKError: the first step that does not converge.
        """
        m, free = len(targets), self.free_index
        solved = np.empty((m, len(free)))
        done, spread = 0, SPECULATION
        while done < m:
            guessed = self._guess_steps(targets, fixed, start, solved, done, spread)
            path = np.concatenate([solved[:done], guessed])
            seeds = fixed[done:].copy()
            seeds[:, free] = self._step_guesses(path, start, done)
            values, residual, *_ = self._newton(targets[done:], seeds, SPECULATIVE_ITERATIONS)
            agree = (residual <= POLISH) & (
                np.abs(values[:, free] - guessed).max(axis=1) <= AGREEMENT
            )
            kept = int(np.argmin(agree)) if not agree.all() else len(agree)
            solved[done : done + kept] = values[:kept, free]
            if kept < len(agree):  # the step-by-step continuation's step, from kept steps
                i = done + kept
                if residual[kept] <= POLISH:  # as the step-by-step continuation stopped
                    solved[i] = values[kept, free]
                else:  # more iterations, or the step's failure
                    one = self.solve(targets[i : i + 1], seeds[kept : kept + 1], times[i : i + 1])
                    solved[i] = one.values[0, free]
                kept += 1
                spread = max(1, spread // 2)
            done += kept
        return solved

    def _step_guesses(self, path: np.ndarray, start: np.ndarray, first: int) -> np.ndarray:
        """The continuation's guess of each step from ``first`` on, from the steps before it in
        ``path`` (m, n_free): shape (m - first, n_free)."""
        before = np.concatenate(
            [start[None, self.free_index], path[:1], 2 * path[1:-1] - path[:-2]]
        )
        return np.clip(before[first : len(path)], self.lower, self.upper)

    def _guess_steps(
        self,
        targets: np.ndarray,
        fixed: np.ndarray,
        start: np.ndarray,
        solved: np.ndarray,
        done: int,
        spread: int,
    ) -> np.ndarray:
        """Guessed solutions (m - done, n_free) of the continuation's steps from ``done`` on,
        ``solved[:done]`` kept: a continuation along every ``spread``-th step (and the last),
        then every step solved from those interpolated. A step that does not converge keeps its
        last iterate (the check refuses it)."""
        m, free = len(targets), self.free_index
        top = np.unique(np.append(np.arange(done, m, spread), m - 1))
        known_at, known = list(range(max(0, done - 2), done)), list(solved[max(0, done - 2) : done])
        for i in top:
            if len(known) >= 2:  # extrapolated from the two steps before, as far as this one
                (i0, q0), (i1, q1) = zip(known_at[-2:], known[-2:], strict=True)
                guess = q1 + (q1 - q0) * (i - i1) / (i1 - i0)
            else:
                guess = known[-1] if known else start[free]
            seed = fixed[i].copy()
            seed[free] = np.clip(guess, self.lower, self.upper)
            known_at.append(int(i))
            known.append(self._guess_one(targets[i], seed))
        at, values = np.array(known_at[-len(top) :]), np.array(known[-len(top) :])
        seeds = fixed[done:].copy()
        seeds[:, free] = _interpolated(at, values, np.arange(done, m))
        return self._newton(targets[done:], seeds, SPECULATIVE_ITERATIONS)[0][:, free]

    def _guess_one(self, target: np.ndarray, seed: np.ndarray) -> np.ndarray:
        """One sample's free joints (n_free,) solved to GUESS_TOLERANCE from ``seed``
        (n_joints,) in at most SPECULATIVE_ITERATIONS: :meth:`_newton`'s steps for a single
        sample, without the bookkeeping of many."""
        values, target, free = seed[None, :].copy(), target[None, :], self.free_index
        for _ in range(SPECULATIVE_ITERATIONS):
            pos, rot, jac6 = self._kinematics(values)
            err = self.task.error(pos, rot, target)
            if self.task.residual(err)[0] <= GUESS_TOLERANCE:
                break
            jac = self.task.jacobian(pos, rot, jac6, target)
            step = values[0, free] + _dls_step(jac, err)[0]
            values[0, free] = np.minimum(np.maximum(step, self.lower), self.upper)
        return values[0, free]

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


def _interpolated(at: np.ndarray, values: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Values (m, k) known at increasing sample indices ``at`` (m,), interpolated at ``x`` (n,):
    a cubic Hermite curve through them (Catmull-Rom: the slope at a point is the chord's between
    its neighbours; one-sided at the ends), held at the end values outside; shape (n, k). Closer
    to a smooth path's solutions than straight lines (the guesses then take an iteration
    fewer)."""
    at, values = np.asarray(at, dtype=float), np.asarray(values, dtype=float)
    if len(at) == 1:
        return np.repeat(values, len(x), axis=0)
    ahead = np.vstack(
        [values[1:2] - values[:1], values[2:] - values[:-2], values[-1:] - values[-2:-1]]
    )
    wide = np.concatenate([at[1:2] - at[:1], at[2:] - at[:-2], at[-1:] - at[-2:-1]])
    slope = ahead / wide[:, None]
    seg = np.clip(np.searchsorted(at, x, side="right") - 1, 0, len(at) - 2)
    h = at[seg + 1] - at[seg]
    u = np.clip((x - at[seg]) / h, 0.0, 1.0)[:, None]
    u2, u3 = u * u, u * u * u
    return (
        (2 * u3 - 3 * u2 + 1) * values[seg]
        + (u3 - 2 * u2 + u) * h[:, None] * slope[seg]
        + (-2 * u3 + 3 * u2) * values[seg + 1]
        + (u3 - u2) * h[:, None] * slope[seg + 1]
    )


def _dls_step(jac: np.ndarray, err: np.ndarray) -> np.ndarray:
    """Damped least-squares steps dq = -J^T (J J^T + l^2 I)^-1 e, batched, clipped to MAX_STEP."""
    dim = jac.shape[1]
    scale = np.abs(jac).max(axis=(1, 2))[:, None, None] + 1e-12
    jjt = jac @ jac.transpose(0, 2, 1) + (DAMPING * scale) ** 2 * _IDENTITY[:dim, :dim]
    try:
        weights = np.linalg.solve(jjt, err[:, :, None])[:, :, 0]
    except np.linalg.LinAlgError:  # an exactly singular Jacobian: least squares instead
        weights = np.einsum("nij,nj->ni", np.linalg.pinv(jjt), err)
    step = -np.einsum("nji,nj->ni", jac, weights)
    big = np.abs(step).max(axis=1, keepdims=True)
    return step * np.minimum(1.0, MAX_STEP / np.maximum(big, 1e-300))
