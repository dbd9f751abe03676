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


def rotation_about_x(angle: float) -> np.ndarray:
    """Rotation about x by angle radians, (3, 3)."""
    cosine, sine = np.cos(angle), np.sin(angle)
    return np.array([[1, 0, 0], [0, cosine, -sine], [0, sine, cosine]])


def rotation_about_y(angle: float) -> np.ndarray:
    """Rotation about y by angle radians, (3, 3)."""
    cosine, sine = np.cos(angle), np.sin(angle)
    return np.array([[cosine, 0, sine], [0, 1, 0], [-sine, 0, cosine]])


def rotation_about_z(angle: float) -> np.ndarray:
    """Rotation about z by angle radians, (3, 3)."""
    cosine, sine = np.cos(angle), np.sin(angle)
    return np.array([[cosine, -sine, 0], [sine, cosine, 0], [0, 0, 1]])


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
    angles = np.deg2rad(np.asarray(pose_deg, dtype=np.float64))
    joints = np.zeros((21, 3))
    palmar = np.zeros((21, 3))
    tips = np.zeros((5, 3))
    palmar[0] = (0.0, 0.0, 1.0)

    # Bone frames: column 1 runs along the bone, column 2 out of its palmar side.
    cup = angles[DOF["cup"]]
    for finger_index, finger in enumerate(FINGER_NAMES):
        cup_rotation = rotation_about_y(cup * CUP_WEIGHT[finger_index])
        base = cup_rotation @ shape.mcp[finger_index]
        metacarpal = cup_rotation @ rotation_about_z(np.deg2rad(REST_SPLAY_DEG[finger_index]))
        proximal = (metacarpal @ rotation_about_z(ABDUCTION_SIGN[finger_index] * angles[DOF[f"{finger}_mcp_abd"]])
                    @ rotation_about_x(angles[DOF[f"{finger}_mcp_flex"]]))
        middle = proximal @ rotation_about_x(angles[DOF[f"{finger}_pip_flex"]])
        distal = middle @ rotation_about_x(angles[DOF[f"{finger}_dip_flex"]])
        mcp = 5 + 4 * finger_index
        lengths = shape.phalanges[finger_index]
        joints[mcp] = base
        joints[mcp + 1] = base + proximal[:, 1] * lengths[0]
        joints[mcp + 2] = joints[mcp + 1] + middle[:, 1] * lengths[1]
        joints[mcp + 3] = joints[mcp + 2] + distal[:, 1] * lengths[2]
        palmar[mcp : mcp + 4] = (metacarpal[:, 2], proximal[:, 2], middle[:, 2], distal[:, 2])
        tips[finger_index + 1] = joints[mcp + 3] - distal[:, 1] * shape.finger_radii[finger_index, 3] * TIP_INSET

    spread = np.deg2rad(THUMB_REST_DEG) + angles[DOF["thumb_cmc_spread"]]
    abduction = angles[DOF["thumb_cmc_abd"]]
    roll = np.deg2rad(THUMB_ROLL_DEG) + THUMB_ROLL_PER_ABD * abduction
    thumb_metacarpal = rotation_about_z(-spread) @ rotation_about_x(abduction) @ rotation_about_y(-roll)
    thumb_proximal = thumb_metacarpal @ rotation_about_x(angles[DOF["thumb_mcp_flex"]])
    thumb_distal = thumb_proximal @ rotation_about_x(angles[DOF["thumb_ip_flex"]])
    joints[1] = shape.thumb_cmc
    joints[2] = joints[1] + thumb_metacarpal[:, 1] * shape.thumb_lengths[0]
    joints[3] = joints[2] + thumb_proximal[:, 1] * shape.thumb_lengths[1]
    joints[4] = joints[3] + thumb_distal[:, 1] * shape.thumb_lengths[2]
    palmar[1:5] = (thumb_metacarpal[:, 2], thumb_metacarpal[:, 2], thumb_proximal[:, 2], thumb_distal[:, 2])
    tips[0] = joints[4] - thumb_distal[:, 1] * shape.thumb_radii[3] * TIP_INSET

    wrist = rotation_about_x(angles[DOF["wrist_flex"]]) @ rotation_about_z(angles[DOF["wrist_dev"]])
    forearm_dir = wrist.T @ np.array([0.0, -1.0, 0.0])
    normal = np.array([0.0, 0.0, 1.0])
    if shape.handedness == "left":
        mirror = np.array([-1.0, 1.0, 1.0])
        joints, palmar, tips, forearm_dir = joints * mirror, palmar * mirror, tips * mirror, forearm_dir * mirror
    return Skeleton(joints, palmar, tips, forearm_dir, normal, shape.handedness)
