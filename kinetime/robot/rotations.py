"""Rotations, batched: angle wrapping, fixed-axis XYZ angles along a path, the SO(3) exponential
and logarithm (scipy's ``Rotation``) and the logarithm's Jacobian.

Every function takes many rotations at once: matrices of shape (n, 3, 3), rotation vectors and
angle triples of shape (n, 3). Rotation vectors ``r`` are axis times angle [rad], with
``R = exp([r]x)``; :func:`log3` returns the one with ``|r| <= pi``. Fixed-axis XYZ angles
``(roll, pitch, yaw)`` mean ``R = Rz(yaw) Ry(pitch) Rx(roll)``.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

#: Below this cos(pitch), fixed-axis XYZ angles are taken as in gimbal lock (only roll -/+ yaw is
#: defined): yaw is held, which costs at most pi times this [rad] of rotation.
GIMBAL_LOCK = 1e-10


def wrap_angle(angle: np.ndarray) -> np.ndarray:
    """Angles [rad] wrapped into [-pi, pi), any shape."""
    return (np.asarray(angle, dtype=float) + np.pi) % (2 * np.pi) - np.pi


def skew(vectors: np.ndarray) -> np.ndarray:
    """Cross-product matrices ``[v]x`` of vectors (n, 3), shape (n, 3, 3)."""
    v = np.asarray(vectors, dtype=float)
    out = np.zeros((*v.shape[:-1], 3, 3))
    out[..., 0, 1], out[..., 0, 2], out[..., 1, 2] = -v[..., 2], v[..., 1], -v[..., 0]
    out[..., 1, 0], out[..., 2, 0], out[..., 2, 1] = v[..., 2], -v[..., 1], v[..., 0]
    return out


def exp3(rotvec: np.ndarray) -> np.ndarray:
    """Rotation matrices (n, 3, 3) of rotation vectors (n, 3) [rad]."""
    return Rotation.from_rotvec(np.atleast_2d(np.asarray(rotvec, dtype=float))).as_matrix()


def log3(rot: np.ndarray) -> np.ndarray:
    """Rotation vectors (n, 3) [rad], ``|r| <= pi``, of rotation matrices (n, 3, 3)."""
    return Rotation.from_matrix(np.asarray(rot, dtype=float).reshape(-1, 3, 3)).as_rotvec()


def log3_jacobian(rotvec: np.ndarray) -> np.ndarray:
    """``d log3(exp([w]x) R) / dw`` at ``w = 0`` for ``R = exp([r]x)``: the inverse of the left
    Jacobian of SO(3), ``I - [r]x / 2 + c [r]x^2``, for rotation vectors (n, 3), shape (n, 3, 3).
    """
    r = np.atleast_2d(np.asarray(rotvec, dtype=float))
    theta = np.linalg.norm(r, axis=1)
    small = theta < 1e-4
    t = np.where(small, 1.0, theta)
    c = np.where(small, 1 / 12 + theta**2 / 720, (1 - t * np.sin(t) / (2 * (1 - np.cos(t)))) / t**2)
    k = skew(r)
    return np.eye(3) - 0.5 * k + c[:, None, None] * (k @ k)


def rpy_to_matrix(rpy: np.ndarray) -> np.ndarray:
    """``Rz(yaw) Ry(pitch) Rx(roll)`` of fixed-axis XYZ angles (n, 3) [rad], shape (n, 3, 3)."""
    return Rotation.from_euler("xyz", np.atleast_2d(np.asarray(rpy, dtype=float))).as_matrix()


def matrix_to_rpy(rot: np.ndarray, start: np.ndarray | None = None) -> np.ndarray:
    """Fixed-axis XYZ angles (n, 3) [rad] of rotations (n, 3, 3) along a path, continuous.

    Each rotation has two triples, ``(r, p, y)`` and ``(r + pi, pi - p, y + pi)``, each up to whole
    turns; every sample takes the one nearest the sample before (the first: nearest ``start``,
    else the one with ``|p| <= pi/2``, roll and yaw in ``(-pi, pi]``), so a path through pitch
    +-90 deg keeps going. Yaw comes first (in gimbal lock, ``cos p`` below :data:`GIMBAL_LOCK`,
    it keeps the value before), then roll and pitch exactly for that yaw, so the angles give the
    rotation to ~1e-15 rad (~1e-10 in lock) however near the lock.
    """
    rot = np.asarray(rot, dtype=float).reshape(-1, 3, 3)
    n = len(rot)
    locked = np.hypot(rot[:, 0, 0], rot[:, 1, 0]) < GIMBAL_LOCK
    yaw = np.arctan2(rot[:, 1, 0], rot[:, 0, 0])
    both = np.stack([_roll_pitch(rot, yaw), _roll_pitch(rot, yaw + np.pi)], axis=1)  # (n, 2, 3)
    out = np.empty((n, 3))
    prev = None if start is None else np.array(start, dtype=float).reshape(3)
    k = 0
    while k < n:
        if locked[k]:  # yaw held: the two triples for the yaw before, one sample at a time
            y = prev[2] if prev is not None else 0.0
            pair = _roll_pitch(rot[k : k + 1], np.array([[y], [y + np.pi]]))[:, 0]
            stop, out[k] = k + 1, _first_or_nearest(pair, prev)
        else:  # a run of samples out of the lock, together
            stop = k + int(np.argmax(locked[k:])) if locked[k:].any() else n
            out[k:stop] = _follow(both[k:stop], prev)
        prev, k = out[stop - 1], stop
    return out


def _first_or_nearest(pair: np.ndarray, prev: np.ndarray | None) -> np.ndarray:
    """Of two triples (2, 3), the one nearest ``prev`` moved by whole turns; without ``prev``
    the first with roll and yaw in (-pi, pi]."""
    if prev is None:
        return -wrap_angle(-pair[0])
    return np.array(_nearest(pair.tolist(), [float(v) for v in prev]))


def _follow(pairs: np.ndarray, prev: np.ndarray | None) -> np.ndarray:
    """Each sample's triple of its two (``pairs``, (m, 2, 3)), moved by whole turns, nearest
    the sample before's: :func:`_nearest` sample after sample, with the turns and distances
    between neighbours' triples computed at once and only the choice of triple (a bit a
    sample) made in order. Shape (m, 3)."""
    first = _first_or_nearest(pairs[0], prev)
    before, after = pairs[:-1, :, None, :], pairs[1:, None, :, :]  # triple b of k-1, c of k
    turns = np.round((before - after) / _TWO_PI)  # (m - 1, b, c, 3)
    distance = np.abs(after + _TWO_PI * turns - before).sum(axis=-1)
    to_second = (distance[:, :, 1] < distance[:, :, 0]).tolist()  # ties keep the first
    moved = pairs[0] + _TWO_PI * np.round((first - pairs[0]) / _TWO_PI)
    branch = [int(np.argmin(np.abs(moved - first).sum(axis=-1)))]
    for step in to_second:
        branch.append(int(step[branch[-1]]))
    b = np.array(branch)
    k = np.arange(1, len(pairs))
    whole = np.round((first - pairs[0, b[0]]) / _TWO_PI) + np.cumsum(turns[k - 1, b[:-1], b[1:]], 0)
    return np.vstack([first, pairs[k, b[1:]] + _TWO_PI * whole])


def _nearest(pair: list[list[float]], prev: list[float]) -> list[float]:
    """Of two angle triples [rad], each moved by whole turns, the one nearest ``prev``."""
    best, best_distance = pair[0], np.inf
    for triple in pair:
        moved = [a + _TWO_PI * round((b - a) / _TWO_PI) for a, b in zip(triple, prev, strict=True)]
        distance = sum(abs(a - b) for a, b in zip(moved, prev, strict=True))
        if distance < best_distance:
            best, best_distance = moved, distance
    return best


_TWO_PI = 2 * np.pi


def _roll_pitch(rot: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """(roll, pitch, yaw) for given yaws: ``Rz(yaw)^T R = Ry(pitch) Rx(roll)`` read from its
    well-conditioned entries. ``rot`` (n, 3, 3), ``yaw`` (n,) or (m, n); shape (..., n, 3)."""
    c, s = np.cos(yaw), np.sin(yaw)
    pitch = np.arctan2(-rot[:, 2, 0], c * rot[:, 0, 0] + s * rot[:, 1, 0])
    roll = np.arctan2(s * rot[:, 0, 2] - c * rot[:, 1, 2], c * rot[:, 1, 1] - s * rot[:, 0, 1])
    return np.stack(np.broadcast_arrays(roll, pitch, yaw), axis=-1)


def mean_rotation(rot: np.ndarray) -> np.ndarray:
    """The rotation (3, 3) nearest the mean of rotation matrices (n, 3, 3) (the chordal mean)."""
    u, _, vt = np.linalg.svd(np.asarray(rot, dtype=float).reshape(-1, 3, 3).sum(axis=0))
    fix = np.diag([1.0, 1.0, np.sign(np.linalg.det(u @ vt)) or 1.0])
    return u @ fix @ vt


def continue_rotvec(rotvec: np.ndarray) -> np.ndarray:
    """Rotation vectors (n, 3) along a path made continuous where the angle passes pi.

    ``r`` and ``r + 2 pi k r / |r|`` are the same rotation; every sample takes the one nearest the
    sample before, so the angle may exceed pi (the first sample keeps ``|r| <= pi``).
    """
    r = np.array(rotvec, dtype=float).reshape(-1, 3)
    theta = np.linalg.norm(r, axis=1)
    if len(r) < 2 or theta.max() < 0.75 * np.pi:  # no principal value near pi: no jump
        return r
    unit = r / np.where(theta > 0, theta, 1.0)[:, None]
    turns = np.arange(-2, 3)[:, None] * (2 * np.pi)
    for k in range(1, len(r)):
        if theta[k] == 0:
            continue
        candidates = r[k] + turns * unit[k]
        r[k] = candidates[np.argmin(np.linalg.norm(candidates - r[k - 1], axis=1))]
    return r
