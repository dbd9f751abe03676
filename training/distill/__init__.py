"""Distillation: label real, unlabelled footage with a teacher model and keep only its
confident labels, as a dataset in the data engine's format (training/labels_json.py).

    python -m training.distill --teacher mediapipe --source ../shared/data/real_unlabelled/X --out data/distilled/train

Modules: teacher.py (a peer model set, the official MediaPipe Hands by default, as a
teacher), confidence.py (which labels are kept and why the others are not),
training/media.py (images and videos under a source path), cli.py (the command).
"""
