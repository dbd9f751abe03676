"""Named hand poses (open, fist, pinch, pointing, counting 0-9, thumbs-up, claw, OK, ...)
and the pose sampler that mixes them with random natural poses."""

from __future__ import annotations

import numpy as np

from training.synth.anatomy import FINGER_NAMES, average_shape
from training.synth.kinematics import forward_kinematics
from training.synth.pose import DOF, JOINT_LIMITS, NUM_DOF, clip_pose, make_pose

THUMB_DOFS = [DOF["thumb_cmc_spread"], DOF["thumb_cmc_abd"], DOF["thumb_mcp_flex"], DOF["thumb_ip_flex"]]


def touch_thumb(pose: np.ndarray, finger_tip: int, iterations: int = 40) -> np.ndarray:
    """Pose (NUM_DOF,) with the thumb bent so its pad meets the pad of the fingertip
    keypoint finger_tip (8, 12, 16 or 20) on the average right hand; damped least
    squares on the four thumb angles, kept within the joint limits."""
    shape = average_shape("right")
    pose = clip_pose(pose.astype(np.float64))

    def residual(trial_pose: np.ndarray) -> np.ndarray:
        """Thumb pad minus the target on the finger pad (3,), metres."""
        skeleton = forward_kinematics(shape, trial_pose)
        target = skeleton.tip_centres[(finger_tip - 4) // 4] + skeleton.palmar[finger_tip] * 0.014
        return skeleton.tip_centres[0] - target

    for _ in range(iterations):
        error = residual(pose)
        jacobian = np.zeros((3, 4))
        for column, dof in enumerate(THUMB_DOFS):
            step = pose.copy()
            step[dof] += 0.5
            jacobian[:, column] = (residual(step) - error) / 0.5
        delta = np.linalg.solve(jacobian.T @ jacobian + 1e-6 * np.eye(4), -jacobian.T @ error)
        pose[THUMB_DOFS] += np.clip(delta, -10.0, 10.0)
        pose = clip_pose(pose)
    return pose

OPEN = (5.0, 5.0, 3.0)
CURLED = (85.0, 100.0, 55.0)
HALF = (45.0, 55.0, 35.0)
STRAIGHT = (0.0, 0.0, 0.0)

THUMB_OUT = {"thumb_cmc_spread": 25.0, "thumb_cmc_abd": 20.0, "thumb_mcp_flex": 5.0, "thumb_ip_flex": 8.0}
THUMB_ACROSS = {"thumb_cmc_spread": -20.0, "thumb_cmc_abd": 45.0, "thumb_mcp_flex": 35.0, "thumb_ip_flex": 40.0}
THUMB_TUCKED = {"thumb_cmc_spread": -25.0, "thumb_cmc_abd": 55.0, "thumb_mcp_flex": 45.0, "thumb_ip_flex": 55.0}
THUMB_UP = {"thumb_cmc_spread": -18.0, "thumb_cmc_abd": 15.0, "thumb_mcp_flex": -5.0, "thumb_ip_flex": -10.0}


def _fingers(index, middle, ring, pinky) -> dict:
    return dict(zip(FINGER_NAMES, (index, middle, ring, pinky)))


def _spread(t: tuple, abd: float) -> tuple:
    return (*t[:3], abd)


def _thumb(spread: float, abd: float, mcp: float, ip: float) -> dict:
    return {"thumb_cmc_spread": spread, "thumb_cmc_abd": abd, "thumb_mcp_flex": mcp, "thumb_ip_flex": ip}


THUMB_WIDE = _thumb(40, 15, 0, 0)

NAMED_POSES: dict[str, np.ndarray] = {
    "open": make_pose(_fingers(_spread(OPEN, 12), OPEN, _spread(OPEN, 8), _spread(OPEN, 14)), **THUMB_OUT),
    "flat": make_pose(_fingers(STRAIGHT, STRAIGHT, STRAIGHT, STRAIGHT), **_thumb(0, 10, 0, 0)),
    "fist": make_pose(_fingers(CURLED, CURLED, CURLED, CURLED), cup=15, **THUMB_ACROSS),
    "pinch": make_pose(_fingers((40, 50, 25), (15, 20, 10), (15, 20, 10, 5), (15, 20, 10, 8)),
                       **_thumb(-5, 50, 20, 20)),
    "point": make_pose(_fingers(STRAIGHT, CURLED, CURLED, CURLED), cup=12, **THUMB_ACROSS),
    "thumbs_up": make_pose(_fingers(CURLED, CURLED, CURLED, CURLED), cup=12, **THUMB_UP),
    "claw": make_pose(_fingers((5, 80, 60, 12), (5, 80, 60), (5, 80, 60, 10), (5, 80, 60, 15)),
                      **_thumb(10, 45, 20, 45)),
    "ok": make_pose(_fingers((45, 55, 35), (10, 10, 5, -4), (10, 12, 6, 8), (12, 15, 8, 16)), **_thumb(-5, 50, 20, 15)),
    "count_0": make_pose(_fingers(HALF, HALF, HALF, HALF), **_thumb(-5, 50, 20, 25)),
    "count_1": make_pose(_fingers(STRAIGHT, CURLED, CURLED, CURLED), cup=12, **THUMB_TUCKED),
    "count_2": make_pose(_fingers(_spread(STRAIGHT, 10), _spread(STRAIGHT, -6), CURLED, CURLED), cup=12,
                         **THUMB_TUCKED),
    "count_3": make_pose(_fingers(_spread(STRAIGHT, 8), STRAIGHT, _spread(STRAIGHT, 8), CURLED), cup=10,
                         **THUMB_TUCKED),
    "count_4": make_pose(_fingers(_spread(OPEN, 10), OPEN, _spread(OPEN, 8), _spread(OPEN, 12)), **THUMB_TUCKED),
    "count_5": make_pose(_fingers(_spread(OPEN, 15), OPEN, _spread(OPEN, 10), _spread(OPEN, 18)), **THUMB_WIDE),
    "count_6": make_pose(_fingers(CURLED, CURLED, CURLED, _spread(STRAIGHT, 20)), cup=5, **THUMB_WIDE),
    "count_7": make_pose(_fingers(STRAIGHT, STRAIGHT, CURLED, CURLED), cup=10, **_thumb(35, 15, 0, 0)),
    "count_8": make_pose(_fingers(STRAIGHT, CURLED, CURLED, CURLED), cup=10, **_thumb(40, 10, 0, 0)),
    "count_9": make_pose(_fingers((20, 90, 60), CURLED, CURLED, CURLED), cup=10, **THUMB_ACROSS),
    "crossed": make_pose(_fingers((10, 10, 5, -12), (15, 10, 5, 12), CURLED, CURLED), cup=10, **THUMB_TUCKED),
    "half_fist": make_pose(_fingers(HALF, (60, 80, 45), (70, 90, 50), (80, 95, 55)), cup=10, **_thumb(0, 35, 25, 30)),
    "rock": make_pose(_fingers(STRAIGHT, CURLED, CURLED, _spread(STRAIGHT, 15)), cup=5, **THUMB_ACROSS),
    "grasp": make_pose(_fingers((50, 40, 20), (50, 40, 20), (50, 40, 20), (50, 40, 20)), cup=10,
                       **_thumb(0, 55, 10, 10)),
    "relaxed": make_pose(_fingers((15, 25, 15, 5), (20, 30, 18), (25, 35, 20, 5), (30, 40, 22, 10)), cup=5,
                         **_thumb(10, 25, 10, 15)),
}
NAMED_POSES["pinch"] = touch_thumb(NAMED_POSES["pinch"], 8)
NAMED_POSES["ok"] = touch_thumb(NAMED_POSES["ok"], 8)
NAMED_POSES["count_0"] = touch_thumb(NAMED_POSES["count_0"], 12)
NAMED_POSES["pinch_middle"] = touch_thumb(
    make_pose(_fingers((15, 20, 10), (40, 50, 25), (20, 25, 12), (20, 25, 12, 8)), thumb_cmc_abd=50), 12)
"""Canonical poses, degrees, before per-sample noise. Self-occlusion comes from fist,
half_fist, crossed and count_* poses seen from the side or the back."""


def random_natural_pose(rng: np.random.Generator) -> np.ndarray:
    """A random pose within the joint limits with the natural PIP/DIP coupling.

    Each finger gets a curl in [0, 1]; neighbouring fingers have correlated curls.
    Returns (NUM_DOF,) degrees.
    """
    pose = np.zeros(NUM_DOF)
    base = rng.random()
    for i, finger in enumerate(FINGER_NAMES):
        curl = float(np.clip(base + rng.normal(0.0, 0.3), 0.0, 1.0))
        pose[DOF[f"{finger}_mcp_flex"]] = curl * 85.0 + rng.normal(0, 10)
        pose[DOF[f"{finger}_pip_flex"]] = curl * 100.0 + rng.normal(0, 10)
        pose[DOF[f"{finger}_dip_flex"]] = pose[DOF[f"{finger}_pip_flex"]] * 0.6 + rng.normal(0, 8)
        pose[DOF[f"{finger}_mcp_abd"]] = rng.uniform(-5, 18) * (1.0 - curl)
    thumb_limits = JOINT_LIMITS[DOF["thumb_cmc_spread"] :]
    pose[DOF["thumb_cmc_spread"] :] = rng.uniform(thumb_limits[:, 0], thumb_limits[:, 1])
    pose[DOF["wrist_flex"]] *= 0.6
    return clip_pose(pose)


def sample_pose(rng: np.random.Generator, named_fraction: float = 0.65,
                noise_deg: float = 7.0) -> tuple[str, np.ndarray]:
    """A pose for one hand: a named pose (possibly blended with another) plus noise, or a
    random natural pose. Returns (name, (NUM_DOF,) degrees within JOINT_LIMITS)."""
    names = list(NAMED_POSES)
    if rng.random() < named_fraction:
        name = names[rng.integers(len(names))]
        pose = NAMED_POSES[name].copy()
        if rng.random() < 0.3:
            other = NAMED_POSES[names[rng.integers(len(names))]]
            blend = rng.uniform(0.0, 0.4)
            pose = (1 - blend) * pose + blend * other
        pose = pose + rng.normal(0.0, noise_deg, size=NUM_DOF)
    else:
        name = "random"
        pose = random_natural_pose(rng)
    pose[DOF["wrist_flex"]] = rng.normal(0.0, 20.0)
    pose[DOF["wrist_dev"]] = rng.normal(0.0, 8.0)
    return name, clip_pose(pose)
