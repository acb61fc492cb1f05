"""Forward kinematics of many configurations at once, from the Pinocchio model's own numbers.

Each joint's placement is its parent's, times the model's fixed joint placement, times the joint's
motion: a rotation about its axis (revolute and continuous joints: Rodrigues' formula) or a
translation along it (prismatic). The axes come from Pinocchio's motion subspace of each joint,
so aligned (RX, PZ, ...), unaligned and unbounded joints read alike. Frames (links, the URDF's
fixed joints, the tool) are fixed placements on their parent joint. Evaluated for all samples at
once with numpy; Pinocchio stays the model and the reference (tests/test_kinematics.py checks the
two agree to 1e-12).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class _JointStep:
    """One driven joint: parent joint id, fixed placement in the parent (R (3, 3), p (3,)),
    whether it rotates, and its unit axis in its own frame (3,)."""

    parent: int
    rotation: np.ndarray
    translation: np.ndarray
    revolute: bool
    axis: np.ndarray


class Chain:
    """The kinematic tree of a Pinocchio model, evaluated in batches.

    Args:
        model: a ``pinocchio.Model`` whose joints all have one degree of freedom (revolute,
            continuous or prismatic); joint ``i + 1`` is driven by value column ``i``.
    """

    def __init__(self, model) -> None:
        self.model = model
        self.steps: dict[int, _JointStep] = {}
        q0 = _neutral(model)
        for jid in range(1, model.njoints):
            jm = model.joints[jid]
            data = jm.createData()
            jm.calc(data, q0)
            s = np.asarray(data.S).reshape(6)
            revolute = bool(np.abs(s[3:]).max() > 0.5)
            axis = s[3:] if revolute else s[:3]
            place = model.jointPlacements[jid]
            self.steps[jid] = _JointStep(
                int(model.parents[jid]),
                np.array(place.rotation),
                np.array(place.translation),
                revolute,
                axis / np.linalg.norm(axis),
            )

    def frame(self, frame_id: int) -> tuple[int, np.ndarray]:
        """A frame's parent joint and its fixed placement on it (4, 4)."""
        f = self.model.frames[frame_id]
        return int(f.parentJoint), np.array(f.placement.homogeneous)

    def joint_poses(
        self, values: np.ndarray, joints: list[int], base: np.ndarray | None = None
    ) -> dict[int, tuple[np.ndarray, np.ndarray]]:
        """World rotations and positions of the given joints (and their ancestors).

        Args:
            values: joint values [rad or m], shape (n, n_joints), column ``i`` for joint ``i + 1``.
            joints: joint ids wanted (0 is the model's root).
            base: the model's root in the world (4, 4); default identity.

        Returns:
            joint id -> (rotations (n, 3, 3), positions (n, 3)).
        """
        values = np.atleast_2d(np.asarray(values, dtype=float))
        n = len(values)
        base = np.eye(4) if base is None else np.asarray(base, dtype=float)
        need: set[int] = set()
        for j in joints:
            while j > 0 and j not in need:
                need.add(j)
                j = self.steps[j].parent
        out = {0: (np.broadcast_to(base[:3, :3], (n, 3, 3)), np.broadcast_to(base[:3, 3], (n, 3)))}
        for jid in sorted(need):  # Pinocchio numbers a parent before its children
            step = self.steps[jid]
            r_par, p_par = out[step.parent]
            theta = values[:, jid - 1]
            position = p_par + r_par @ step.translation
            if step.revolute:
                local = _rotations(step.rotation, step.axis, theta)
                rotation = np.matmul(r_par, local)
            else:
                rotation = np.matmul(r_par, step.rotation)
                offset = np.outer(theta, step.rotation @ step.axis)
                position = position + np.einsum("nij,nj->ni", r_par, offset)
            out[jid] = (rotation, position)
        return out

    def frame_placements(
        self, values: np.ndarray, frame_ids: list[int], base: np.ndarray | None = None
    ) -> np.ndarray:
        """World placements of frames for many configurations.

        Args:
            values: joint values, shape (n, n_joints).
            frame_ids: Pinocchio frame ids.
            base: the model's root in the world (4, 4); default identity.

        Returns:
            shape (len(frame_ids), n, 4, 4).
        """
        values = np.atleast_2d(np.asarray(values, dtype=float))
        frames = [self.frame(f) for f in frame_ids]
        poses = self.joint_poses(values, [j for j, _ in frames], base)
        out = np.zeros((len(frames), len(values), 4, 4))
        out[:, :, 3, 3] = 1.0
        for k, (j, local) in enumerate(frames):
            r, p = poses[j]
            if np.array_equal(local, _IDENTITY):  # a link's frame is its joint's (exactly)
                out[k, :, :3, :3], out[k, :, :3, 3] = r, p
                continue
            out[k, :, :3, :3] = r @ local[:3, :3]
            out[k, :, :3, 3] = p + r @ local[:3, 3]
        return out


_IDENTITY = np.eye(4)


def _rotations(fixed: np.ndarray, axis: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """``fixed @ rot(axis, theta)`` for every angle (Rodrigues), shape (n, 3, 3)."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    fk, fk2 = fixed @ k, fixed @ k @ k
    s, c1 = np.sin(theta), 1.0 - np.cos(theta)
    return fixed + s[:, None, None] * fk + c1[:, None, None] * fk2


def _neutral(model) -> np.ndarray:
    import pinocchio as pin

    return pin.neutral(model)
