"""2.5D rasteriser for sphere-swept primitives with a z-buffer.

Primitives are projected with the pinhole camera and drawn only inside their 2D
bounding box with vectorised numpy. Per pixel the canvas keeps depth (metres along
z), the x and y of the unit surface normal (z is implied: the visible side faces the
camera), the position t in [0, 1] along the primitive's axis, and the primitive id.
"""

from __future__ import annotations

import cv2
import numpy as np

from training.synth.camera import PinholeCamera

DOME = 0.35
"""How far the palm face's normals lean outwards at its rim (fraction of a unit normal)."""


class Canvas:
    """Z-buffer and G-buffer of an image of height x width pixels.

    depth: (H, W) float32, inf where empty; nx, ny: (H, W) float32 surface normal;
    t: (H, W) float32 axis position; prim: (H, W) int16 primitive id, -1 where empty.
    bounds: [x0, y0, x1, y1] of everything drawn so far (empty when x1 <= x0).
    """

    def __init__(self, height: int, width: int) -> None:
        self.height, self.width = height, width
        self.depth = np.full((height, width), np.inf, np.float32)
        self.nx = np.zeros((height, width), np.float32)
        self.ny = np.zeros((height, width), np.float32)
        self.t = np.zeros((height, width), np.float32)
        self.prim = np.full((height, width), -1, np.int16)
        self.bounds = [width, height, 0, 0]

    def _window(self, x0: float, y0: float, x1: float, y1: float):
        ix0, iy0 = max(int(np.floor(x0)), 0), max(int(np.floor(y0)), 0)
        ix1, iy1 = min(int(np.ceil(x1)) + 1, self.width), min(int(np.ceil(y1)) + 1, self.height)
        if ix1 <= ix0 or iy1 <= iy0:
            return None
        b = self.bounds
        b[0], b[1], b[2], b[3] = min(b[0], ix0), min(b[1], iy0), max(b[2], ix1), max(b[3], iy1)
        return ix0, iy0, ix1, iy1

    def _write(self, win, mask, z, nx, ny, t, prim_id: int) -> None:
        x0, y0, x1, y1 = win
        depth = self.depth[y0:y1, x0:x1]
        upd = mask & (z < depth)
        np.copyto(depth, z, where=upd)
        np.copyto(self.nx[y0:y1, x0:x1], nx, where=upd)
        np.copyto(self.ny[y0:y1, x0:x1], ny, where=upd)
        np.copyto(self.t[y0:y1, x0:x1], t, where=upd)
        np.copyto(self.prim[y0:y1, x0:x1], np.int16(prim_id), where=upd)


def draw_capsule(canvas: Canvas, camera: PinholeCamera, a: np.ndarray, b: np.ndarray, ra: float, rb: float,
                 prim_id: int) -> None:
    """Draw a tapered capsule between 3D centres a, b (camera coords, metres) with radii ra, rb.

    Per pixel: closest point on the projected axis, interpolated radius and depth,
    depth = z_axis - sqrt(r^2 - d^2) (in metres), normal = (d_vec / r, -sqrt(1 - d^2/r^2)).
    """
    if a[2] <= 1e-3 or b[2] <= 1e-3:
        return
    f = camera.focal
    ax, ay = f * a[0] / a[2] + camera.cx, f * a[1] / a[2] + camera.cy
    bx, by = f * b[0] / b[2] + camera.cx, f * b[1] / b[2] + camera.cy
    rpa, rpb = max(f * ra / a[2], 0.05), max(f * rb / b[2], 0.05)
    win = canvas._window(min(ax - rpa, bx - rpb), min(ay - rpa, by - rpb),
                         max(ax + rpa, bx + rpb), max(ay + rpa, by + rpb))
    if win is None:
        return
    x0, y0, x1, y1 = win
    px = np.arange(x0, x1, dtype=np.float32)[None, :] - np.float32(ax)
    py = np.arange(y0, y1, dtype=np.float32)[:, None] - np.float32(ay)
    dx, dy = np.float32(bx - ax), np.float32(by - ay)
    l2 = float(dx * dx + dy * dy)
    if l2 < 1e-6:
        t = np.zeros((y1 - y0, x1 - x0), np.float32)
    else:
        t = px * np.float32(dx / l2) + py * np.float32(dy / l2)
        np.maximum(t, 0.0, out=t)
        np.minimum(t, 1.0, out=t)
    ex = t * (-dx)
    ex += px
    ey = t * (-dy)
    ey += py
    r = t * np.float32(rpb - rpa)
    r += np.float32(rpa)
    s2 = r * r
    s2 -= ex * ex
    s2 -= ey * ey
    mask = s2 > 0
    if not mask.any():
        return
    np.maximum(s2, 0.0, out=s2)
    s = np.sqrt(s2, out=s2)
    # Depth: the axis depth minus the sphere's height in metres (pixels * z / f, with
    # z taken at the axis point).
    z = t * np.float32(b[2] - a[2])
    z += np.float32(a[2])
    z *= 1.0 - s * np.float32(1.0 / f)
    np.divide(ex, r, out=ex)
    np.divide(ey, r, out=ey)
    canvas._write(win, mask, z, ex, ey, t, prim_id)


def draw_face(canvas: Canvas, camera: PinholeCamera, polygon: np.ndarray, normal: np.ndarray, offset: float,
              prim_id: int) -> None:
    """Draw the camera-facing flat face of a thick polygon (the palm slab).

    polygon: (K, 3) camera coords, metres; normal: (3,) unit normal of its plane;
    offset: the face lies offset metres from the plane on the camera's side. Depth is
    the exact ray-plane intersection; the normal is the plane's, leaning outwards towards
    the rim by DOME so the face shades like flesh. Together with capsules
    of radius ``offset`` along the polygon's edges this is the polygon swept by a sphere.
    """
    n = np.asarray(normal, dtype=np.float64)
    if n[2] > 0:
        n = -n
    face = polygon + n * offset
    if np.any(face[:, 2] <= 1e-3) or n[2] > -0.05:
        return
    pts = camera.project(face)
    win = canvas._window(pts[:, 0].min(), pts[:, 1].min(), pts[:, 0].max(), pts[:, 1].max())
    if win is None:
        return
    x0, y0, x1, y1 = win
    mask = np.zeros((y1 - y0, x1 - x0), np.uint8)
    cv2.fillPoly(mask, [np.round((pts - (x0, y0)) * 16).astype(np.int32)], 1, lineType=cv2.LINE_8, shift=4)
    inside = mask.astype(bool)
    if not inside.any():
        return
    u = (np.arange(x0, x1, dtype=np.float32)[None, :] - np.float32(camera.cx)) / np.float32(camera.focal)
    v = (np.arange(y0, y1, dtype=np.float32)[:, None] - np.float32(camera.cy)) / np.float32(camera.focal)
    den = u * np.float32(n[0]) + v * np.float32(n[1]) + np.float32(n[2])
    den = np.minimum(den, np.float32(-1e-3))
    z = (np.float32(n @ face.mean(axis=0)) / den).astype(np.float32)
    centre = pts.mean(axis=0)
    reach = np.float32(max(np.abs(pts - centre).max(), 1.0) / DOME)
    dx = (np.arange(x0, x1, dtype=np.float32)[None, :] - np.float32(centre[0])) / reach
    dy = (np.arange(y0, y1, dtype=np.float32)[:, None] - np.float32(centre[1])) / reach
    nx = np.float32(n[0]) + dx
    ny = np.float32(n[1]) + dy
    inv = 1.0 / np.sqrt(nx * nx + ny * ny + np.float32(n[2] * n[2]))
    canvas._write(win, inside, z, nx * inv, ny * inv, np.float32(0.0), prim_id)
