"""Optional int8 export: a valid single-file model with the fp32 metadata, close to fp32."""

import shutil

import onnx

from export.parity import cpu_session
from export.quantize import agreement, int8_path, quantize_file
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


def test_pipeline_reads_the_int8_files_of_a_folder(exported_models, tmp_path):
    import numpy as np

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
