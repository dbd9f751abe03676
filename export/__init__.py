"""ONNX export of the FastHand networks: ``python -m export --out exports``.

Public API: ``export.exporter.export_all(ExportSettings(...))``.
"""
