"""Bone lengths, joint positions and thicknesses of a human hand, with per-hand variation.

All values are metres in the hand's local frame (right hand): origin at the wrist
keypoint, +x towards the thumb side, +y from the wrist towards the middle-finger
knuckle, +z out of the palm (palmar side). A left hand is the mirror image (x -> -x),
applied after forward kinematics. Average adult values follow published hand
anthropometry (hand length wrist crease to middle tip about 0.19 m, breadth at the
knuckles about 0.085 m).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

FINGER_NAMES = ("index", "middle", "ring", "pinky")

MCP_POSITIONS = np.array(
    [[0.030, 0.083, 0.0], [0.010, 0.088, 0.0], [-0.009, 0.084, 0.0], [-0.026, 0.076, 0.0]]
)
"""Knuckle (MCP) centres of index, middle, ring, pinky, (4, 3)."""

PHALANX_LENGTHS = np.array(
    [[0.041, 0.024, 0.020], [0.045, 0.028, 0.021], [0.042, 0.027, 0.021], [0.033, 0.019, 0.019]]
)
"""Proximal, middle, distal phalanx lengths (joint to joint, distal to the tip keypoint), (4, 3)."""

FINGER_RADII = np.array(
    [
        [0.0095, 0.0086, 0.0078, 0.0070],
        [0.0097, 0.0088, 0.0080, 0.0072],
        [0.0090, 0.0082, 0.0075, 0.0068],
        [0.0080, 0.0073, 0.0066, 0.0060],
    ]
)
"""Finger half-thickness at MCP, PIP, DIP and tip, (4, 4)."""

THUMB_CMC = np.array([0.021, 0.024, 0.006])
THUMB_LENGTHS = np.array([0.042, 0.032, 0.028])
"""Thumb metacarpal (CMC to MCP), proximal (MCP to IP) and distal (IP to tip) lengths."""

THUMB_RADII = np.array([0.0135, 0.0118, 0.0106, 0.0093])
"""Thumb half-thickness at CMC, MCP, IP and tip."""

PALM_HALF_THICKNESS = 0.0145
FOREARM_RADIUS = 0.021
HAND_LENGTH = 0.19
"""Wrist to middle fingertip of the average hand, used to size hands in images."""


@dataclass(frozen=True)
class HandShape:
    """The geometry of one individual hand (right-hand local frame, metres).

    mcp: (4, 3) knuckle centres; phalanges: (4, 3) lengths; finger_radii: (4, 4);
    thumb_cmc: (3,); thumb_lengths: (3,); thumb_radii: (4,); palm_half_thickness,
    forearm_radius: floats; handedness: "left" or "right".
    """

    mcp: np.ndarray
    phalanges: np.ndarray
    finger_radii: np.ndarray
    thumb_cmc: np.ndarray
    thumb_lengths: np.ndarray
    thumb_radii: np.ndarray
    palm_half_thickness: float
    forearm_radius: float
    handedness: str

    @property
    def length(self) -> float:
        """Wrist to middle fingertip along the straight finger (metres)."""
        return float(np.linalg.norm(self.mcp[1]) + self.phalanges[1].sum())


def average_shape(handedness: str = "right") -> HandShape:
    """The average adult hand without variation."""
    return HandShape(
        MCP_POSITIONS.copy(),
        PHALANX_LENGTHS.copy(),
        FINGER_RADII.copy(),
        THUMB_CMC.copy(),
        THUMB_LENGTHS.copy(),
        THUMB_RADII.copy(),
        PALM_HALF_THICKNESS,
        FOREARM_RADIUS,
        handedness,
    )


def sample_shape(rng: np.random.Generator, handedness: str | None = None) -> HandShape:
    """A random individual hand: overall size, palm breadth, finger proportions, thickness.

    Size varies from a child-like 0.78 to a large adult 1.18 of the average hand.
    """
    if handedness is None:
        handedness = "left" if rng.random() < 0.5 else "right"
    size = float(np.clip(rng.normal(1.0, 0.08), 0.78, 1.18))
    breadth = float(np.clip(rng.normal(1.0, 0.05), 0.88, 1.12))
    thickness = float(np.clip(rng.normal(0.93, 0.06), 0.8, 1.1))
    finger_scale = np.clip(rng.normal(1.0, 0.035, size=(4, 1)), 0.92, 1.08)
    finger_scale *= float(np.clip(rng.normal(1.0, 0.04), 0.9, 1.1))
    mcp = MCP_POSITIONS * np.array([breadth, 1.0, 1.0]) * size
    phalanges = PHALANX_LENGTHS * finger_scale * size * np.clip(rng.normal(1.0, 0.02, size=(4, 3)), 0.95, 1.05)
    thumb_scale = float(np.clip(rng.normal(1.0, 0.04), 0.9, 1.1))
    return HandShape(
        mcp=mcp,
        phalanges=phalanges,
        finger_radii=FINGER_RADII * size * thickness,
        thumb_cmc=THUMB_CMC * np.array([breadth, 1.0, 1.0]) * size,
        thumb_lengths=THUMB_LENGTHS * size * thumb_scale,
        thumb_radii=THUMB_RADII * size * thickness,
        palm_half_thickness=PALM_HALF_THICKNESS * size * thickness,
        forearm_radius=FOREARM_RADIUS * size * thickness,
        handedness=handedness,
    )
