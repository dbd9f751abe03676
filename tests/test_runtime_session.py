"""Providers: mapping, options, clear errors where a GPU provider cannot load, fallback."""

import warnings

import numpy as np
import onnxruntime as ort
import pytest

from runtime.errors import ProviderUnavailableError
from runtime.pipeline import HandPipeline
from runtime import session as session_module
from runtime.session import (ModelSession, SessionConfig, missing_libraries, provider_chain, tensorrt_version,
                             trt_cache_dir, trt_engine_folder, trt_timing_folder)

HAS_CUDA = "CUDAExecutionProvider" in ort.get_available_providers()


def test_provider_chains_and_options(tmp_path):
    assert [n for n, _ in provider_chain(SessionConfig("cpu"))] == ["CPUExecutionProvider"]
    assert [n for n, _ in provider_chain(SessionConfig("cuda"))] == ["CUDAExecutionProvider", "CPUExecutionProvider"]
    chain = provider_chain(SessionConfig("tensorrt", fp16=True, trt_cache_dir=str(tmp_path)))
    assert [n for n, _ in chain] == ["TensorrtExecutionProvider", "CUDAExecutionProvider", "CPUExecutionProvider"]
    trt = chain[0][1]
    assert trt["trt_fp16_enable"] is True and trt["trt_engine_cache_enable"] is True
    assert trt["trt_engine_cache_path"] == str(tmp_path) == trt["trt_timing_cache_path"]
    assert trt["trt_int8_enable"] is False
    int8 = provider_chain(SessionConfig("tensorrt", fp16=True, trt_int8=True))[0][1]
    assert int8["trt_int8_enable"] is True and int8["trt_fp16_enable"] is True
    assert "trt_int8_calibration_table_name" not in int8  # Q/DQ files carry their scales


def test_default_trt_cache_is_a_user_cache_folder(monkeypatch, tmp_path):
    monkeypatch.delenv("FASTHAND_TRT_CACHE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert trt_cache_dir(SessionConfig("tensorrt")) == tmp_path / "fasthand" / "trt"
    monkeypatch.setenv("FASTHAND_TRT_CACHE", str(tmp_path / "engines"))
    assert trt_cache_dir(SessionConfig("tensorrt")) == tmp_path / "engines"
    assert trt_cache_dir(SessionConfig("tensorrt", trt_cache_dir=str(tmp_path / "given"))) == tmp_path / "given"


def test_engine_folders_are_keyed_by_file_versions_and_precision(tmp_path):
    first, second = tmp_path / "a.onnx", tmp_path / "b.onnx"
    first.write_bytes(b"model one")
    second.write_bytes(b"model two")
    config = SessionConfig("tensorrt", trt_cache_dir=str(tmp_path / "cache"))
    folder = trt_engine_folder(config, first, "10.3.0")
    assert folder.parent == tmp_path / "cache"
    assert folder.name.endswith(f"-trt10.3.0-ort{ort.__version__}-fp32")
    assert folder != trt_engine_folder(config, second, "10.3.0") != trt_engine_folder(config, first, "8.6.2")
    assert trt_engine_folder(SessionConfig("tensorrt", fp16=True, trt_cache_dir=str(tmp_path / "cache")),
                             first, "10.3.0").name.endswith("-fp16")
    assert trt_engine_folder(SessionConfig("tensorrt", fp16=True, trt_int8=True, trt_cache_dir=str(tmp_path / "cache")),
                             first, "10.3.0").name.endswith("-int8-fp16")
    timing = trt_timing_folder(config, "10.3.0")
    chain = provider_chain(config, folder, timing)
    assert chain[0][1]["trt_engine_cache_path"] == str(folder) and chain[0][1]["trt_timing_cache_path"] == str(timing)
    assert chain[0][1]["trt_max_workspace_size"] == 1024 << 20
    assert provider_chain(SessionConfig("tensorrt", trt_workspace_mb=256))[0][1]["trt_max_workspace_size"] == 256 << 20


def test_idle_threads_do_not_spin_unless_asked(exported_models):
    from runtime.session import _session_options

    assert _session_options(SessionConfig()).get_session_config_entry("session.intra_op.allow_spinning") == "0"
    assert _session_options(SessionConfig(spinning=True)).get_session_config_entry(
        "session.intra_op.allow_spinning") == "1"
    session = ModelSession(exported_models / "fasthand_landmarks.onnx", SessionConfig(intra_op_threads=1))
    assert session.engine["threads"] == 1 and session.engine["spinning"] is False


def test_tensorrt_version_decodes_both_numbering_schemes(monkeypatch):
    for code, text in ((100300, "10.3.0"), (8602, "8.6.2"), (100900, "10.9.0")):
        monkeypatch.setattr(session_module, "_library_version", lambda names, symbol, code=code: code)
        assert tensorrt_version() == text
    monkeypatch.setattr(session_module, "_library_version", lambda names, symbol: None)
    assert tensorrt_version() is None


def test_missing_libraries_name_every_alternative(monkeypatch):
    monkeypatch.setattr(session_module, "_load", lambda name: object() if name.endswith(".so.8") else None)
    missing = missing_libraries("tensorrt")
    assert "libcudart.so.12 or libcudart.so.11.0" in missing
    assert not any("libnvinfer" in entry for entry in missing)


def test_bad_provider_settings_are_errors():
    with pytest.raises(ProviderUnavailableError, match="unknown provider"):
        provider_chain(SessionConfig("tpu"))
    with pytest.raises(ProviderUnavailableError, match="fp16 needs provider 'tensorrt'"):
        provider_chain(SessionConfig("cpu", fp16=True))
    with pytest.raises(ProviderUnavailableError, match="trt_int8 needs provider 'tensorrt'.*fasthand_\\*_int8.onnx"):
        provider_chain(SessionConfig("cuda", trt_int8=True))


@pytest.mark.skipif(HAS_CUDA, reason="this machine has onnxruntime-gpu")
@pytest.mark.parametrize("provider", ["cuda", "tensorrt"])
def test_gpu_provider_without_gpu_is_a_clear_error(exported_models, provider):
    with pytest.raises(ProviderUnavailableError, match=r"onnxruntime-gpu is not installed.*fasthand\[gpu\]"):
        ModelSession(exported_models / "fasthand_landmarks.onnx", SessionConfig(provider))
    with pytest.raises(ProviderUnavailableError, match="onnxruntime-gpu"):
        HandPipeline(exported_models, provider=provider)


@pytest.mark.skipif(HAS_CUDA, reason="this machine has onnxruntime-gpu")
def test_allow_fallback_runs_on_cpu_with_a_warning(exported_models):
    with pytest.warns(RuntimeWarning, match="running on 'cpu'"):
        pipeline = HandPipeline(exported_models, provider="tensorrt", allow_fallback=True)
    assert pipeline.provider == "cpu"
    assert pipeline.process(np.zeros((48, 64, 3), np.uint8)).frame_index == 0


@pytest.mark.gpu
@pytest.mark.skipif(not HAS_CUDA, reason="needs onnxruntime-gpu and a CUDA GPU")
@pytest.mark.parametrize("provider", ["cuda", "tensorrt"])
def test_gpu_provider_runs_and_matches_cpu(exported_models, provider):
    frame = np.random.default_rng(0).integers(0, 255, (480, 640, 3), dtype=np.uint8)
    cpu_pipeline = HandPipeline(exported_models)
    tensor, _ = cpu_pipeline.estimator.preprocess(frame, (200, 150, 330, 300))
    tensor = tensor.copy()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gpu_pipeline = HandPipeline(exported_models, provider=provider)
    assert gpu_pipeline.provider == provider
    cpu = cpu_pipeline.landmark_session.run(tensor)["heatmaps"]
    gpu = gpu_pipeline.landmark_session.run(tensor)["heatmaps"]
    assert np.abs(gpu - cpu).max() <= 1e-2 * max(1.0, np.abs(cpu).max())
    result = gpu_pipeline.process(frame)
    assert set(result.time_ms) >= {"detector", "total"}


@pytest.mark.skipif(HAS_CUDA, reason="this machine has onnxruntime-gpu")
def test_missing_gpu_libraries_are_named(monkeypatch):
    from runtime import session

    monkeypatch.setattr(session.ort, "get_available_providers",
                        lambda: ["TensorrtExecutionProvider", "CUDAExecutionProvider", "CPUExecutionProvider"])
    monkeypatch.setattr(session, "missing_libraries", lambda provider: ["libcudnn.so.9", "libnvinfer.so.10"])
    reason = session.unavailable_reason("tensorrt")
    assert "could not load" in reason and "libcudnn.so.9" in reason and "libnvinfer.so.10" in reason
    monkeypatch.setattr(session, "missing_libraries", lambda provider: [])
    assert "no visible CUDA GPU" in session.unavailable_reason("cuda")


def test_library_probe_reports_what_cannot_load():
    from runtime.session import GPU_LIBRARIES

    missing = missing_libraries("tensorrt")
    assert set(missing) <= {" or ".join(names) for names in GPU_LIBRARIES["cuda"] + GPU_LIBRARIES["tensorrt"]}
    if not HAS_CUDA:
        assert "libnvinfer.so.10 or libnvinfer.so.8" in missing
