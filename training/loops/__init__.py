"""Pieces of the training loop in training/train.py: data views and samplers, the two
tasks (landmarks, detector), distributed set-up, checkpoint state and the CSV log."""
