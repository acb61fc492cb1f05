"""Forward kinematics of many configurations at once, from the Pinocchio model's own numbers.

Each joint's placement is its parent's, times the model's fixed joint placement, times the joint's
motion: a rotation about its axis (revolute and continuous joints: Rodrigues' formula) or a
translation along it (prismatic). The axes come from Pinocchio's motion subspace of each joint,
so aligned (RX, PZ, ...), unaligned and unbounded joints read alike. Frames (links, the URDF's
fixed joints, the tool) are fixed placements on their parent joint. Evaluated for all samples at
once with numpy; Pinocchio stays the model and the reference (tests/test_kinematics.py checks the
two agree to 1e-12).

A frame's world-aligned Jacobian (Pinocchio's ``LOCAL_WORLD_ALIGNED``) follows from the same poses:
a revolute joint's column is ``[a x (p_frame - p_joint); a]`` with ``a`` its axis in the world, a
prismatic joint's ``[a; 0]``; a joint that is not an ancestor of the frame does not move it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .rotations import skew


@dataclass(frozen=True)
class _JointStep:
    """One driven joint: its parent joint id, whether it rotates, and the fixed terms of its pose
    in the parent's frame, columns of ``terms`` (3, 11): the placement's rotation R, then R K and
    R K^2 (K the cross-product matrix of the unit axis; Rodrigues: the joint's rotation is
    R + sin(q) R K + (1 - cos(q)) R K^2), the placement's translation, and the axis R a. One
    product of the parent's rotation with ``terms`` gives all of them in the world."""

    parent: int
    revolute: bool
    terms: np.ndarray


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
            axis = axis / np.linalg.norm(axis)
            place = model.jointPlacements[jid]
            rotation = np.array(place.rotation)
            k = skew(axis) if revolute else np.zeros((3, 3))
            terms = np.column_stack(
                [rotation, rotation @ k, rotation @ k @ k, place.translation, rotation @ axis]
            )
            self.steps[jid] = _JointStep(int(model.parents[jid]), revolute, terms)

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
        poses = self._poses(values, joints, base)
        return {j: (_samples_first(r, n), _samples_first(p, n)) for j, (r, p, _) in poses.items()}

    def _poses(
        self, values: np.ndarray, joints: list[int], base: np.ndarray | None
    ) -> dict[int, tuple[np.ndarray, np.ndarray, np.ndarray | None]]:
        """joint id -> world rotations (3, 3, n), positions (3, n) and axes (3, n) of the given
        joints and their ancestors (the root's axis None), samples last so that every product
        is one matrix product and every sum runs along the samples; a pose that is the same for
        every sample (the root, a joint on it) has a last dimension of 1."""
        base = np.eye(4) if base is None else np.asarray(base, dtype=float)
        need: set[int] = set()
        for j in joints:
            while j > 0 and j not in need:
                need.add(j)
                j = self.steps[j].parent
        out = {0: (base[:3, :3, None], base[:3, 3, None], None)}
        for jid in sorted(need):  # Pinocchio numbers a parent before its children
            step = self.steps[jid]
            r_par, p_par, _ = out[step.parent]
            world = step.terms.T @ r_par  # (3, 11, n): [i, l, :] = sum_k R[i, k] terms[k, l]
            theta = values[:, jid - 1]
            axis = world[:, 10]
            position = p_par + world[:, 9]
            if step.revolute:
                s, c1 = np.sin(theta), 1.0 - np.cos(theta)
                rotation = world[:, 0:3] + s * world[:, 3:6] + c1 * world[:, 6:9]
            else:
                rotation = world[:, 0:3]
                position = position + theta * axis
            out[jid] = (rotation, position, axis)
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
        poses = self._poses(values, [j for j, _ in frames], base)
        out = np.zeros((len(frames), len(values), 4, 4))
        out[:, :, 3, 3] = 1.0
        for k, (j, local) in enumerate(frames):
            r, p, _ = poses[j]
            if not np.array_equal(local, _IDENTITY):  # a link's frame is its joint's (exactly)
                r, p = _placed(r, p, local)
            out[k, :, :3, :3] = r.transpose(2, 0, 1)
            out[k, :, :3, 3] = p.T
        return out

    def frame_jacobian(
        self,
        values: np.ndarray,
        frame_id: int,
        joints: list[int],
        base: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """A frame's world pose and world-aligned Jacobian for many configurations.

        Args:
            values: joint values [rad or m], shape (n, n_joints), column ``i`` for joint ``i + 1``.
            frame_id: Pinocchio frame id (the tool).
            joints: joint ids whose columns to return, in this order.
            base: the model's root in the world (4, 4); default identity.

        Returns:
            positions (n, 3) [m], rotations (n, 3, 3), and the Jacobian (n, 6, len(joints)):
            the frame origin's linear velocity [m/s] then the angular velocity [rad/s], both in
            world axes, per unit rate of each joint [rad/s or m/s] (Pinocchio's
            ``computeFrameJacobian(..., LOCAL_WORLD_ALIGNED)`` restricted to ``joints``, with the
            base's rotation applied).
        """
        values = np.atleast_2d(np.asarray(values, dtype=float))
        n = len(values)
        parent, local = self.frame(frame_id)
        poses = self._poses(values, [parent], base)
        rotation, position = _placed(*poses[parent][:2], local)
        position = np.broadcast_to(position, (3, n))
        jac = np.zeros((6, len(joints), n))
        for c, jid in enumerate(joints):
            if jid == 0 or jid not in poses:  # not between the root and the frame
                continue
            _, p_joint, axis = poses[jid]
            if self.steps[jid].revolute:
                lever = position - p_joint
                jac[0, c] = axis[1] * lever[2] - axis[2] * lever[1]
                jac[1, c] = axis[2] * lever[0] - axis[0] * lever[2]
                jac[2, c] = axis[0] * lever[1] - axis[1] * lever[0]
                jac[3:, c] = axis
            else:
                jac[:3, c] = axis
        return (
            _samples_first(position, n),
            _samples_first(rotation, n),
            np.ascontiguousarray(jac.transpose(2, 0, 1)),
        )


_IDENTITY = np.eye(4)


def _placed(rotation: np.ndarray, position: np.ndarray, local: np.ndarray):
    """A frame's world rotations (3, 3, n) and positions (3, n) from its joint's and its fixed
    placement on the joint (4, 4)."""
    moved = local[:3, :].T @ rotation  # (3, 4, n): the rotation's columns, then the offset
    return moved[:, :3], position + moved[:, 3]


def _samples_first(a: np.ndarray, n: int) -> np.ndarray:
    """An array with samples last (..., n or 1) as a new array with samples first (n, ...)."""
    return np.ascontiguousarray(np.moveaxis(np.broadcast_to(a, (*a.shape[:-1], n)), -1, 0))


def _neutral(model) -> np.ndarray:
    import pinocchio as pin

    return pin.neutral(model)
