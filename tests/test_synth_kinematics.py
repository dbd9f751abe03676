"""Kinematic hand of the data engine: bone lengths, joint limits, handedness, named poses."""

import numpy as np

from training.synth.anatomy import average_shape, sample_shape
from training.synth.kinematics import forward_kinematics
from training.synth.pose import DOF, JOINT_LIMITS, NUM_DOF
from training.synth.pose_library import NAMED_POSES, random_natural_pose, sample_pose


def test_sampled_poses_stay_within_joint_limits():
    rng = np.random.default_rng(0)
    poses = np.array([sample_pose(rng)[1] for _ in range(500)] + [random_natural_pose(rng) for _ in range(200)])
    assert poses.shape == (700, NUM_DOF)
    assert np.all(poses >= JOINT_LIMITS[:, 0] - 1e-9) and np.all(poses <= JOINT_LIMITS[:, 1] + 1e-9)
    # The sampler explores the range: every DOF moves by a good part of its span.
    span = JOINT_LIMITS[:, 1] - JOINT_LIMITS[:, 0]
    assert np.all(poses.max(axis=0) - poses.min(axis=0) > 0.3 * span)
    for name, pose in NAMED_POSES.items():
        assert np.all(pose >= JOINT_LIMITS[:, 0]) and np.all(pose <= JOINT_LIMITS[:, 1]), name


def test_forward_kinematics_keeps_bone_lengths():
    rng = np.random.default_rng(1)
    for _ in range(20):
        shape = sample_shape(rng)
        joints = forward_kinematics(shape, sample_pose(rng)[1]).joints
        assert joints.shape == (21, 3)
        for f in range(4):
            k = 5 + 4 * f
            mirror = [-1 if shape.handedness == "left" else 1, 1, 1]
            np.testing.assert_allclose(joints[k], shape.mcp[f] * mirror, atol=0.02)
            bones = np.linalg.norm(np.diff(joints[k : k + 4], axis=0), axis=1)
            np.testing.assert_allclose(bones, shape.phalanges[f], rtol=1e-9)
        np.testing.assert_allclose(np.linalg.norm(np.diff(joints[1:5], axis=0), axis=1), shape.thumb_lengths, rtol=1e-9)


def test_left_hand_is_the_mirror_of_the_right():
    pose = NAMED_POSES["ok"]
    right = forward_kinematics(average_shape("right"), pose).joints
    left = forward_kinematics(average_shape("left"), pose).joints
    np.testing.assert_allclose(left, right * [-1, 1, 1])
    assert right[4, 0] > 0 and left[4, 0] < 0  # thumb on the +x side of a right hand


def test_flexion_curls_fingers_towards_the_palm():
    fist = forward_kinematics(average_shape("right"), NAMED_POSES["fist"]).joints
    flat = forward_kinematics(average_shape("right"), NAMED_POSES["flat"]).joints
    for tip, mcp in ((8, 5), (12, 9), (16, 13), (20, 17)):
        assert fist[tip, 2] > 0.01  # palmar side is +z
        assert np.linalg.norm(fist[tip] - fist[mcp]) < 0.6 * np.linalg.norm(flat[tip] - flat[mcp])
    assert np.all(np.abs(flat[:, 2]) < 0.03)


def test_pinch_and_ok_bring_thumb_and_index_tips_together():
    for name in ("pinch", "ok"):
        joints = forward_kinematics(average_shape("right"), NAMED_POSES[name]).joints
        assert np.linalg.norm(joints[4] - joints[8]) < 0.03, name
    open_hand = forward_kinematics(average_shape("right"), NAMED_POSES["open"]).joints
    assert np.linalg.norm(open_hand[4] - open_hand[8]) > 0.06


def test_shapes_vary_in_size_and_proportion():
    rng = np.random.default_rng(2)
    lengths = [sample_shape(rng).length for _ in range(200)]
    assert 0.13 < min(lengths) and max(lengths) < 0.24 and np.std(lengths) > 0.008
    assert DOF["cup"] == NUM_DOF - 3
