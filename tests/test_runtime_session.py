"""Providers: mapping, options, clear errors where a GPU provider cannot load, fallback."""

import warnings

import numpy as np
import onnxruntime as ort
import pytest

from runtime.errors import ProviderUnavailableError
from runtime.pipeline import HandPipeline
from runtime.session import ModelSession, SessionConfig, provider_chain, trt_cache_dir

HAS_CUDA = "CUDAExecutionProvider" in ort.get_available_providers()


def test_provider_chains_and_options(tmp_path):
    assert [n for n, _ in provider_chain(SessionConfig("cpu"))] == ["CPUExecutionProvider"]
    assert [n for n, _ in provider_chain(SessionConfig("cuda"))] == ["CUDAExecutionProvider", "CPUExecutionProvider"]
    chain = provider_chain(SessionConfig("tensorrt", fp16=True, trt_cache_dir=str(tmp_path)))
    assert [n for n, _ in chain] == ["TensorrtExecutionProvider", "CUDAExecutionProvider", "CPUExecutionProvider"]
    trt = chain[0][1]
    assert trt["trt_fp16_enable"] is True and trt["trt_engine_cache_enable"] is True
    assert trt["trt_engine_cache_path"] == str(tmp_path) == trt["trt_timing_cache_path"]


def test_default_trt_cache_is_a_user_cache_folder(monkeypatch, tmp_path):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert trt_cache_dir(SessionConfig("tensorrt")) == tmp_path / "fasthand" / "trt"


def test_bad_provider_settings_are_errors():
    with pytest.raises(ProviderUnavailableError, match="unknown provider"):
        provider_chain(SessionConfig("tpu"))
    with pytest.raises(ProviderUnavailableError, match="fp16 needs provider 'tensorrt'"):
        provider_chain(SessionConfig("cpu", fp16=True))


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
    from runtime.session import GPU_LIBRARIES, missing_libraries

    missing = missing_libraries("tensorrt")
    assert set(missing) <= set(GPU_LIBRARIES["cuda"] + GPU_LIBRARIES["tensorrt"])
    if not HAS_CUDA:
        assert "libnvinfer.so.10" in missing
