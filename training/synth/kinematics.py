"""Forward kinematics: hand shape + joint angles -> 21 joint positions and bone frames.

Works in the right-hand local frame of training/synth/anatomy.py; a left hand is
mirrored (x -> -x) at the end, so both hands share the same pose vector.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from training.synth.anatomy import FINGER_NAMES, HandShape
from training.synth.pose import DOF

REST_SPLAY_DEG = (-4.0, 0.0, 4.0, 9.0)
"""Rest direction of index..pinky about the palm normal (negative leans to the thumb)."""
ABDUCTION_SIGN = (-1.0, -1.0, 1.0, 1.0)
CUP_WEIGHT = (0.0, 0.0, 0.5, 1.0)
THUMB_REST_DEG = 38.0
THUMB_ROLL_DEG = 60.0
THUMB_ROLL_PER_ABD = 0.5
TIP_INSET = 0.7
"""The last capsule ends TIP_INSET * tip radius before the tip keypoint, so the rounded
end of the finger lies just beyond the keypoint."""


def rot_x(a: float) -> np.ndarray:
    """Rotation about x by a radians, (3, 3)."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def rot_y(a: float) -> np.ndarray:
    """Rotation about y by a radians, (3, 3)."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rot_z(a: float) -> np.ndarray:
    """Rotation about z by a radians, (3, 3)."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


@dataclass
class Skeleton:
    """Posed hand in its local frame (metres).

    joints: (21, 3) keypoints in the project order. palmar: (21, 3) unit vector
    pointing out of the palmar side of the bone that ends at each joint (the palm
    normal for the wrist). tip_centres: (5, 3) centre of the rounded end of each finger
    (thumb first). forearm_dir: (3,) unit vector from the wrist towards the elbow.
    palm_normal: (3,) unit palmar normal. handedness: "left" / "right".
    """

    joints: np.ndarray
    palmar: np.ndarray
    tip_centres: np.ndarray
    forearm_dir: np.ndarray
    palm_normal: np.ndarray
    handedness: str


def forward_kinematics(shape: HandShape, pose_deg: np.ndarray) -> Skeleton:
    """Posed skeleton of a hand shape for a pose vector (NUM_DOF,) in degrees."""
    a = np.deg2rad(np.asarray(pose_deg, dtype=np.float64))
    joints = np.zeros((21, 3))
    palmar = np.zeros((21, 3))
    tips = np.zeros((5, 3))
    palmar[0] = (0.0, 0.0, 1.0)

    cup = a[DOF["cup"]]
    for fi, finger in enumerate(FINGER_NAMES):
        r_cup = rot_y(cup * CUP_WEIGHT[fi])
        base = r_cup @ shape.mcp[fi]
        r0 = r_cup @ rot_z(np.deg2rad(REST_SPLAY_DEG[fi]))
        r1 = r0 @ rot_z(ABDUCTION_SIGN[fi] * a[DOF[f"{finger}_mcp_abd"]]) @ rot_x(a[DOF[f"{finger}_mcp_flex"]])
        r2 = r1 @ rot_x(a[DOF[f"{finger}_pip_flex"]])
        r3 = r2 @ rot_x(a[DOF[f"{finger}_dip_flex"]])
        k = 5 + 4 * fi
        lengths = shape.phalanges[fi]
        joints[k] = base
        joints[k + 1] = base + r1[:, 1] * lengths[0]
        joints[k + 2] = joints[k + 1] + r2[:, 1] * lengths[1]
        joints[k + 3] = joints[k + 2] + r3[:, 1] * lengths[2]
        palmar[k : k + 4] = (r0[:, 2], r1[:, 2], r2[:, 2], r3[:, 2])
        tips[fi + 1] = joints[k + 3] - r3[:, 1] * shape.finger_radii[fi, 3] * TIP_INSET

    spread = np.deg2rad(THUMB_REST_DEG) + a[DOF["thumb_cmc_spread"]]
    abd = a[DOF["thumb_cmc_abd"]]
    roll = np.deg2rad(THUMB_ROLL_DEG) + THUMB_ROLL_PER_ABD * abd
    t1 = rot_z(-spread) @ rot_x(abd) @ rot_y(-roll)
    t2 = t1 @ rot_x(a[DOF["thumb_mcp_flex"]])
    t3 = t2 @ rot_x(a[DOF["thumb_ip_flex"]])
    joints[1] = shape.thumb_cmc
    joints[2] = joints[1] + t1[:, 1] * shape.thumb_lengths[0]
    joints[3] = joints[2] + t2[:, 1] * shape.thumb_lengths[1]
    joints[4] = joints[3] + t3[:, 1] * shape.thumb_lengths[2]
    palmar[1:5] = (t1[:, 2], t1[:, 2], t2[:, 2], t3[:, 2])
    tips[0] = joints[4] - t3[:, 1] * shape.thumb_radii[3] * TIP_INSET

    wrist = rot_x(a[DOF["wrist_flex"]]) @ rot_z(a[DOF["wrist_dev"]])
    forearm_dir = wrist.T @ np.array([0.0, -1.0, 0.0])
    normal = np.array([0.0, 0.0, 1.0])
    if shape.handedness == "left":
        mirror = np.array([-1.0, 1.0, 1.0])
        joints, palmar, tips, forearm_dir = joints * mirror, palmar * mirror, tips * mirror, forearm_dir * mirror
    return Skeleton(joints, palmar, tips, forearm_dir, normal, shape.handedness)
