"""Volumetric hand model: tapered capsules per bone, a thick swept polygon for the palm
(a flat face plus capsules along its outline), fleshy thenar/hypothenar capsules,
knuckle bumps, optional forearm (oval section) and sleeve.

Every primitive carries a kind (finger, distal phalanx, palm, forearm, sleeve) and the
palmar direction of its bone, which the shader uses for palm-side colour and nails.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from training.synth.anatomy import HandShape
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

    cap_a, cap_b: (N, 3) capsule end centres; cap_ra, cap_rb: (N,) radii;
    cap_kind: (N,) int kind; cap_palmar: (N, 3) unit palmar direction of each capsule;
    palm: (K, 3) palm polygon; palm_half_thickness: float; palm_normal: (3,) unit;
    joints: (21, 3) keypoints; probes: (21, 3) visibility probe centres;
    probe_radii: (21,) surface distance above each probe.
    own: (21, N + 1) bool, the primitives (capsules, then the palm face) that form each
    keypoint's own surface: a keypoint seen through one of them close by is not occluded.
    """

    cap_a: np.ndarray
    cap_b: np.ndarray
    cap_ra: np.ndarray
    cap_rb: np.ndarray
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

        def move(p):
            return p @ rotation.T + translation

        return replace(
            self,
            cap_a=move(self.cap_a),
            cap_b=move(self.cap_b),
            cap_palmar=self.cap_palmar @ rotation.T,
            palm=move(self.palm),
            palm_normal=rotation @ self.palm_normal,
            joints=move(self.joints),
            probes=move(self.probes),
        )


def _joint_radii(shape: HandShape) -> np.ndarray:
    radii = np.zeros(21)
    radii[0] = shape.forearm_radius
    radii[1:5] = shape.thumb_radii
    for fi in range(4):
        radii[5 + 4 * fi : 9 + 4 * fi] = shape.finger_radii[fi]
    return radii


PALM_RIM = ((0, 1), (1, 2), (2, 3), (3, 6), (6, 7), (7, 0))
"""Edges of the palm outline (indices into palm_polygon) that carry rim capsules."""


def palm_polygon(skeleton: Skeleton, size: float) -> np.ndarray:
    """Palm outline (8, 3): wrist pinky side, wrist thumb side, thumb base, the four
    knuckles, the hypothenar edge. size: hand length / average hand length."""
    j = skeleton.joints
    m = -1.0 if skeleton.handedness == "left" else 1.0
    wp = j[0] + np.array([m * -0.018, 0.008, 0.0]) * size
    wt = j[0] + np.array([m * 0.016, 0.006, 0.0]) * size
    hypo = 0.5 * (wp + j[17]) + np.array([m * -0.004, 0.0, 0.0]) * size
    thumb_side = j[1] + np.array([m * 0.002, 0.004, 0.0]) * size
    return np.array([wp, wt, thumb_side, j[5], j[9], j[13], j[17], hypo])


def build_geometry(shape: HandShape, skeleton: Skeleton, forearm: bool = True, sleeve_start: float | None = None,
                   arm_length: float = FOREARM_LENGTH) -> HandGeometry:
    """Primitives of a posed hand in its local frame.

    forearm: add the forearm (two side-by-side tapered capsules: an oval section).
    arm_length: metres of arm drawn from the wrist (scaled with the hand); longer than
    FOREARM_LENGTH for whole frames, so the arm leaves the picture instead of ending.
    sleeve_start: metres from the wrist where a sleeve begins (None: bare arm).
    """
    j = skeleton.joints
    m = -1.0 if skeleton.handedness == "left" else 1.0
    s = shape.length / 0.19
    radii = _joint_radii(shape)
    a, b, ra, rb, kind, palmar = [], [], [], [], [], []

    def add(p, q, r0, r1, k, n):
        a.append(p), b.append(q), ra.append(r0), rb.append(r1), kind.append(k), palmar.append(n)

    chains = [(1, 2, 3, 4)] + [tuple(range(5 + 4 * f, 9 + 4 * f)) for f in range(4)]
    for ci, chain in enumerate(chains):
        for seg in range(3):
            p, q = chain[seg], chain[seg + 1]
            end = skeleton.tip_centres[ci] if seg == 2 else j[q]
            add(j[p], end, radii[p], radii[q], KIND_DISTAL if seg == 2 else KIND_FINGER, skeleton.palmar[q])

    n = skeleton.palm_normal
    h = shape.palm_half_thickness
    thenar_a = j[0] + np.array([m * 0.010, 0.014, 0.0]) * s + n * 0.35 * h
    thenar_b = j[1] + 0.55 * (j[2] - j[1]) + n * 0.25 * h
    add(thenar_a, thenar_b, 0.95 * h, 0.95 * shape.thumb_radii[1], KIND_PALM, n)
    wp = j[0] + np.array([m * -0.018, 0.008, 0.0]) * s
    hypo_b = j[17] + (wp - j[17]) * 0.35
    add(wp + n * 0.3 * h + np.array([m * 0.004, 0.006, 0.0]) * s, hypo_b + n * 0.3 * h, 0.9 * h, 0.8 * h, KIND_PALM, n)

    for k in (5, 9, 13, 17):
        knuckle = j[k] - n * 0.4 * h
        add(knuckle, knuckle, 0.66 * h, 0.66 * h, KIND_KNUCKLE, n)

    if forearm:
        fd = skeleton.forearm_dir
        side = np.cross(fd, n)
        side = side / max(np.linalg.norm(side), 1e-9) * 0.0065 * s
        r0 = shape.forearm_radius * 0.98
        r1 = r0 + shape.forearm_radius * 0.32 * min(arm_length / FOREARM_LENGTH, 1.6)

        def radius(d: float) -> float:
            return r0 + (r1 - r0) * min(d / arm_length, 1.0)

        # Bare skin only up to just inside the sleeve, which covers the rest.
        bare = arm_length if sleeve_start is None else min(arm_length, sleeve_start + 0.03)
        start, end = j[0] + fd * 0.006 * s, j[0] + fd * bare * s
        for sgn in (-1.0, 1.0):
            add(start + sgn * side, end + sgn * side, r0, radius(bare), KIND_FOREARM, n)
        if sleeve_start is not None:
            pad = 0.0065 * s
            add(j[0] + fd * sleeve_start * s, j[0] + fd * arm_length * s, radius(sleeve_start) * 1.3 + pad,
                r1 * 1.3 + pad, KIND_SLEEVE, n)

    palm = palm_polygon(skeleton, s)
    # Rim of the palm: one capsule per outline edge; the knuckle row (index to pinky MCP)
    # is nearly straight and gets a single capsule, its bumps come from the knuckles.
    for p, q in PALM_RIM:
        add(palm[p], palm[q], h, h, KIND_PALM, n)

    kinds = np.array(kind, dtype=np.int32)
    own = np.zeros((21, len(kinds) + 1), bool)
    for ci, chain in enumerate(chains):
        for seg in range(3):
            own[[chain[seg], chain[seg + 1]], 3 * ci + seg] = True
    palm_parts = np.append((kinds == KIND_PALM) | (kinds == KIND_KNUCKLE), True)
    own[[0, 1, 2, 5, 9, 13, 17]] |= palm_parts

    probes = j.copy()
    probes[[4, 8, 12, 16, 20]] = skeleton.tip_centres
    probe_radii = radii.copy()
    probe_radii[[5, 9, 13, 17]] = np.maximum(probe_radii[[5, 9, 13, 17]], h)
    return HandGeometry(
        cap_a=np.array(a), cap_b=np.array(b), cap_ra=np.array(ra), cap_rb=np.array(rb),
        cap_kind=kinds, cap_palmar=np.array(palmar),
        palm=palm, palm_half_thickness=h, palm_normal=n.copy(),
        joints=j.copy(), probes=probes, probe_radii=probe_radii, own=own,
    )
