# SPDX-License-Identifier: MIT
"""UR5 kinematics: ROS link frames agree with the nominal DH frames (sensor-model.md §2.2)."""

import numpy as np

from tofprox.sim.kinematics import dh_frames, link_poses


def test_ros_link_origins_match_dh_frames_over_random_q():
    rng = np.random.default_rng(0)
    q = rng.uniform(-2 * np.pi, 2 * np.pi, (1000, 6))
    links = link_poses(q)
    dh = dh_frames(q)
    for name, frame in [("upper_arm_link", 1), ("forearm_link", 2), ("wrist_1_link", 4),
                        ("wrist_2_link", 5), ("wrist_3_link", 6)]:
        np.testing.assert_allclose(links[name][:, :3, 3], dh[frame][:, :3, 3], atol=1e-9, err_msg=name)
    np.testing.assert_allclose(links["wrist_3_link"][:, :3, :3], dh[6][:, :3, :3], atol=1e-9)


def test_zero_pose_reach_is_the_arm_length():
    tip = link_poses(np.zeros(6))["wrist_3_link"][:3, 3]
    # Stretched arm: x = a2 + a3, y = -(d4 + d6), z = d1 - d5 (UR convention at q = 0).
    np.testing.assert_allclose(tip, [-0.81725, -0.19145, -0.005491], atol=1e-6)


def test_single_and_batched_inputs_agree():
    q = np.array([0.1, -1.0, 1.2, -0.5, 0.3, 2.0])
    single = link_poses(q)["wrist_2_link"]
    batched = link_poses(q[None])["wrist_2_link"][0]
    np.testing.assert_allclose(single, batched)
