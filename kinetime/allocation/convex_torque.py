"""The joint torques' limits in the convex allocation (:mod:`.convex`).

Along a district's path (the original's joints ``r(s)``, ``'`` for d/ds) the retimed joints
move with q' = r'/phi and q'' = r''/phi^2 - r' phi'/phi^3 (``phi = 1 + u``). The torque
tau = M(q) q'' + C(q, q') q' + g(q) is then

    tau = g + P / phi^2 - Q phi' / phi^3,   g = ID(r, 0, 0), P = ID(r, r', r'') - g,
                                            Q = ID(r, 0, r') - g = M(r) r'

(ID: Pinocchio's RNEA, :func:`~kinetime.dynamics.torques.joint_torques`): linear in the
squared path speed b = 1/phi^2 and its derivative, as toppra's ``JointTorqueConstraint`` and
Drake's ``AddJointTorqueLimit`` write it, and linearised in ``u``'s coefficients by each
Gauss-Newton step like the jerk (:mod:`.convex_steps`). The payload counts where the cycle
carries it. A node whose gravity torque alone exceeds its joint's limit cannot be helped by any
timing: its row is left out (the final run reports the excess). Where the limits cannot be kept
everywhere (the original exceeds them next to a die area, whose timing is kept), the steps try
the ``"relaxed"`` caps: the limit where the original keeps within it, and the original's own
|tau| where it does not (the retime no worse than the original there).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..dynamics import carried_mask, dynamic_model, effort_limits, has_inertia
from ..dynamics.profile import carried_torques, carried_windows

if TYPE_CHECKING:
    from ..run.problem import Problem

#: The share of each joint's torque limit the steps keep to (the final run measures the refit).
TORQUE_SHARE = 0.97


@dataclass(frozen=True)
class TorqueTerms:
    """A district's torque terms at its nodes, for the joints with a torque limit.

    Attributes:
        g, P, Q: shape (n_nodes, n_limited) [N m or N] (see the module's description).
        cap: each node's and joint's limit x TORQUE_SHARE, inf where gravity alone exceeds it,
            shape (n_nodes, n_limited).
    """

    g: np.ndarray
    P: np.ndarray
    Q: np.ndarray
    cap: np.ndarray

    def caps(self, mode: str) -> np.ndarray:
        """The caps of ``mode``: "strict" (:attr:`cap`) or "relaxed" (at least the original's
        |tau| = |g + P|, phi = 1), shape (n_nodes, n_limited)."""
        if mode == "strict":
            return self.cap
        return np.maximum(self.cap, np.abs(self.g + self.P))

    def torque(self, phi: np.ndarray, dphi: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
        """tau at the nodes (n, k) for phi, phi' (n,), and d tau / d(phi, phi') (each (n, k))."""
        p, dp = phi[:, None], dphi[:, None]
        tau = self.g + self.P / p**2 - self.Q * dp / p**3
        return tau, [-2 * self.P / p**3 + 3 * self.Q * dp / p**4, -self.Q / p**3]


def torque_terms(problem: Problem, s: np.ndarray) -> TorqueTerms | None:
    """The torque terms at the original times ``s`` [s] (a district's nodes), or None: no
    robot, no inertias, or no joint with a torque limit."""
    robot = problem.robot
    if robot is None or not has_inertia(robot.model):
        return None
    limit, _ = effort_limits(robot, problem.limits)
    limited = [i for i, name in enumerate(robot.joint_names) if math.isfinite(limit[name])]
    if not limited:
        return None
    n_ch, n_j = problem.n_channels, len(robot.joints)
    r0, r1, r2 = (d[:, n_ch : n_ch + n_j] for d in problem.original.derivatives(s, (0, 1, 2)))
    model, payload = dynamic_model(robot), problem.payload
    loaded = dynamic_model(robot, payload) if payload is not None else None
    dt = problem.trajectory.dt
    carried = carried_mask(s, carried_windows(payload, dt * np.arange(len(problem.samples))))
    zero = np.zeros_like(r1)

    def inverse(v, a):
        return carried_torques(robot, model, loaded, r0, v, a, carried)[:, limited]

    g = inverse(zero, zero)
    cap = TORQUE_SHARE * np.array([limit[robot.joint_names[i]] for i in limited])
    cap = np.where(np.abs(g) < cap, cap, np.inf)
    return TorqueTerms(g, inverse(r1, r2) - g, inverse(zero, r1) - g, cap)
