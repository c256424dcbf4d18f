# SPDX-License-Identifier: MIT
"""UR5 (CB3) forward kinematics in the ROS (URDF) link frames, batched over joint vectors.

The fixed transforms are ros-industrial/universal_robot's ur5 default_kinematics.yaml
(sensor-model.md §2.2); each joint rotates about its local z. The nominal DH table
(§2.1) is kept for the cross-check in the tests: upper_arm = DH frame 1,
forearm = DH frame 2, wrist_1/2/3 = DH frames 4/5/6 (after the ROS base's π about z).
Units: metres, radians.
"""

from __future__ import annotations

import numpy as np

__all__ = ["LINKS", "UR5_DH", "link_poses", "dh_frames", "rot_x", "rot_z", "rpy", "translate"]

#: Link names in chain order; ``link_poses`` returns one pose per name.
LINKS = ("base_link", "shoulder_link", "upper_arm_link", "forearm_link",
         "wrist_1_link", "wrist_2_link", "wrist_3_link")

#: Nominal UR5 CB3 DH parameters: rows (a m, d m, alpha rad) for joints 1..6.
UR5_DH = np.array([
    [0.0, 0.089159, np.pi / 2],
    [-0.42500, 0.0, 0.0],
    [-0.39225, 0.0, 0.0],
    [0.0, 0.10915, np.pi / 2],
    [0.0, 0.09465, -np.pi / 2],
    [0.0, 0.0823, 0.0],
])


def translate(x: float, y: float, z: float) -> np.ndarray:
    """A 4×4 homogeneous translation (m)."""
    t = np.eye(4)
    t[:3, 3] = (x, y, z)
    return t


def rot_x(a: float) -> np.ndarray:
    """4×4 rotation by ``a`` rad about x."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def rot_y(a: float) -> np.ndarray:
    """4×4 rotation by ``a`` rad about y."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s, 0], [0, 1, 0, 0], [-s, 0, c, 0], [0, 0, 0, 1.0]])


def rot_z(a) -> np.ndarray:
    """Rotation(s) about z: scalar → (4, 4); array (N,) → (N, 4, 4)."""
    a = np.asarray(a, dtype=float)
    c, s = np.cos(a), np.sin(a)
    out = np.zeros(a.shape + (4, 4))
    out[..., 0, 0] = c
    out[..., 0, 1] = -s
    out[..., 1, 0] = s
    out[..., 1, 1] = c
    out[..., 2, 2] = 1.0
    out[..., 3, 3] = 1.0
    return out


def rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """URDF fixed-axis roll-pitch-yaw: R = Rz(yaw) · Ry(pitch) · Rx(roll)."""
    return rot_z(yaw) @ rot_y(pitch) @ rot_x(roll)


#: Fixed transform before each joint (parent link → joint frame), ROS ur5 defaults.
_JOINT_ORIGINS = (
    translate(0, 0, 0.089159),                                   # shoulder_pan
    rpy(np.pi / 2, 0, 0),                                        # shoulder_lift
    translate(-0.425, 0, 0),                                     # elbow
    translate(-0.39225, 0, 0.10915),                             # wrist_1
    translate(0, -0.09465, 0) @ rpy(np.pi / 2, 0, 0),            # wrist_2
    translate(0, 0.0823, 0) @ rpy(np.pi / 2, np.pi, np.pi),      # wrist_3
)


def link_poses(q: np.ndarray) -> dict[str, np.ndarray]:
    """World poses of the UR5 links for a batch of joint vectors.

    Parameters
    ----------
    q:
        ``(6,)`` or ``(N, 6)`` joint angles, rad.

    Returns
    -------
    dict
        Link name → ``(N, 4, 4)`` pose of the link frame in the ROS base_link frame
        (``(4, 4)`` if ``q`` was ``(6,)``).
    """
    q = np.asarray(q, dtype=float)
    single = q.ndim == 1
    qb = np.atleast_2d(q)
    if qb.shape[-1] != 6:
        raise ValueError(f"expected joint vectors of 6 angles, got shape {q.shape}")
    n = qb.shape[0]
    t = np.broadcast_to(np.eye(4), (n, 4, 4)).copy()
    out = {"base_link": t.copy()}
    for k, origin in enumerate(_JOINT_ORIGINS):
        t = t @ origin @ rot_z(qb[:, k])
        out[LINKS[k + 1]] = t
    if single:
        return {name: pose[0] for name, pose in out.items()}
    return out


def dh_frames(q: np.ndarray) -> list[np.ndarray]:
    """Standard-DH frames 0..6 of the UR5 in UR's Base frame (for cross-checks).

    Parameters
    ----------
    q:
        ``(N, 6)`` joint angles, rad.

    Returns
    -------
    list of ``(N, 4, 4)``
        Frame i pose for i = 0..6 (frame 0 = identity).
    """
    qb = np.atleast_2d(np.asarray(q, dtype=float))
    n = qb.shape[0]
    t = np.broadcast_to(np.eye(4), (n, 4, 4)).copy()
    frames = [t.copy()]
    for k, (a, d, alpha) in enumerate(UR5_DH):
        step = rot_z(qb[:, k]) @ translate(0, 0, d) @ translate(a, 0, 0) @ rot_x(alpha)
        t = t @ step
        frames.append(t)
    return frames
