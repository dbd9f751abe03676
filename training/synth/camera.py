"""Perspective pinhole camera, random rotations, and the crop camera that renders a
runtime-framed crop directly (crop affine of runtime/crop_framing.py composed with the
projection)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from runtime.crop_framing import CropRegion, frame_to_crop_matrix


@dataclass(frozen=True)
class PinholeCamera:
    """Camera at the origin looking along +z, x right, y down (OpenCV convention).

    focal: pixels; cx, cy: principal point in pixels (pixel-centre convention of
    runtime/crop_framing.py); width, height: image size in pixels.
    """

    focal: float
    cx: float
    cy: float
    width: int
    height: int

    def project(self, points: np.ndarray) -> np.ndarray:
        """Camera points (N, 3) metres -> pixels (N, 2) float64. Points need z > 0."""
        p = np.asarray(points, dtype=np.float64)
        z = np.maximum(p[:, 2], 1e-6)
        return np.stack([self.focal * p[:, 0] / z + self.cx, self.focal * p[:, 1] / z + self.cy], axis=1)


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    """Rotation matrix (3, 3) uniformly distributed over SO(3) (random unit quaternion)."""
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation (3, 3) by angle radians about a 3-vector axis (Rodrigues)."""
    axis = np.asarray(axis, dtype=np.float64)
    norm = np.linalg.norm(axis)
    if norm < 1e-12:
        return np.eye(3)
    k = axis / norm
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * kx + (1 - np.cos(angle)) * kx @ kx


def crop_camera(frame_camera: PinholeCamera, region: CropRegion, crop_size: int) -> tuple[PinholeCamera, np.ndarray]:
    """Camera that renders the crop of ``region`` straight at crop resolution.

    The crop affine M = frame_to_crop_matrix(region, crop_size) is a similarity
    k * R(angle) + offset, so crop pixels are a pinhole projection of the scene rotated
    about the optical axis by R with focal k * f. Returns (crop camera, (3, 3) rotation
    to apply to frame-camera points first).
    """
    m = frame_to_crop_matrix(region, crop_size)
    k = float(np.hypot(m[0, 0], m[1, 0]))
    r2 = m[:, :2] / k
    rot = np.eye(3)
    rot[:2, :2] = r2
    centre = m @ np.array([frame_camera.cx, frame_camera.cy, 1.0])
    cam = PinholeCamera(frame_camera.focal * k, float(centre[0]), float(centre[1]), crop_size, crop_size)
    return cam, rot
