"""Presence and handedness heads of the landmark network, trained on a frozen trunk
(``python -m training.hand_heads``): crops.py makes the labelled crops, pipeline_crops.py
adds those of the pipeline's own detections, fit.py encodes them with the trunk and trains
and measures the heads, cli.py writes the weights file."""
