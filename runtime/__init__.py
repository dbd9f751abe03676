"""FastHand runtime: runs the exported ONNX detector and landmark networks.

Imports numpy, onnxruntime and OpenCV only (never torch), so it installs on devices
without PyTorch. Entry points: ``runtime.pipeline.HandPipeline`` and the camera CLI
``python -m runtime.camera``.
"""
