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
        camera_points = np.asarray(points, dtype=np.float64)
        depth = np.maximum(camera_points[:, 2], 1e-6)
        return np.stack([self.focal * camera_points[:, 0] / depth + self.cx,
                         self.focal * camera_points[:, 1] / depth + self.cy], axis=1)


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    """Rotation matrix (3, 3) uniformly distributed over SO(3) (random unit quaternion)."""
    quaternion = rng.normal(size=4)
    quaternion /= np.linalg.norm(quaternion)
    w, x, y, z = quaternion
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
    unit_axis = axis / norm
    axis_x, axis_y, axis_z = unit_axis
    cross_matrix = np.array([[0, -axis_z, axis_y], [axis_z, 0, -axis_x], [-axis_y, axis_x, 0]])
    return np.eye(3) + np.sin(angle) * cross_matrix + (1 - np.cos(angle)) * cross_matrix @ cross_matrix


def crop_camera(frame_camera: PinholeCamera, region: CropRegion, crop_size: int) -> tuple[PinholeCamera, np.ndarray]:
    """Camera that renders the crop of ``region`` straight at crop resolution.

    The crop affine frame_to_crop_matrix(region, crop_size) is a similarity
    scale * R(angle) + offset, so crop pixels are a pinhole projection of the scene rotated
    about the optical axis by R with focal scale * f. Returns (crop camera, (3, 3) rotation
    to apply to frame-camera points first).
    """
    crop_affine = frame_to_crop_matrix(region, crop_size)
    scale = float(np.hypot(crop_affine[0, 0], crop_affine[1, 0]))
    in_plane = crop_affine[:, :2] / scale
    rotation = np.eye(3)
    rotation[:2, :2] = in_plane
    centre = crop_affine @ np.array([frame_camera.cx, frame_camera.cy, 1.0])
    crop_cam = PinholeCamera(frame_camera.focal * scale, float(centre[0]), float(centre[1]), crop_size, crop_size)
    return crop_cam, rotation
