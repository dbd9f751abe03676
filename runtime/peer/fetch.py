"""Old import path of runtime/peer/model_sets.py, kept only for runtime/peer/pipeline.py,
runtime/backends.py and benchmarks/fps.py until they import runtime.peer.model_sets; then
delete this file. Fetching the model files is tools/fetch_peer_models.py."""

from runtime.peer.model_sets import DEFAULT_PEER, MODEL_SETS, PEER_MODELS_DIR, PEER_NAMES, model_set, peer_model_paths

__all__ = ["DEFAULT_PEER", "MODEL_SETS", "PEER_MODELS_DIR", "PEER_NAMES", "model_set", "peer_model_paths"]
