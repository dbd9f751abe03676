"""Labels of a rendered scene: per-keypoint visibility from the z-buffer, tight hand
boxes from the primitive buffer, and the HandAnnotation records."""

from __future__ import annotations

import numpy as np

from training.sample import HandAnnotation
from training.synth.camera import PinholeCamera
from training.synth.geometry import IS_HAND_KIND, HandGeometry
from training.synth.raster import Canvas
from training.synth.scene import Rendered

VISIBILITY_TOLERANCE = 0.004
"""Metres a surface may lie in front of a keypoint's own surface before it counts as occluding."""


OWN_SURFACE_REACH = 3.0
"""A keypoint's own surface (e.g. the palm seen at a grazing angle) may lie up to this
many probe radii (+1 cm) in front of it and still show the keypoint."""


def visibility(geometry: HandGeometry, keypoints: np.ndarray, canvas: Canvas, prim_offset: int) -> np.ndarray:
    """(21,) bool: keypoint inside the image and not hidden behind another surface.

    keypoints: (21, 2) pixels; prim_offset: id of this hand's first primitive. The
    surface seen at the keypoint's pixel hides it unless it belongs to the keypoint's own
    primitives (geometry.own) and lies within OWN_SURFACE_REACH radii (+1 cm) of it, or
    lies no nearer than the probe depth minus its radius (and a tolerance)."""
    height, width = canvas.height, canvas.width
    pixel_x = np.round(keypoints[:, 0]).astype(np.int64)
    pixel_y = np.round(keypoints[:, 1]).astype(np.int64)
    inside = ((pixel_x >= 0) & (pixel_y >= 0) & (pixel_x < width) & (pixel_y < height)
              & (geometry.joints[:, 2] > 0))
    visible = np.zeros(21, bool)
    inside_ids = np.flatnonzero(inside)
    surface_depth = canvas.depth[pixel_y[inside_ids], pixel_x[inside_ids]]
    limit = geometry.probes[inside_ids, 2] - geometry.probe_radii[inside_ids] * 1.25 - VISIBILITY_TOLERANCE
    local = canvas.prim[pixel_y[inside_ids], pixel_x[inside_ids]].astype(np.int64) - prim_offset
    mine = (local >= 0) & (local < geometry.own.shape[1])
    own = np.zeros(len(inside_ids), bool)
    own[mine] = geometry.own[inside_ids[mine], local[mine]]
    near = (surface_depth
            >= geometry.probes[inside_ids, 2] - OWN_SURFACE_REACH * geometry.probe_radii[inside_ids] - 0.01)
    visible[inside_ids] = (surface_depth >= limit) | (own & near)
    return visible


def hand_box(rendered: Rendered, hand_index: int) -> tuple[np.ndarray, int]:
    """Tight box (4,) of the hand's own visible pixels (palm and fingers), pixel edges,
    clipped to the image, and the number of those pixels (box is zeros when none)."""
    canvas = rendered.canvas
    x0, y0, x1, y1 = canvas.bounds
    if x1 <= x0:
        return np.zeros(4, np.float32), 0
    prim = canvas.prim[y0:y1, x0:x1]
    own = np.zeros(len(rendered.prim_hand) + 1, bool)
    own[:-1] = (rendered.prim_hand == hand_index) & IS_HAND_KIND[rendered.prim_kind]
    mask = own[prim]
    count = int(mask.sum())
    if count == 0:
        return np.zeros(4, np.float32), 0
    rows = np.flatnonzero(mask.any(axis=1))
    cols = np.flatnonzero(mask.any(axis=0))
    box = np.array([x0 + cols[0] - 0.5, y0 + rows[0] - 0.5, x0 + cols[-1] + 0.5, y0 + rows[-1] + 0.5], np.float32)
    return box, count


def annotate(rendered: Rendered, camera: PinholeCamera, hands: list[HandGeometry], handedness: list[str],
             min_pixels: int = 1) -> list[HandAnnotation]:
    """HandAnnotation for every hand with at least min_pixels own visible pixels.

    The box is the tight box of the hand's own visible pixels grown to hold its visible
    keypoints (the wrist may show only through the forearm in front of it)."""
    out = []
    offset = 0
    for hand_index, geometry in enumerate(hands):
        box, count = hand_box(rendered, hand_index)
        if count >= min_pixels:
            keypoints = camera.project(geometry.joints)
            visible = visibility(geometry, keypoints, rendered.canvas, offset)
            if visible.any():
                seen = keypoints[visible]
                box = np.concatenate([np.minimum(box[:2], seen.min(axis=0) - 0.5),
                                      np.maximum(box[2:], seen.max(axis=0) + 0.5)])
                box = np.clip(box, -0.5, [camera.width - 0.5, camera.height - 0.5] * 2)
            out.append(HandAnnotation(keypoints, visible, box, handedness[hand_index], geometry.joints))
        offset += geometry.own.shape[1]
    return out
