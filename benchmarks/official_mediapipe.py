"""Record what the official MediaPipe Hands finds: the golden of benchmarks/peer_faithfulness.py.

    /path/to/mediapipe-venv/bin/python benchmarks/official_mediapipe.py JOBS.json RESULTS.json

Runs in a separate environment that has ``mediapipe==0.10.14`` installed (never the
project's: that package pins protobuf < 5 and brings its own OpenCV). It imports nothing
of FastHand. JOBS.json: {"model_complexity": 0|1, "max_hands": N, "sequences": [{"name":
str, "static": bool, "frames": [PNG path, ...]}]}; each sequence gets a fresh
``mp.solutions.hands.Hands`` (static = detection on every frame, else tracking).
RESULTS.json: {"mediapipe_version": str, "sequences": [{"name", "static", "frames": [{
"hands": [{"landmarks": 21 x [x, y], "label": "Left"|"Right", "score": float}],
"palms": [{"box": [x1, y1, x2, y2], "keypoints": 7 x [x, y], "score": float}],
"regions": [{"cx", "cy", "width", "height", "rotation"}]}]}]}, all in frame pixels
(rotation in radians): the hands, the palm detections and the hand regions made from
them (empty on frames where tracking skipped the palm detector). The graph is the one
``mp.solutions.hands.Hands`` runs, with those two inner streams as extra outputs.
"""

from __future__ import annotations

import json
import sys


def record(jobs: dict) -> dict:
    """Run mp.solutions.hands on every sequence of jobs; returns the RESULTS.json object."""
    import cv2
    import mediapipe as mp

    sequences = []
    for job in jobs["sequences"]:
        with hands_graph(job["static"], jobs["max_hands"], jobs["model_complexity"]) as graph:
            frames = []
            for path in job["frames"]:
                image = cv2.imread(path, cv2.IMREAD_COLOR)
                if image is None:
                    raise SystemExit(f"error: cannot read frame {path}")
                frames.append(frame_record(graph.process(cv2.cvtColor(image, cv2.COLOR_BGR2RGB)),
                                           image.shape[1], image.shape[0]))
        sequences.append({"name": job["name"], "static": job["static"], "frames": frames})
    return {"mediapipe_version": mp.__version__, "sequences": sequences}


def hands_graph(static: bool, max_hands: int, complexity: int):
    """The graph of mp.solutions.hands.Hands with the same settings, also giving the palm
    detections and the regions made from them."""
    from mediapipe.python.solution_base import SolutionBase
    from mediapipe.python.solutions import hands

    return SolutionBase(
        binary_graph_path=hands._BINARYPB_FILE_PATH,
        side_inputs={"model_complexity": complexity, "num_hands": max_hands, "use_prev_landmarks": not static},
        calculator_params={"palmdetectioncpu__TensorsToDetectionsCalculator.min_score_thresh": 0.5,
                           "handlandmarkcpu__ThresholdingCalculator.threshold": 0.5},
        outputs=["multi_hand_landmarks", "multi_handedness", "palm_detections", "hand_rects_from_palm_detections"])


def frame_record(found, width: int, height: int) -> dict:
    """One frame's outputs in RESULTS.json's format (normalised coordinates to pixels)."""
    hands = []
    for landmarks, handedness in zip(found.multi_hand_landmarks or [], found.multi_handedness or []):
        best = handedness.classification[0]
        hands.append({"landmarks": [[p.x * width, p.y * height] for p in landmarks.landmark],
                      "label": best.label, "score": best.score})
    palms = []
    for detection in found.palm_detections or []:
        box = detection.location_data.relative_bounding_box
        palms.append({"box": [box.xmin * width, box.ymin * height, (box.xmin + box.width) * width,
                              (box.ymin + box.height) * height],
                      "keypoints": [[p.x * width, p.y * height] for p in detection.location_data.relative_keypoints],
                      "score": detection.score[0]})
    regions = [{"cx": r.x_center * width, "cy": r.y_center * height, "width": r.width * width,
                "height": r.height * height, "rotation": r.rotation}
               for r in found.hand_rects_from_palm_detections or []]
    return {"hands": hands, "palms": palms, "regions": regions}


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(__doc__.split("\n\n")[1], file=sys.stderr)
        return 2
    with open(argv[0], encoding="utf-8") as file:
        jobs = json.load(file)
    with open(argv[1], "w", encoding="utf-8") as file:
        json.dump(record(jobs), file)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
