"""The rotated tracking crop: TurnedBox geometry, its rules and its angle smoothing."""

import numpy as np
import pytest

from runtime.crop_framing import apply_affine, frame_to_crop_matrix, region_from_box
from runtime.stabilizer import BoxStabilizer, smooth_angle
from runtime.tracking import BoxRules, TurnedBox, region_bounds, turned_landmark_box

UPRIGHT = np.array([[0, 60], [-18, 50], [-26, 38], [-30, 28], [-33, 18],     # wrist, thumb
                    [-12, 20], [-13, 5], [-13, -5], [-13, -14],                # index (MCP at y 20)
                    [0, 18], [0, 2], [0, -9], [0, -19],                        # middle
                    [11, 20], [12, 6], [12, -4], [12, -12],                    # ring
                    [21, 25], [23, 14], [24, 6], [25, -1]], dtype=np.float64)  # pinky


def posed(angle_deg: float, centre=(200.0, 150.0)) -> np.ndarray:
    """UPRIGHT turned clockwise on screen by angle_deg about the origin, moved to centre: (21, 3), confidence 1."""
    theta = np.deg2rad(angle_deg)
    turn = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
    points = UPRIGHT @ turn.T + np.array(centre)
    return np.column_stack([points, np.ones(21)])


@pytest.mark.parametrize("angle", [0.0, 35.0, 90.0, -120.0, 180.0])
def test_the_turned_crop_shows_the_hand_upright(angle):
    turned = turned_landmark_box(posed(angle), margin=0.1, frame_size=(400, 300))
    matrix = frame_to_crop_matrix(region_from_box(turned.box, 1.5, turned.angle_deg), 256)
    crop = apply_affine(matrix, posed(angle)[:, :2])
    wrist, middle = crop[0], crop[9]
    assert middle[1] < wrist[1] and abs(middle[0] - wrist[0]) < 0.2 * (wrist[1] - middle[1])
    upright = turned_landmark_box(posed(0.0), margin=0.1, frame_size=(400, 300))
    np.testing.assert_allclose(turned.box[2:] - turned.box[:2], upright.box[2:] - upright.box[:2], atol=1.0)
    assert ((crop >= 0) & (crop <= 255)).all()


def test_bounds_of_a_quarter_turn_swap_width_and_height():
    box = TurnedBox(np.array([90, 80, 110, 120], np.float32), 90.0)
    np.testing.assert_allclose(box.bounds(), [80, 90, 120, 110], atol=1e-4)
    np.testing.assert_allclose(region_bounds(np.array([1, 2, 3, 4], np.float32)), [1, 2, 3, 4])


def test_a_hand_outside_the_frame_gives_no_region():
    assert turned_landmark_box(posed(30.0, centre=(-500.0, 150.0)), 0.1, (400, 300)) is None


def test_turned_rules_follow_with_turned_boxes_and_compare_their_bounds():
    rules = BoxRules(margin=0.1, turned=True)
    region = rules.from_landmarks(posed(60.0), (400, 300))
    assert isinstance(region, TurnedBox)
    assert rules.is_duplicate(region, [region]) and not rules.is_duplicate(region, [np.array([0, 0, 10, 10], np.float32)])
    assert isinstance(BoxRules(margin=0.1).from_landmarks(posed(60.0), (400, 300)), np.ndarray)


def test_angles_are_smoothed_on_the_circle():
    assert abs(smooth_angle([179.0, -179.0])) > 178.0
    stabilizer = BoxStabilizer()
    first = stabilizer.update(np.array([[0, 0, 10, 10]]), [1.0], angles=[10.0])
    second = stabilizer.update(np.array([[0, 0, 10, 10]]), [1.0], [first[0].track_id], angles=[30.0])
    assert 10.0 < second[0].angle < 30.0 and second[0].angle > 20.0
    assert stabilizer.update(np.array([[50, 50, 60, 60]]), [1.0])[0].angle == 0.0
