"""Closed-form kinematics of the shipped planar feeder ``robots/feeder5.urdf`` (DOMAIN.md).

The reference the numerical IK is tested against, and the IK of the example generator. Angles in
[rad]; ``phi = R2 + R5 + R6`` is the tool's direction in the x-z plane, so the tool frame's world
pitch (about +y) is ``-phi``.
"""

from __future__ import annotations

import numpy as np

BOOM = 1.20
FOREARM = 1.00
TOOL = 0.25


def _u(a: np.ndarray) -> np.ndarray:
    return np.stack([np.cos(a), np.sin(a)], axis=-1)


def feeder5_fk(d1, r2, d4, r5, r6) -> np.ndarray:
    """Tool (x, z, phi) from joint values; broadcasts, returns shape (..., 3)."""
    d1, r2, d4, r5, r6 = np.broadcast_arrays(*map(np.asarray, (d1, r2, d4, r5, r6)))
    phi = r2 + r5 + r6
    p = (BOOM + d4)[..., None] * _u(r2) + FOREARM * _u(r2 + r5) + TOOL * _u(phi)
    p[..., 1] += d1
    return np.concatenate([p, phi[..., None]], axis=-1)


def feeder5_ik(x, z, phi, d4, r6, branch: int = 1) -> np.ndarray:
    """D1, R2, R5 from the tool (x, z, phi) and the redundant D4, R6.

    ``w = p - 0.25 u(phi) - 1.00 u(phi - R6)``, ``R2 = +-acos(w_x / (1.20 + D4))``,
    ``D1 = w_z - (1.20 + D4) sin R2``, ``R5 = phi - R6 - R2``; ``branch`` +1 takes R2 in [0, pi]
    (boom above the R2 axis), -1 the other. R5 is wrapped into [-pi, pi].

    Returns:
        shape (..., 3): D1 [m], R2 [rad], R5 [rad]; NaN where out of reach.
    """
    x, z, phi, d4, r6 = np.broadcast_arrays(*map(np.asarray, (x, z, phi, d4, r6)))
    w = np.stack([x, z], axis=-1) - TOOL * _u(phi) - FOREARM * _u(phi - r6)
    boom = BOOM + d4
    with np.errstate(invalid="ignore"):
        r2 = np.arccos(w[..., 0] / boom)
    if branch < 0:
        r2 = np.where(-r2 < -np.pi / 6 - 1e-12, 2 * np.pi - r2, -r2)
    d1 = w[..., 1] - boom * np.sin(r2)
    r5 = (phi - r6 - r2 + np.pi) % (2 * np.pi) - np.pi
    return np.stack([d1, r2, r5], axis=-1)
