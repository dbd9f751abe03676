"""Volumetric hand model: tapered capsules per bone, a thick swept polygon for the palm
(a flat face plus capsules along its outline), fleshy thenar/hypothenar capsules,
knuckle bumps, optional forearm (oval section) and sleeve.

Every primitive carries a kind (finger, distal phalanx, palm, forearm, sleeve) and the
palmar direction of its bone, which the shader uses for palm-side colour and nails.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from training.synth.anatomy import HAND_LENGTH, HandShape
from training.synth.kinematics import Skeleton

KIND_FINGER, KIND_DISTAL, KIND_PALM, KIND_FOREARM, KIND_SLEEVE, KIND_KNUCKLE = 0, 1, 2, 3, 4, 5
HAND_KINDS = (KIND_FINGER, KIND_DISTAL, KIND_PALM, KIND_KNUCKLE)
"""Kinds whose pixels count as the hand itself (its box excludes forearm and sleeve)."""
IS_HAND_KIND = np.isin(np.arange(6), HAND_KINDS)
"""Lookup by kind: True for HAND_KINDS."""

FOREARM_LENGTH = 0.26


@dataclass
class HandGeometry:
    """Primitives of one hand in some 3D frame (local or camera), metres.

    cap_start, cap_end: (N, 3) centres of each capsule's two ends;
    cap_start_radius, cap_end_radius: (N,) radii at those ends;
    cap_kind: (N,) int kind; cap_palmar: (N, 3) unit palmar direction of each capsule;
    palm: (K, 3) palm polygon; palm_half_thickness: float; palm_normal: (3,) unit;
    joints: (21, 3) keypoints; probes: (21, 3) visibility probe centres;
    probe_radii: (21,) surface distance above each probe.
    own: (21, N + 1) bool, the primitives (capsules, then the palm face) that form each
    keypoint's own surface: a keypoint seen through one of them close by is not occluded.
    """

    cap_start: np.ndarray
    cap_end: np.ndarray
    cap_start_radius: np.ndarray
    cap_end_radius: np.ndarray
    cap_kind: np.ndarray
    cap_palmar: np.ndarray
    palm: np.ndarray
    palm_half_thickness: float
    palm_normal: np.ndarray
    joints: np.ndarray
    probes: np.ndarray
    probe_radii: np.ndarray
    own: np.ndarray

    def transformed(self, rotation: np.ndarray, translation: np.ndarray) -> "HandGeometry":
        """The same hand after x -> rotation @ x + translation (rotation (3, 3), translation (3,))."""

        def move(points):
            return points @ rotation.T + translation

        return replace(
            self,
            cap_start=move(self.cap_start),
            cap_end=move(self.cap_end),
            cap_palmar=self.cap_palmar @ rotation.T,
            palm=move(self.palm),
            palm_normal=rotation @ self.palm_normal,
            joints=move(self.joints),
            probes=move(self.probes),
        )


def _joint_radii(shape: HandShape) -> np.ndarray:
    """Bone radius at each of the 21 keypoints (21,), metres (the wrist gets the forearm's)."""
    radii = np.zeros(21)
    radii[0] = shape.forearm_radius
    radii[1:5] = shape.thumb_radii
    for finger in range(4):
        radii[5 + 4 * finger : 9 + 4 * finger] = shape.finger_radii[finger]
    return radii


PALM_RIM = ((0, 1), (1, 2), (2, 3), (3, 6), (6, 7), (7, 0))
"""Edges of the palm outline (indices into palm_polygon) that carry rim capsules."""

FINGER_CHAINS = [(1, 2, 3, 4)] + [tuple(range(5 + 4 * finger, 9 + 4 * finger)) for finger in range(4)]
"""Keypoint indices of each finger from its base to its tip, thumb first."""

MCP_JOINTS = (5, 9, 13, 17)
"""Knuckle (metacarpophalangeal) keypoints of the four fingers."""


def _mirror(skeleton: Skeleton) -> float:
    """Sign of the local x axis for the hand's side: -1.0 for a left hand, 1.0 for a right one."""
    return -1.0 if skeleton.handedness == "left" else 1.0


def palm_polygon(skeleton: Skeleton, size: float) -> np.ndarray:
    """Palm outline (8, 3): wrist pinky side, wrist thumb side, thumb base, the four
    knuckles, the hypothenar edge. size: hand length / average hand length."""
    joints = skeleton.joints
    mirror = _mirror(skeleton)
    wrist_pinky = joints[0] + np.array([mirror * -0.018, 0.008, 0.0]) * size
    wrist_thumb = joints[0] + np.array([mirror * 0.016, 0.006, 0.0]) * size
    hypothenar_edge = 0.5 * (wrist_pinky + joints[17]) + np.array([mirror * -0.004, 0.0, 0.0]) * size
    thumb_base = joints[1] + np.array([mirror * 0.002, 0.004, 0.0]) * size
    return np.array([wrist_pinky, wrist_thumb, thumb_base, joints[5], joints[9], joints[13], joints[17],
                     hypothenar_edge])


def build_geometry(shape: HandShape, skeleton: Skeleton, forearm: bool = True, sleeve_start: float | None = None,
                   arm_length: float = FOREARM_LENGTH) -> HandGeometry:
    """Primitives of a posed hand in its local frame.

    forearm: add the forearm (two side-by-side tapered capsules: an oval section).
    arm_length: metres of arm drawn from the wrist (scaled with the hand); longer than
    FOREARM_LENGTH for whole frames, so the arm leaves the picture instead of ending.
    sleeve_start: metres from the wrist where a sleeve begins (None: bare arm).
    """
    joints = skeleton.joints
    mirror = _mirror(skeleton)
    size = shape.length / HAND_LENGTH
    radii = _joint_radii(shape)
    starts, ends, start_radii, end_radii, kinds, palmar_dirs = [], [], [], [], [], []

    def add_capsule(start, end, start_radius, end_radius, kind, palmar_dir):
        """Append one capsule: end centres (3,), their radii, its kind and palmar direction (3,)."""
        starts.append(start)
        ends.append(end)
        start_radii.append(start_radius)
        end_radii.append(end_radius)
        kinds.append(kind)
        palmar_dirs.append(palmar_dir)

    for chain_index, chain in enumerate(FINGER_CHAINS):
        for segment in range(3):
            base, distal = chain[segment], chain[segment + 1]
            is_tip = segment == 2
            end = skeleton.tip_centres[chain_index] if is_tip else joints[distal]
            add_capsule(joints[base], end, radii[base], radii[distal], KIND_DISTAL if is_tip else KIND_FINGER,
                        skeleton.palmar[distal])

    normal = skeleton.palm_normal
    half_thickness = shape.palm_half_thickness
    palm = palm_polygon(skeleton, size)
    thenar_start = joints[0] + np.array([mirror * 0.010, 0.014, 0.0]) * size + normal * 0.35 * half_thickness
    thenar_end = joints[1] + 0.55 * (joints[2] - joints[1]) + normal * 0.25 * half_thickness
    add_capsule(thenar_start, thenar_end, 0.95 * half_thickness, 0.95 * shape.thumb_radii[1], KIND_PALM, normal)
    wrist_pinky = palm[0]
    hypothenar_end = joints[17] + (wrist_pinky - joints[17]) * 0.35
    add_capsule(wrist_pinky + normal * 0.3 * half_thickness + np.array([mirror * 0.004, 0.006, 0.0]) * size,
                hypothenar_end + normal * 0.3 * half_thickness, 0.9 * half_thickness, 0.8 * half_thickness,
                KIND_PALM, normal)

    for mcp in MCP_JOINTS:
        knuckle = joints[mcp] - normal * 0.4 * half_thickness
        add_capsule(knuckle, knuckle, 0.66 * half_thickness, 0.66 * half_thickness, KIND_KNUCKLE, normal)

    if forearm:
        arm_dir = skeleton.forearm_dir
        side = np.cross(arm_dir, normal)
        side = side / max(np.linalg.norm(side), 1e-9) * 0.0065 * size
        wrist_radius = shape.forearm_radius * 0.98
        far_radius = wrist_radius + shape.forearm_radius * 0.32 * min(arm_length / FOREARM_LENGTH, 1.6)

        def arm_radius(distance: float) -> float:
            """Forearm radius (metres) at distance metres from the wrist: widens linearly to far_radius."""
            return wrist_radius + (far_radius - wrist_radius) * min(distance / arm_length, 1.0)

        # Bare skin only up to just inside the sleeve, which covers the rest.
        bare = arm_length if sleeve_start is None else min(arm_length, sleeve_start + 0.03)
        start, end = joints[0] + arm_dir * 0.006 * size, joints[0] + arm_dir * bare * size
        for sign in (-1.0, 1.0):
            add_capsule(start + sign * side, end + sign * side, wrist_radius, arm_radius(bare), KIND_FOREARM, normal)
        if sleeve_start is not None:
            sleeve_pad = 0.0065 * size
            add_capsule(joints[0] + arm_dir * sleeve_start * size, joints[0] + arm_dir * arm_length * size,
                        arm_radius(sleeve_start) * 1.3 + sleeve_pad, far_radius * 1.3 + sleeve_pad, KIND_SLEEVE,
                        normal)

    # Rim of the palm: one capsule per outline edge; the knuckle row (index to pinky MCP)
    # is nearly straight and gets a single capsule, its bumps come from the knuckles.
    for first, second in PALM_RIM:
        add_capsule(palm[first], palm[second], half_thickness, half_thickness, KIND_PALM, normal)

    cap_kind = np.array(kinds, dtype=np.int32)
    own = np.zeros((21, len(cap_kind) + 1), bool)
    for chain_index, chain in enumerate(FINGER_CHAINS):
        for segment in range(3):
            own[[chain[segment], chain[segment + 1]], 3 * chain_index + segment] = True
    palm_parts = np.append((cap_kind == KIND_PALM) | (cap_kind == KIND_KNUCKLE), True)
    own[[0, 1, 2, *MCP_JOINTS]] |= palm_parts

    probes = joints.copy()
    probes[[4, 8, 12, 16, 20]] = skeleton.tip_centres
    probe_radii = radii.copy()
    probe_radii[list(MCP_JOINTS)] = np.maximum(probe_radii[list(MCP_JOINTS)], half_thickness)
    return HandGeometry(
        cap_start=np.array(starts), cap_end=np.array(ends),
        cap_start_radius=np.array(start_radii), cap_end_radius=np.array(end_radii),
        cap_kind=cap_kind, cap_palmar=np.array(palmar_dirs),
        palm=palm, palm_half_thickness=half_thickness, palm_normal=normal.copy(),
        joints=joints.copy(), probes=probes, probe_radii=probe_radii, own=own,
    )
