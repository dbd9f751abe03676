"""Measuring exported FastHand models on labelled data, as a library; the CLIs
(``python -m training.evaluate``, ``python -m training.calibrate``, benchmarks/accuracy.py)
are thin layers over it.

model_files: which ONNX files to measure (a .pt checkpoint
is exported to a temporary ONNX file first) and the runtime stages that run them. data:
opening and reading dataset specs. landmarks: keypoint records and their report. detections:
detector records and their AP report. full_pipeline: a runtime pipeline on labelled stills,
its hands matched to the labelled ones and scored. report: report.json and the PCK curve.
run: EvalConfig and evaluate(), the whole evaluation.
"""
