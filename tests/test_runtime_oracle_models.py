"""The stage wrappers with real onnxruntime sessions of tiny hand-written graphs whose answers are known.

The "oracle" landmark graph average-pools the crop 4x4 (exactly the crop -> heatmap
pixel mapping of runtime/crop_framing.py) and copies channel 0 to all 21 heatmaps, so a
bright blob in the frame must come back as 21 landmarks on the blob. The oracle
detector outputs fixed normalised boxes, so detect() must return them mapped through
the letterbox into frame pixels.
"""

import numpy as np
import onnx
import pytest
from onnx import TensorProto, helper, numpy_helper

from runtime.detector import HandDetector
from runtime.landmarks import LandmarkEstimator
from runtime.letterbox import fit_letterbox, input_to_frame
from runtime.session import ModelSession


def _save(graph, metadata, path):
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)])
    model.ir_version = 8
    for key, value in metadata.items():
        entry = model.metadata_props.add()
        entry.key, entry.value = key, value
    onnx.save(model, str(path))
    return path


@pytest.fixture(scope="module")
def oracle_landmarks(exported_metadata, tmp_path_factory):
    image = helper.make_tensor_value_info("image", TensorProto.FLOAT, [1, 3, 256, 256])
    heatmaps = helper.make_tensor_value_info("heatmaps", TensorProto.FLOAT, [1, 21, 64, 64])
    weight = np.zeros((21, 3, 1, 1), np.float32)
    weight[:, 0] = 1.0
    graph = helper.make_graph(
        [helper.make_node("AveragePool", ["image"], ["pooled"], kernel_shape=[4, 4], strides=[4, 4]),
         helper.make_node("Conv", ["pooled", "w"], ["heatmaps"])],
        "oracle_landmarks", [image], [heatmaps], [numpy_helper.from_array(weight, "w")])
    path = _save(graph, exported_metadata["landmarks"], tmp_path_factory.mktemp("oracle") / "lm.onnx")
    return ModelSession(path, expected_kind="landmarks")


FIXED_BOXES = np.array([[0.25, 0.30, 0.50, 0.60], [0.26, 0.31, 0.51, 0.61], [0.70, 0.40, 0.90, 0.70]], np.float32)
FIXED_SCORES = np.array([0.9, 0.8, 0.7], np.float32)


@pytest.fixture(scope="module")
def oracle_detector(exported_metadata, tmp_path_factory):
    image = helper.make_tensor_value_info("image", TensorProto.FLOAT, [1, 3, 256, 256])
    boxes = helper.make_tensor_value_info("boxes", TensorProto.FLOAT, [1, 3, 4])
    scores = helper.make_tensor_value_info("scores", TensorProto.FLOAT, [1, 3])
    graph = helper.make_graph(
        [helper.make_node("ReduceMean", ["image"], ["mean"], keepdims=0),
         helper.make_node("Mul", ["mean", "zero"], ["nothing"]),
         helper.make_node("Add", ["fixed_boxes", "nothing"], ["boxes"]),
         helper.make_node("Add", ["fixed_scores", "nothing"], ["scores"])],
        "oracle_detector", [image], [boxes, scores],
        [numpy_helper.from_array(np.float32(0.0), "zero"),
         numpy_helper.from_array(FIXED_BOXES[None], "fixed_boxes"),
         numpy_helper.from_array(FIXED_SCORES[None], "fixed_scores")])
    path = _save(graph, exported_metadata["detector"], tmp_path_factory.mktemp("oracle") / "det.onnx")
    return HandDetector(ModelSession(path, expected_kind="detector"), score_threshold=0.5, nms_iou=0.45,
                        max_detections=5)


def blob_frame(x, y, size=(640, 480), sigma=6.0):
    """BGR frame, black, with a Gaussian blob in the red channel (channel 0 of an RGB input) at (x, y)."""
    width, height = size
    ys, xs = np.mgrid[0:height, 0:width]
    blob = 255 * np.exp(-((xs - x) ** 2 + (ys - y) ** 2) / (2 * sigma ** 2))
    frame = np.zeros((height, width, 3), np.uint8)
    frame[..., 2] = np.round(blob).astype(np.uint8)
    return frame


@pytest.mark.parametrize("blur_sigma", [0, None])
@pytest.mark.parametrize("angle", [0.0, 35.0, -120.0])
@pytest.mark.parametrize("point, box", [((300.3, 200.7), (240, 150, 360, 290)),
                                         ((20.2, 30.9), (0, 0, 60, 80)),
                                         ((512.6, 401.4), (470, 350, 600, 470))])
def test_oracle_landmarks_land_on_the_blob(oracle_landmarks, exported_metadata, point, box, angle, blur_sigma):
    """Crop -> network -> heatmap peak -> frame, end to end: within 0.05 frame pixel (measured: <= 0.015)."""
    if exported_metadata["landmarks"]["color_order"] != "RGB":
        pytest.skip("oracle reads channel 0 as red")
    side = 1.5 * max(box[2] - box[0], box[3] - box[1])
    sigma = 2.0 * side / 64  # 2 heatmap pixels
    estimator = LandmarkEstimator(oracle_landmarks, blur_sigma=blur_sigma)
    points = estimator.estimate(blob_frame(*point, sigma=sigma), box, angle_deg=angle)
    assert points.shape == (21, 3)
    assert np.abs(points[:, :2] - np.array(point)).max() <= 0.05


def test_oracle_detector_boxes_come_back_in_frame_pixels(oracle_detector):
    for width, height in [(640, 480), (480, 640), (1000, 7)]:
        found = oracle_detector.detect(np.zeros((height, width, 3), np.uint8))
        assert [round(d.score, 2) for d in found] == [0.9, 0.7], "NMS drops the near-duplicate box"
        lb = fit_letterbox(width, height, 256, 256)
        for det, normalised in zip(found, FIXED_BOXES[[0, 2]]):
            corners = input_to_frame(normalised.reshape(2, 2) * 256 - 0.5, lb)
            expected = np.clip(corners, -0.5, [width - 0.5, height - 0.5]).reshape(4)
            assert np.allclose(det.box, expected, atol=1e-3)
