"""Hand pose as a vector of joint angles (degrees), with anatomical joint limits.

A pose is a float64 array of shape (NUM_DOF,). Finger DOFs per finger (index, middle,
ring, pinky): MCP flexion, MCP abduction (positive spreads the finger away from the
middle finger), PIP flexion, DIP flexion. Thumb: CMC spread (radial abduction in the
palm plane), CMC palmar abduction (out of the palm plane; drives opposition), MCP
flexion, IP flexion. Palm: cup (ring and pinky metacarpals fold towards the palm).
Wrist: flexion (positive towards the palm) and radial/ulnar deviation.
Flexion is positive towards the palm everywhere; negative is hyperextension.
"""

from __future__ import annotations

import numpy as np

from training.synth.anatomy import FINGER_NAMES

_FINGER_DOFS = ("mcp_flex", "mcp_abd", "pip_flex", "dip_flex")
DOF_NAMES = tuple(f"{finger}_{dof}" for finger in FINGER_NAMES for dof in _FINGER_DOFS) + (
    "thumb_cmc_spread",
    "thumb_cmc_abd",
    "thumb_mcp_flex",
    "thumb_ip_flex",
    "cup",
    "wrist_flex",
    "wrist_dev",
)
NUM_DOF = len(DOF_NAMES)
DOF = {name: i for i, name in enumerate(DOF_NAMES)}

_FINGER_LIMITS = {
    "mcp_flex": (-25.0, 95.0),
    "mcp_abd": (-12.0, 22.0),
    "pip_flex": (-5.0, 110.0),
    "dip_flex": (-10.0, 85.0),
}
_OTHER_LIMITS = {
    "thumb_cmc_spread": (-30.0, 45.0),
    "thumb_cmc_abd": (-5.0, 70.0),
    "thumb_mcp_flex": (-15.0, 65.0),
    "thumb_ip_flex": (-25.0, 85.0),
    "cup": (0.0, 25.0),
    "wrist_flex": (-65.0, 70.0),
    "wrist_dev": (-20.0, 30.0),
}


def _limits() -> np.ndarray:
    rows = []
    for name in DOF_NAMES:
        if name in _OTHER_LIMITS:
            rows.append(_OTHER_LIMITS[name])
        else:
            rows.append(_FINGER_LIMITS[name.split("_", 1)[1]])
    return np.array(rows, dtype=np.float64)


JOINT_LIMITS = _limits()
"""(NUM_DOF, 2) lower and upper limit of every DOF, degrees."""


def clip_pose(pose: np.ndarray) -> np.ndarray:
    """The pose (NUM_DOF,) with every angle clipped into JOINT_LIMITS."""
    return np.clip(pose, JOINT_LIMITS[:, 0], JOINT_LIMITS[:, 1])


def make_pose(fingers: dict | None = None, **values: float) -> np.ndarray:
    """Build a pose from per-finger tuples and named DOF values.

    fingers: {"index": (mcp_flex, pip_flex, dip_flex[, abd]), ...}; values: DOF_NAMES
    entries in degrees. Unset DOFs are 0 (flat hand). Returns (NUM_DOF,) float64.
    """
    pose = np.zeros(NUM_DOF)
    for finger, angles in (fingers or {}).items():
        pose[DOF[f"{finger}_mcp_flex"]] = angles[0]
        pose[DOF[f"{finger}_pip_flex"]] = angles[1]
        pose[DOF[f"{finger}_dip_flex"]] = angles[2]
        if len(angles) > 3:
            pose[DOF[f"{finger}_mcp_abd"]] = angles[3]
    for name, value in values.items():
        pose[DOF[name]] = value
    return clip_pose(pose)
