"""Optional int8 export: valid single-file models with the fp32 metadata, close to fp32; the
TensorRT file symmetric; the pipeline reads the file of its provider."""

import shutil

import numpy as np
import onnx
import pytest

from export.parity import cpu_session
from export.quantize import INT8_FLAVOURS, agreement, first_convolution, int8_path, nonzero_zero_points, quantize_file
from export.sample_images import parity_inputs


def test_int8_detector_keeps_metadata_and_stays_close(exported_models, tmp_path):
    fp32 = tmp_path / "fasthand_detector.onnx"
    shutil.copy(exported_models / fp32.name, fp32)
    calibration, _ = parity_inputs("detector", 2, half=1)
    out = quantize_file(fp32, calibration)
    assert out == int8_path(fp32) == tmp_path / "fasthand_detector_int8.onnx"
    onnx.checker.check_model(str(out))
    meta = {p.key: p.value for p in onnx.load(str(out)).metadata_props}
    fp32_meta = {p.key: p.value for p in onnx.load(str(fp32)).metadata_props}
    assert meta.pop("quantization").startswith("int8 static QDQ")
    assert meta == fp32_meta
    assert [o.name for o in cpu_session(out).get_outputs()] == ["boxes", "scores"]
    held_out, _ = parity_inputs("detector", 1)
    drift = agreement(fp32, out, held_out)
    assert 0 <= drift["max_abs"] < 0.1


def test_tensorrt_int8_file_is_symmetric_and_stays_close(exported_models, tmp_path):
    fp32 = tmp_path / "fasthand_landmarks.onnx"
    shutil.copy(exported_models / fp32.name, fp32)
    calibration, _ = parity_inputs("landmarks", 2, half=1)
    cpu_file = quantize_file(fp32, calibration)
    out = quantize_file(fp32, calibration, INT8_FLAVOURS["tensorrt"])
    assert out == int8_path(fp32, INT8_FLAVOURS["tensorrt"]) == tmp_path / "fasthand_landmarks_int8_trt.onnx"
    proto = onnx.load(str(out))
    assert nonzero_zero_points(proto) == []
    assert nonzero_zero_points(onnx.load(str(cpu_file))) != []  # the CPU file's uint8 activations are not
    quantized = {t.name: t.data_type for t in proto.graph.initializer if "zero_point" in t.name}
    assert quantized and set(quantized.values()) == {onnx.TensorProto.INT8}
    meta = {p.key: p.value for p in proto.metadata_props}
    assert meta["quantization"].startswith("int8 static QDQ for TensorRT") and meta["fasthand.kind"] == "landmarks"
    first = first_convolution(onnx.load(str(fp32)))
    stem = next(node for node in proto.graph.node if node.name == first)
    assert not any(name.endswith("DequantizeLinear_Output") for name in stem.input)  # left in float
    held_out, _ = parity_inputs("landmarks", 1)
    assert agreement(fp32, out, held_out)["max_abs_relative"] < 0.2


@pytest.mark.parametrize("provider", ["cpu", "tensorrt"])
def test_pipeline_int8_names_the_file_of_its_provider(tmp_path, provider):
    from runtime.errors import ModelFileError
    from runtime.pipeline import HandPipeline

    expected = "fasthand_detector_int8_trt.onnx" if provider == "tensorrt" else "fasthand_detector_int8.onnx"
    with pytest.raises(ModelFileError, match=f"{expected} does not exist.*python -m export --int8"):
        HandPipeline(tmp_path, int8=True, provider=provider, allow_fallback=True)


def test_pipeline_reads_the_int8_files_of_a_folder(exported_models, tmp_path):
    from runtime.model_info import INT8_FILE_NAMES
    from runtime.pipeline import HandPipeline

    for kind in ("detector", "landmarks"):
        fp32 = tmp_path / f"fasthand_{kind}.onnx"
        shutil.copy(exported_models / fp32.name, fp32)
        calibration, _ = parity_inputs(kind, 1, half=1)
        assert quantize_file(fp32, calibration).name == INT8_FILE_NAMES[kind]
        fp32.unlink()
    pipeline = HandPipeline(tmp_path, int8=True)
    assert {role: path.split("/")[-1] for role, path in pipeline.describe().files.items()} == INT8_FILE_NAMES
    assert pipeline.process(np.zeros((96, 128, 3), np.uint8)).frame_index == 0
