"""2.5D rasteriser for sphere-swept primitives with a z-buffer.

Primitives are projected with the pinhole camera and drawn only inside their 2D
bounding box with vectorised numpy. Per pixel the canvas keeps depth (metres along
z), the x and y of the unit surface normal (z is implied: the visible side faces the
camera), the position in [0, 1] along the primitive's axis, and the primitive id.
"""

from __future__ import annotations

import cv2
import numpy as np

from training.synth.camera import PinholeCamera

DOME = 0.35
"""How far the palm face's normals lean outwards at its rim (fraction of a unit normal)."""


class Canvas:
    """Z-buffer and G-buffer of an image of height x width pixels.

    depth: (H, W) float32, inf where empty; normal_x, normal_y: (H, W) float32 surface
    normal; axis_position: (H, W) float32 position in [0, 1] along the primitive's axis;
    prim: (H, W) int16 primitive id, -1 where empty.
    bounds: [x0, y0, x1, y1] of everything drawn so far (empty when x1 <= x0).
    """

    def __init__(self, height: int, width: int) -> None:
        self.height, self.width = height, width
        self.depth = np.full((height, width), np.inf, np.float32)
        self.normal_x = np.zeros((height, width), np.float32)
        self.normal_y = np.zeros((height, width), np.float32)
        self.axis_position = np.zeros((height, width), np.float32)
        self.prim = np.full((height, width), -1, np.int16)
        self.bounds = [width, height, 0, 0]

    def _window(self, x0: float, y0: float, x1: float, y1: float):
        """Pixel window (x0, y0, x1, y1) ints covering the box x0..x1, y0..y1 clipped to the
        canvas (None if empty); grows bounds to include it."""
        left, top = max(int(np.floor(x0)), 0), max(int(np.floor(y0)), 0)
        right, bottom = min(int(np.ceil(x1)) + 1, self.width), min(int(np.ceil(y1)) + 1, self.height)
        if right <= left or bottom <= top:
            return None
        bounds = self.bounds
        bounds[0], bounds[1] = min(bounds[0], left), min(bounds[1], top)
        bounds[2], bounds[3] = max(bounds[2], right), max(bounds[3], bottom)
        return left, top, right, bottom

    def _write(self, window, mask, depth, normal_x, normal_y, axis_position, prim_id: int) -> None:
        """Store a primitive's pixels inside window where mask holds and they are nearer
        than what is there; the arrays are window-sized (or broadcast to it)."""
        x0, y0, x1, y1 = window
        stored_depth = self.depth[y0:y1, x0:x1]
        nearer = mask & (depth < stored_depth)
        np.copyto(stored_depth, depth, where=nearer)
        np.copyto(self.normal_x[y0:y1, x0:x1], normal_x, where=nearer)
        np.copyto(self.normal_y[y0:y1, x0:x1], normal_y, where=nearer)
        np.copyto(self.axis_position[y0:y1, x0:x1], axis_position, where=nearer)
        np.copyto(self.prim[y0:y1, x0:x1], np.int16(prim_id), where=nearer)


def draw_capsule(canvas: Canvas, camera: PinholeCamera, start: np.ndarray, end: np.ndarray, start_radius: float,
                 end_radius: float, prim_id: int) -> None:
    """Draw a tapered capsule between 3D centres start, end (camera coords, metres) with
    radii start_radius, end_radius.

    Per pixel: closest point on the projected axis, interpolated radius r and depth,
    depth = z_axis - sqrt(r^2 - d^2) (in metres, d: pixel distance from the axis),
    normal = (d_vec / r, -sqrt(1 - d^2/r^2)).
    """
    if start[2] <= 1e-3 or end[2] <= 1e-3:
        return
    focal = camera.focal
    start_x, start_y = focal * start[0] / start[2] + camera.cx, focal * start[1] / start[2] + camera.cy
    end_x, end_y = focal * end[0] / end[2] + camera.cx, focal * end[1] / end[2] + camera.cy
    start_radius_px, end_radius_px = max(focal * start_radius / start[2], 0.05), max(focal * end_radius / end[2], 0.05)
    window = canvas._window(min(start_x - start_radius_px, end_x - end_radius_px),
                            min(start_y - start_radius_px, end_y - end_radius_px),
                            max(start_x + start_radius_px, end_x + end_radius_px),
                            max(start_y + start_radius_px, end_y + end_radius_px))
    if window is None:
        return
    x0, y0, x1, y1 = window
    from_start_x = np.arange(x0, x1, dtype=np.float32)[None, :] - np.float32(start_x)
    from_start_y = np.arange(y0, y1, dtype=np.float32)[:, None] - np.float32(start_y)
    axis_x, axis_y = np.float32(end_x - start_x), np.float32(end_y - start_y)
    axis_length_sq = float(axis_x * axis_x + axis_y * axis_y)
    if axis_length_sq < 1e-6:
        along = np.zeros((y1 - y0, x1 - x0), np.float32)
    else:
        along = from_start_x * np.float32(axis_x / axis_length_sq) + from_start_y * np.float32(axis_y / axis_length_sq)
        np.maximum(along, 0.0, out=along)
        np.minimum(along, 1.0, out=along)
    off_axis_x = along * (-axis_x)
    off_axis_x += from_start_x
    off_axis_y = along * (-axis_y)
    off_axis_y += from_start_y
    radius_px = along * np.float32(end_radius_px - start_radius_px)
    radius_px += np.float32(start_radius_px)
    height_sq = radius_px * radius_px
    height_sq -= off_axis_x * off_axis_x
    height_sq -= off_axis_y * off_axis_y
    mask = height_sq > 0
    if not mask.any():
        return
    np.maximum(height_sq, 0.0, out=height_sq)
    height_px = np.sqrt(height_sq, out=height_sq)
    # Depth: the axis depth minus the sphere's height in metres (pixels * z / f, with
    # z taken at the axis point).
    depth = along * np.float32(end[2] - start[2])
    depth += np.float32(start[2])
    depth *= 1.0 - height_px * np.float32(1.0 / focal)
    np.divide(off_axis_x, radius_px, out=off_axis_x)
    np.divide(off_axis_y, radius_px, out=off_axis_y)
    canvas._write(window, mask, depth, off_axis_x, off_axis_y, along, prim_id)


def draw_face(canvas: Canvas, camera: PinholeCamera, polygon: np.ndarray, normal: np.ndarray, offset: float,
              prim_id: int) -> None:
    """Draw the camera-facing flat face of a thick polygon (the palm slab).

    polygon: (K, 3) camera coords, metres; normal: (3,) unit normal of its plane;
    offset: the face lies offset metres from the plane on the camera's side. Depth is
    the exact ray-plane intersection; the normal is the plane's, leaning outwards towards
    the rim by DOME so the face shades like flesh. Together with capsules
    of radius ``offset`` along the polygon's edges this is the polygon swept by a sphere.
    """
    facing = np.asarray(normal, dtype=np.float64)
    if facing[2] > 0:
        facing = -facing
    face = polygon + facing * offset
    if np.any(face[:, 2] <= 1e-3) or facing[2] > -0.05:
        return
    corners = camera.project(face)
    window = canvas._window(corners[:, 0].min(), corners[:, 1].min(), corners[:, 0].max(), corners[:, 1].max())
    if window is None:
        return
    x0, y0, x1, y1 = window
    mask = np.zeros((y1 - y0, x1 - x0), np.uint8)
    cv2.fillPoly(mask, [np.round((corners - (x0, y0)) * 16).astype(np.int32)], 1, lineType=cv2.LINE_8, shift=4)
    inside = mask.astype(bool)
    if not inside.any():
        return
    ray_x = (np.arange(x0, x1, dtype=np.float32)[None, :] - np.float32(camera.cx)) / np.float32(camera.focal)
    ray_y = (np.arange(y0, y1, dtype=np.float32)[:, None] - np.float32(camera.cy)) / np.float32(camera.focal)
    ray_dot_normal = ray_x * np.float32(facing[0]) + ray_y * np.float32(facing[1]) + np.float32(facing[2])
    ray_dot_normal = np.minimum(ray_dot_normal, np.float32(-1e-3))
    depth = (np.float32(facing @ face.mean(axis=0)) / ray_dot_normal).astype(np.float32)
    centre = corners.mean(axis=0)
    reach = np.float32(max(np.abs(corners - centre).max(), 1.0) / DOME)
    lean_x = (np.arange(x0, x1, dtype=np.float32)[None, :] - np.float32(centre[0])) / reach
    lean_y = (np.arange(y0, y1, dtype=np.float32)[:, None] - np.float32(centre[1])) / reach
    normal_x = np.float32(facing[0]) + lean_x
    normal_y = np.float32(facing[1]) + lean_y
    inv_length = 1.0 / np.sqrt(normal_x * normal_x + normal_y * normal_y + np.float32(facing[2] * facing[2]))
    canvas._write(window, inside, depth, normal_x * inv_length, normal_y * inv_length, np.float32(0.0), prim_id)
