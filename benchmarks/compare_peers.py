"""The peers: toppra's TOPPRAsd and ruckig, each replacing every district's motion.

Both retime each district as one path of every column (task channels, redundant joints and the
joints' samples, each an axis) over the district's new duration ``n_k t_M + dP_k``; their output is
resampled at ``n_k + 1`` uniform times of that duration and spliced into the original cycle
(:func:`spliced`). Limits: velocity and acceleration (and jerk, for ruckig) ``factor`` x the
original's peaks (1.5 unless said).

toppra's TOPPRAsd fails on these paths by round-off: its slowest pass (and, in some districts,
its fastest pass too) lands exactly on the edge of the controllable set, and the next stage's LP
is judged infeasible. :class:`TolerantTOPPRAsd` moves each pass's state ``EDGE_RTOL`` (relative)
inside the controllable set before the step, and corrects the requested duration until the
output (toppra's ``ParametrizeSpline``) lasts the duration asked to ``DURATION_TOL``.
"""

from __future__ import annotations

import numpy as np
from compare_measure import Samples

#: Relative distance kept from the edge of the controllable set in TOPPRAsd's passes.
EDGE_RTOL = 1e-7
#: toppra's output must last the requested duration to within this [s].
DURATION_TOL = 1e-9


def district_path(problem, d) -> tuple[np.ndarray, np.ndarray]:
    """Original times [s] (n_k + 1,) and values (n_k + 1, n_columns) of a district's samples."""
    n, dt = problem.trajectory.n_samples, problem.trajectory.dt
    idx = np.arange(d.start, d.end + 1)
    turns = np.floor_divide(idx, n)
    q = problem.samples[idx % n] + turns[:, None] * problem.drift[None, :]
    return idx * dt, q


def spliced(problem, timing, district_samples) -> Samples:
    """Each district's replacement samples, at uniform new times, in the original cycle.

    Args:
        timing: a Timing whose districts and extra times are the case's (its allocation unused).
        district_samples: ``(problem, district, duration) -> values (n_k + 1, n_columns)``.
    """
    n, dt = timing.n_samples, timing.dt
    intervals = np.full(n, dt)
    values = np.array(problem.samples)
    for d in timing.districts:
        duration = d.intervals * dt + d.extra_time
        intervals[d.interval_indices(n)] = duration / d.intervals
        idx = np.arange(d.start, d.end + 1) % n
        turns = np.floor_divide(np.arange(d.start, d.end + 1), n)
        new_q = district_samples(problem, d, duration) - turns[:, None] * problem.drift[None, :]
        values[idx[1:-1]] = new_q[1:-1]
    times = np.concatenate(([0.0], np.cumsum(intervals)[:-1]))
    ends = [d.start % n for d in timing.districts] + [d.end % n for d in timing.districts]
    return Samples(times, values, tuple(ends))


def limits(problem, factor: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Velocity, acceleration, jerk limits per column: ``factor`` x the original's peaks."""
    vel = np.abs(np.gradient(problem.samples, problem.trajectory.dt, axis=0)).max(axis=0)
    m = problem.metrics
    return vel * factor + 1e-6, m.a_peak * factor + 1e-6, m.j_peak * factor + 1e-6


def _tolerant_class():
    import toppra.algorithm as algo

    class TolerantTOPPRAsd(algo.TOPPRAsd):
        """TOPPRAsd whose passes keep EDGE_RTOL inside the controllable set (see the module)."""

        def _forward_step(self, i, x, K_next, slow=False):
            lo, hi = self.problem_data.K[i]
            x = min(max(x, lo + EDGE_RTOL * abs(hi)), hi - EDGE_RTOL * abs(hi))
            return super()._forward_step(i, x, K_next, slow)

        def compute_parameterization(self, sd_start, sd_end, return_data=False, atol=1e-12):
            return super().compute_parameterization(sd_start, sd_end, return_data, atol)

    return TolerantTOPPRAsd


def toppra_retime(problem, d, duration: float, acc_factor: float = 1.5, vel_factor: float = 1.5):
    """TOPPRAsd on a district's path: the duration asked, path speed 1 (the original's) at both
    ends; returns toppra's trajectory (duration checked) or raises RuntimeError."""
    import toppra as ta
    import toppra.constraint as constraint

    ta.setup_logging("ERROR")
    s, q = district_path(problem, d)
    vel = limits(problem, vel_factor)[0]
    acc = limits(problem, acc_factor)[1]
    path = ta.SplineInterpolator(s - s[0], q)
    cons = [
        constraint.JointVelocityConstraint(np.column_stack([-vel, vel])),
        constraint.JointAccelerationConstraint(np.column_stack([-acc, acc])),
    ]
    inst = _tolerant_class()(cons, path, solver_wrapper="seidel")
    asked, traj = duration, None
    for _ in range(4):  # toppra's own duration estimate differs from its output's by ~1e-9 s
        inst.set_desired_duration(asked)
        traj = inst.compute_trajectory(sd_start=1.0, sd_end=1.0)
        if traj is None:
            raise RuntimeError(f"TOPPRAsd found no parametrisation of {duration:.4f} s")
        error = traj.duration - duration
        if abs(error) <= DURATION_TOL:
            return traj
        asked -= error
    raise RuntimeError(
        f"TOPPRAsd returned {traj.duration:.9f} s, not the {duration:.9f} s asked (its fastest or "
        "slowest profile: the duration is out of reach at these limits)"
    )


def toppra_district(problem, d, duration: float, acc_factor: float = 1.5) -> np.ndarray:
    """A district's samples from TOPPRAsd, at n_k + 1 uniform times of ``duration``."""
    traj = toppra_retime(problem, d, duration, acc_factor)
    return traj(np.linspace(0.0, duration, d.intervals + 1))


def gentlest_acceleration(problem, d, duration: float, lo=0.05, hi=1.5, steps=14) -> float:
    """The smallest acceleration factor (velocity kept at 1.5x) at which TOPPRAsd meets the
    duration, by bisection on [lo, hi] to (hi - lo) / 2^steps."""
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        try:
            toppra_retime(problem, d, duration, mid)
            hi = mid
        except RuntimeError:
            lo = mid
    return hi


def ruckig_district(problem, d, duration: float) -> np.ndarray:
    """A district replaced by ruckig's state-to-state motion (the original's position, velocity
    and acceleration at both ends) of minimum duration ``duration``."""
    from ruckig import InputParameter, Result, Ruckig
    from ruckig import Trajectory as RTraj

    s, q = district_path(problem, d)
    orig = problem.original
    dofs = q.shape[1]
    inp = InputParameter(dofs)
    inp.current_position, inp.target_position = q[0], q[-1]
    inp.current_velocity, inp.target_velocity = orig(s[0], 1), orig(s[-1], 1)
    inp.current_acceleration, inp.target_acceleration = orig(s[0], 2), orig(s[-1], 2)
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = limits(problem, 1.5)
    inp.minimum_duration = duration
    traj = RTraj(dofs)
    result = Ruckig(dofs).calculate(inp, traj)
    if result not in (Result.Working, Result.Finished):
        raise RuntimeError(f"ruckig: {result}")
    if abs(traj.duration - duration) > 1e-6:
        raise RuntimeError(f"ruckig needs {traj.duration:.4f} s, not the {duration:.4f} s given")
    return np.array([traj.at_time(t)[0] for t in np.linspace(0, duration, d.intervals + 1)])
