"""The training campaign: ``python -m training.campaign --minutes N`` (``make campaign``).

It carries the weights forward across sessions: both networks train from the newest
shipped weights on the current data mix (recipe.py) for N minutes, in parallel, one
core each; the best snapshot of each (chosen on the held-out selection set) is compared
with the shipped weights on that same set and shipped only when it is better (landmark
weights with hand heads have their heads trained again on the new trunk,
training.hand_heads, with the crops of the shipped detector's detections, since
fine-tuning changed the features they read; a new detector alone gets the shipped
landmarks copied into a new file whose heads are refitted on its detections); then the
pair is calibrated on the selection set and kept only when its calibrated pipeline F1
there beats the replaced pair's (pipeline_gate.py; otherwise the replaced files go back,
and any file calibration wrote into is restored), exported, measured on report sets that
chose nothing (report.py), and a row is appended to the model card (card.py).
"""
