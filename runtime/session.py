"""The one place that creates and runs onnxruntime sessions.

``ModelSession(path, provider=...)`` maps the provider names ``cpu``, ``cuda`` and
``tensorrt`` to onnxruntime execution providers, checks after creation which provider
really loaded (onnxruntime silently falls back to CPU), parses the file's FastHand
metadata into ``ModelInfo`` and runs the graph: ``run(tensor) -> {output name: array}``.

TensorRT: engines are cached per model in a folder named by the file's SHA-256, the
TensorRT and onnxruntime versions and the precision (``trt_engine_folder``; an engine
built for other versions is never loaded), beside one timing cache per TensorRT version.
A new session builds or loads its engine at once and runs one warm-up inference, and says
which it did and how long it took (building takes minutes on a Jetson, loading seconds).
"""

from __future__ import annotations

import ctypes
import hashlib
import logging
import os
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import onnxruntime as ort

from runtime.errors import ModelFileError, ProviderUnavailableError
from runtime.model_info import ModelInfo, check_tensors, parse_model_info

log = logging.getLogger("fasthand")

PROVIDER_NAMES = ("cpu", "cuda", "tensorrt")
ORT_PROVIDERS = {
    "cpu": "CPUExecutionProvider",
    "cuda": "CUDAExecutionProvider",
    "tensorrt": "TensorrtExecutionProvider",
}
SHORT_NAMES = {v: k for k, v in ORT_PROVIDERS.items()}
GPU_LIBRARIES = {
    "cuda": (("libcudart.so.12", "libcudart.so.11.0"), ("libcublas.so.12", "libcublas.so.11"),
             ("libcublasLt.so.12", "libcublasLt.so.11"), ("libcufft.so.11", "libcufft.so.10"),
             ("libcudnn.so.9", "libcudnn.so.8")),
    "tensorrt": (("libnvinfer.so.10", "libnvinfer.so.8"), ("libnvinfer_plugin.so.10", "libnvinfer_plugin.so.8"),
                 ("libnvonnxparser.so.10", "libnvonnxparser.so.8")),
}
"""Shared libraries each provider loads (Linux), each with its alternatives: the CUDA 12 /
TensorRT 10 names of the onnxruntime-gpu 1.2x/1.3x wheels (and JetPack 6.1+), then the CUDA
11 / cuDNN 8 / TensorRT 8 names of JetPack 5 and 6.0 builds."""
SPINNING_DEFAULT = False
"""Whether onnxruntime's idle intra-op threads spin-wait (onnxruntime's own default is to
spin). Off: each network's idle threads otherwise keep the cores busy while the other
network runs; measured in the pipeline on the 2-core CPU, the landmark network took 22.9 ms
with spinning and 14.0 ms without, the whole frame 37.0 and 24.0 ms (docs/speed.md)."""
TRT_WORKSPACE_MB = 1024
"""Default TensorRT builder workspace: enough for both networks, small beside a Jetson's memory."""
INSTALL_HINT = ("onnxruntime-gpu is not installed (this onnxruntime has providers {available}): "
                "pip uninstall onnxruntime && pip install 'fasthand[gpu]'")


@dataclass(frozen=True)
class SessionConfig:
    """How to build a session.

    provider: "cpu", "cuda" or "tensorrt". fp16: TensorRT half precision (tensorrt only).
    trt_int8: build TensorRT's engine with int8 enabled, for the Q/DQ files made for it
    (fasthand_*_int8_trt.onnx; tensorrt only; the scales come from the file, no calibration
    table); with fp16 too, the layers the file leaves in float run in half precision.
    allow_fallback: accept a slower provider (warn) instead of failing when the requested
    one cannot load. intra_op_threads: CPU threads per session, 0 = onnxruntime's default
    (one per physical core). trt_cache_dir: TensorRT engine and timing caches; None =
    $FASTHAND_TRT_CACHE or $XDG_CACHE_HOME/fasthand/trt (~/.cache/fasthand/trt). trt_workspace_mb: the TensorRT
    builder's workspace limit (MiB). spinning: let idle intra-op threads spin-wait for the
    next operator instead of sleeping (SPINNING_DEFAULT; docs/speed.md).
    """

    provider: str = "cpu"
    fp16: bool = False
    trt_int8: bool = False
    allow_fallback: bool = False
    intra_op_threads: int = 0
    trt_cache_dir: str | None = None
    device_id: int = 0
    trt_workspace_mb: int = TRT_WORKSPACE_MB
    spinning: bool = SPINNING_DEFAULT


def trt_cache_dir(config: SessionConfig) -> Path:
    """Folder for TensorRT engine and timing caches: config.trt_cache_dir, else
    $FASTHAND_TRT_CACHE, else $XDG_CACHE_HOME/fasthand/trt (~/.cache/fasthand/trt)."""
    if config.trt_cache_dir:
        return Path(config.trt_cache_dir)
    if os.environ.get("FASTHAND_TRT_CACHE"):
        return Path(os.environ["FASTHAND_TRT_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "fasthand" / "trt"


def _load(name: str) -> ctypes.CDLL | None:
    """The shared library ``name`` loaded into this process, None when it cannot load."""
    try:
        return ctypes.CDLL(name)
    except OSError:
        return None


def _library_version(names: tuple[str, ...], symbol: str) -> int | None:
    """The int that ``symbol()`` of the first loadable library of names returns, None when none loads."""
    library = next((lib for lib in map(_load, names) if lib is not None), None)
    function = getattr(library, symbol, None) if library is not None else None
    return int(function()) if function is not None else None


def tensorrt_version() -> str | None:
    """Version ("10.3.0") of the TensorRT library this process loads, None without one."""
    code = _library_version(GPU_LIBRARIES["tensorrt"][0], "getInferLibVersion")
    if code is None:
        return None
    major, rest = (code // 10000, code % 10000) if code >= 100000 else (code // 1000, code % 1000)
    return f"{major}.{rest // 100}.{rest % 100}"


def file_sha256(path: str | os.PathLike) -> str:
    """Hex SHA-256 of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def trt_engine_folder(config: SessionConfig, model_path: str | os.PathLike, trt_version: str | None) -> Path:
    """Engine cache folder of one model file: trt_cache_dir / "<sha256[:16]>-trt<version>-ort<version>-<precision>",
    precision "fp16", "fp32", "int8-fp16" or "int8-fp32" (TensorRT's version "unknown" when it cannot be read)."""
    precision = ("int8-" if config.trt_int8 else "") + ("fp16" if config.fp16 else "fp32")
    name = f"{file_sha256(model_path)[:16]}-trt{trt_version or 'unknown'}-ort{ort.__version__}-{precision}"
    return trt_cache_dir(config) / name


def trt_timing_folder(config: SessionConfig, trt_version: str | None) -> Path:
    """The timing cache folder, shared by every model built with one TensorRT version."""
    return trt_cache_dir(config) / f"timing-trt{trt_version or 'unknown'}"


def provider_chain(config: SessionConfig, engine_folder: Path | None = None,
                   timing_folder: Path | None = None) -> list[tuple[str, dict]]:
    """onnxruntime providers with options, best first, for ``config.provider``.

    Returns [(ORT provider name, options)]: tensorrt -> TensorRT, CUDA, CPU;
    cuda -> CUDA, CPU; cpu -> CPU. engine_folder / timing_folder: TensorRT's engine and
    timing caches (None: trt_cache_dir(config) for both).
    """
    if config.provider not in PROVIDER_NAMES:
        raise ProviderUnavailableError(f"unknown provider {config.provider!r}: use one of {PROVIDER_NAMES}")
    if config.fp16 and config.provider != "tensorrt":
        raise ProviderUnavailableError("fp16 needs provider 'tensorrt' (the cpu and cuda providers run the fp32 graph)")
    if config.trt_int8 and config.provider != "tensorrt":
        raise ProviderUnavailableError("trt_int8 needs provider 'tensorrt' (the cpu and cuda providers run the int8 "
                                       "files of onnxruntime's own kernels, fasthand_*_int8.onnx)")
    cpu = (ORT_PROVIDERS["cpu"], {})
    cuda = (ORT_PROVIDERS["cuda"], {
        "device_id": config.device_id,
        "cudnn_conv_algo_search": "EXHAUSTIVE",
        "arena_extend_strategy": "kSameAsRequested",
    })
    if config.provider == "cpu":
        return [cpu]
    if config.provider == "cuda":
        return [cuda, cpu]
    tensorrt = (ORT_PROVIDERS["tensorrt"], {
        "device_id": config.device_id,
        "trt_fp16_enable": config.fp16,
        "trt_int8_enable": config.trt_int8,
        "trt_engine_cache_enable": True,
        "trt_engine_cache_path": str(engine_folder or trt_cache_dir(config)),
        "trt_timing_cache_enable": True,
        "trt_timing_cache_path": str(timing_folder or trt_cache_dir(config)),
        "trt_max_workspace_size": config.trt_workspace_mb << 20,
    })
    return [tensorrt, cuda, cpu]


def missing_libraries(provider: str) -> list[str]:
    """GPU shared libraries ``provider`` needs that cannot be loaded in this process."""
    needed = GPU_LIBRARIES["cuda"] + (GPU_LIBRARIES["tensorrt"] if provider == "tensorrt" else ())
    return [" or ".join(names) for names in needed if all(_load(name) is None for name in names)]


def unavailable_reason(provider: str) -> str:
    """Why ``provider`` ("cuda" or "tensorrt") did not load, with what to do about it."""
    wanted = ORT_PROVIDERS[provider]
    available = ort.get_available_providers()
    if wanted not in available:
        return INSTALL_HINT.format(available=available)
    missing = missing_libraries(provider)
    if missing:
        return (f"{wanted} is installed but could not load: missing {'; '.join(missing)} "
                "(install CUDA 12, cuDNN 9" + (" and TensorRT 10" if provider == "tensorrt" else "")
                + " or the nvidia-*-cu12 pip wheels, and put them on LD_LIBRARY_PATH; on a Jetson, "
                "the JetPack that matches the onnxruntime-gpu wheel: docs/jetson.md)")
    return (f"{wanted} is installed and its libraries load, but the session did not use it "
            "(no visible CUDA GPU or driver? see onnxruntime's log above)")


def _session_options(config: SessionConfig) -> ort.SessionOptions:
    options = ort.SessionOptions()
    options.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
    options.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
    options.intra_op_num_threads = config.intra_op_threads
    options.inter_op_num_threads = 1
    options.add_session_config_entry("session.intra_op.allow_spinning", "1" if config.spinning else "0")
    return options


def _load_gpu_libraries() -> None:
    """Let onnxruntime-gpu find CUDA/cuDNN from the nvidia pip wheels, where it can."""
    preload = getattr(ort, "preload_dlls", None)
    if preload is not None:
        try:
            preload()
        except Exception as exc:  # a diagnosis aid only: the provider check below reports failures
            log.debug("onnxruntime.preload_dlls failed: %s", exc)


def _create_session(path: str, config: SessionConfig) -> tuple[ort.InferenceSession, Path | None, bool]:
    """An onnxruntime session of ``path`` with the providers of ``config`` that this build has,
    the TensorRT engine folder (None unless TensorRT is installed and asked for) and whether
    that folder held no engine yet (so this session builds one)."""
    wanted = provider_chain(config)[0][0]
    available = set(ort.get_available_providers())
    if wanted not in available and not config.allow_fallback:
        raise ProviderUnavailableError(f"provider {config.provider!r} unavailable: {unavailable_reason(config.provider)}")
    if config.provider != "cpu" and wanted in available:
        _load_gpu_libraries()
    engine_folder = timing_folder = None
    builds = False
    if config.provider == "tensorrt" and wanted in available:
        version = tensorrt_version()
        engine_folder, timing_folder = trt_engine_folder(config, path, version), trt_timing_folder(config, version)
        engine_folder.mkdir(parents=True, exist_ok=True)
        timing_folder.mkdir(parents=True, exist_ok=True)
        builds = not has_engine(engine_folder)
        if builds:
            log.warning("TensorRT: building the engine of %s (none cached for this file and these versions in %s); "
                        "this takes a minute or more, several on a Jetson; later runs load it in seconds",
                        path, engine_folder)
    chain = [(name, opts) for name, opts in provider_chain(config, engine_folder, timing_folder) if name in available]
    try:
        session = ort.InferenceSession(path, sess_options=_session_options(config),
                                       providers=[name for name, _ in chain],
                                       provider_options=[opts for _, opts in chain])
        return session, engine_folder, builds
    except Exception as exc:  # onnxruntime raises its own exception types
        if config.provider != "cpu" and wanted in available:
            raise ProviderUnavailableError(f"{path}: onnxruntime could not build a {config.provider} session "
                                           f"({exc.__class__.__name__}: {exc})") from None
        raise ModelFileError(f"{path}: onnxruntime cannot load it ({exc.__class__.__name__}: {exc}); "
                             "re-export it with `make export`") from None


def has_engine(folder: Path) -> bool:
    """Whether a TensorRT engine cache folder holds an engine."""
    return any(folder.glob("*.engine"))


INPUT_DTYPES = {"tensor(float)": np.float32, "tensor(float16)": np.float16, "tensor(uint8)": np.uint8}
"""numpy dtypes of the input types a warm-up can feed."""


class ModelSession:
    """An onnxruntime session of one FastHand ONNX file.

    Attributes: path, info (ModelInfo), provider (short name of the provider that actually
    runs the graph: "cpu", "cuda" or "tensorrt"), requested_provider, ort_providers
    (onnxruntime's list after creation), threads (intra-op threads; 0 = onnxruntime's default).
    """

    def __init__(self, path: str | os.PathLike, config: SessionConfig = SessionConfig(),
                 expected_kind: str | None = None) -> None:
        path = str(path)
        if not os.path.isfile(path):
            command = "python -m export --int8 --out DIR" if "_int8" in Path(path).name else \
                "`make export` (python -m export --out exports)"
            raise ModelFileError(f"model file {path} does not exist: run {command} first, "
                                 "or pass the right --exports folder")
        self.path = path
        self.requested_provider = config.provider
        self.threads = config.intra_op_threads
        self.spinning = config.spinning
        started = time.perf_counter()
        self._session, engine_folder, builds = _create_session(path, config)
        self.ort_providers = self._session.get_providers()
        self.provider = SHORT_NAMES.get(self.ort_providers[0], self.ort_providers[0])
        if self.ort_providers[0] != ORT_PROVIDERS[config.provider]:
            reason = unavailable_reason(config.provider)
            if not config.allow_fallback:
                raise ProviderUnavailableError(f"provider {config.provider!r} unavailable: {reason}")
            warnings.warn(f"provider {config.provider!r} unavailable, running on {self.provider!r}: {reason}",
                          RuntimeWarning, stacklevel=2)
        self._output_names = [t.name for t in self._session.get_outputs()]
        self._input_name = self._check_model(path, expected_kind)
        if self.provider == "tensorrt":
            self._warm_up()
            (log.warning if builds else log.info)(
                "TensorRT: %s ready in %.1f s (%s the engine, one warm-up run; engine cache %s)",
                path, time.perf_counter() - started, "built" if builds else "loaded", engine_folder)

    def _warm_up(self) -> None:
        """One inference on zeros of the input's shape, so that TensorRT's engine is ready before the first frame."""
        tensor = self._session.get_inputs()[0]
        shape = [d if isinstance(d, int) else 1 for d in tensor.shape]
        self._session.run(self._output_names, {self._input_name: np.zeros(shape, INPUT_DTYPES.get(tensor.type,
                                                                                                  np.float32))})

    def _check_model(self, path: str, expected_kind: str | None) -> str:
        """Parse and check the FastHand metadata into self.info; returns the input's name."""
        metadata = self._session.get_modelmeta().custom_metadata_map
        self.info: ModelInfo = parse_model_info(metadata, path, expected_kind)
        check_tensors(self.info, [(t.name, t.shape) for t in self._session.get_inputs()],
                      [(t.name, t.shape) for t in self._session.get_outputs()])
        return self.info.input_name

    @property
    def engine(self) -> dict:
        """{"runtime": "onnxruntime", "providers": onnxruntime's provider list, "threads": intra-op threads,
        "spinning": whether idle threads spin}."""
        return {"runtime": "onnxruntime", "providers": list(self.ort_providers), "threads": self.threads,
                "spinning": self.spinning}

    def run(self, tensor: np.ndarray) -> dict[str, np.ndarray]:
        """Run the graph on one input tensor (float32, the model's input shape); returns {output name: array}."""
        outputs = self._session.run(self._output_names, {self._input_name: tensor})
        return dict(zip(self._output_names, outputs))


class ForeignModelSession(ModelSession):
    """A session of an ONNX file without FastHand metadata (e.g. the peer models).

    Same providers and checks as ModelSession; instead of ``info`` it has
    ``input_shape`` and ``output_shapes`` ({name: shape}) read from the graph. The file
    must have exactly one input.
    """

    def _check_model(self, path: str, expected_kind: str | None) -> str:
        inputs = self._session.get_inputs()
        if len(inputs) != 1:
            raise ModelFileError(f"{path}: expected a model with one input, it has {len(inputs)}")
        self.input_shape = list(inputs[0].shape)
        self.output_shapes = {t.name: list(t.shape) for t in self._session.get_outputs()}
        return inputs[0].name
