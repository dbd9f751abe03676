"""The landmark cache the gesture classifiers learn from: for every still of a source, the
teacher's hand (the official MediaPipe peer, two passes, with handedness, and a second
look inside a border at stills it was not sure of: training/distill/teacher.py) and
FastHand's hand (runtime/pipeline.py HandPipeline on the shipped exports, detector on the frame, as a user runs it), one file per source. Where the
teacher found a hand, FastHand's is the one of its hands that lies on the teacher's (a
label made for one hand of an image must not be scored on another), none when no hand of
FastHand's does (match_teacher).

    cache = extract_source(Path("../shared/data/real_unlabelled/ardamavi__..."), extractor)
    save_cache(cache, Path("data/gestures/landmarks"))      # -> .../ardamavi__....npz

The teacher's hands can also come from a distilled dataset (``make distill``,
data/distilled/*/labels.json: the same teacher and passes, confident images only), which
saves running it again: distilled_stills and teacher_from_labels, then add_fasthand runs
FastHand alone.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
from tqdm import tqdm

from runtime.errors import InputError, SourceError
from runtime.keypoints import NUM_KEYPOINTS
from runtime.pipeline import HandPipeline
from runtime.sources import read_image
from training.distill.confidence import ConfidenceConfig, hand_problem
from training.distill.teacher import PeerTeacher, TeacherHand, best_hand
from training.labels_json import iter_records
from training.media import IMAGE, find_media

LANDMARKS_DIR = Path("data/gestures/landmarks")
MAKE_TARGET = "make gesture-landmarks"
FASTHAND_HANDS = 2
"""Hands FastHand looks for per still, among which the teacher's is matched."""
MATCH_LIMIT = 0.5
"""FastHand's hand is the teacher's when their landmarks lie within this share of the
teacher's hand size (mean point distance over the larger side of its landmark box); other
hands lie one or more hand sizes away, the same hand a few hundredths."""


@dataclass
class SourceLandmarks:
    """One hand per image of one source, from both pipelines (NaN where one found none).

    source: the source folder's name; files: (N,) str paths below it; teacher: (N, 21, 2)
    float32 frame pixels; teacher_handedness: (N,) str "Left", "Right" or "" (unknown);
    teacher_presence: (N,) float32; fasthand: (N, 21, 3) float32 [x, y, confidence];
    fasthand_score: (N,) float32 detector score; fasthand_run: False where FastHand was not
    run on this source (its hands are all missing then, not missed).
    """

    source: str
    files: np.ndarray
    teacher: np.ndarray
    teacher_handedness: np.ndarray
    teacher_presence: np.ndarray
    fasthand: np.ndarray
    fasthand_score: np.ndarray
    fasthand_run: bool = True

    def __len__(self) -> int:
        return len(self.files)


def no_hand(columns: int) -> np.ndarray:
    """(21, columns) float32 NaN: no hand found."""
    return np.full((NUM_KEYPOINTS, columns), np.nan, np.float32)


class LandmarkExtractor:
    """Both pipelines on single stills: teacher (PeerTeacher) and FastHand (HandPipeline,
    no tracking, up to FASTHAND_HANDS hands), on the CPU."""

    def __init__(self, exports: str = "exports", peer_models: str = "peer_models") -> None:
        self.teacher = PeerTeacher(peer_models, max_hands=1)
        self.fasthand = fasthand_pipeline(exports)

    def image_hands(self, image: np.ndarray) -> tuple[tuple, tuple]:
        """((teacher (21, 2), handedness str, presence), (fasthand (21, 3), score)) of one BGR
        image, NaN arrays where a pipeline finds no hand."""
        teacher = (no_hand(2), "", np.nan)
        height, width = image.shape[:2]
        found, _ = self.teacher.label_still(image, lambda hands: confident_best(hands, width, height))
        best = best_hand(found)
        if best is not None:
            teacher = (best.keypoints, best.handedness.label if best.handedness else "", best.presence)
        return teacher, fasthand_hand(self.fasthand, image, teacher[0])


def confident_best(hands: list[TeacherHand], width: int, height: int) -> bool:
    """Whether the teacher's best hand (highest presence) in a width x height still is a
    confident label by the distillation's rules (confidence.py, default thresholds)."""
    best = best_hand(hands)
    return best is not None and hand_problem(best, width, height, ConfidenceConfig()) is None


def fasthand_pipeline(exports: str) -> HandPipeline:
    """FastHand on single stills (no tracking), up to FASTHAND_HANDS hands."""
    return HandPipeline(exports, tracking=False, max_hands=FASTHAND_HANDS)


def match_teacher(candidates: list[np.ndarray], teacher: np.ndarray) -> int | None:
    """Index of the candidate (each (21, 2+) pixels) nearest the teacher's hand (21, 2), or
    None when none lies within MATCH_LIMIT of its size."""
    size = max(float(np.ptp(teacher, axis=0).max()), 1e-6)
    distances = [float(np.linalg.norm(hand[:, :2] - teacher, axis=1).mean()) / size for hand in candidates]
    nearest = int(np.argmin(distances)) if distances else None
    return nearest if nearest is not None and distances[nearest] <= MATCH_LIMIT else None


def fasthand_hand(pipeline: HandPipeline, image: np.ndarray, teacher: np.ndarray) -> tuple[np.ndarray, float]:
    """(landmarks (21, 3), detector score) of FastHand's hand in one BGR still: the one on
    the teacher's hand teacher (21, 2) (match_teacher), or the best-scored one where the
    teacher's is NaN (found none); NaN arrays when there is no such hand."""
    pipeline.reset()
    hands = pipeline.process(image).hands
    if np.isfinite(teacher).all():
        index = match_teacher([hand.landmarks for hand in hands], teacher)
        chosen = hands[index] if index is not None else None
    else:
        chosen = max(hands, key=lambda hand: hand.score, default=None)
    return (chosen.landmarks, chosen.score) if chosen is not None else (no_hand(3), np.nan)


ROBOFLOW_COPY = ".rf."
"""Roboflow exports name each augmented copy of a photo <photo>_jpg.rf.<hash>.jpg."""


def original_photo(name: str) -> str:
    """The photo a file name was made from: the part before ".rf." (Roboflow copies), else the name."""
    return name.split(ROBOFLOW_COPY)[0]


def extract_source(folder: Path, extractor: LandmarkExtractor) -> SourceLandmarks:
    """Both pipelines' hands on every still under folder (sorted paths; undecodable files
    skipped; of Roboflow's augmented copies of one photo only the first, in path order)."""
    stills, photos = [], set()
    for media in find_media(folder):
        photo = original_photo(str(media.path.relative_to(folder)))
        if media.kind == IMAGE and photo not in photos:
            photos.add(photo)
            stills.append(media)
    if not stills:
        raise InputError(f"{folder} holds no still images to extract landmarks from")
    rows = []
    for media in tqdm(stills, desc=folder.name, unit="image", mininterval=30):
        try:
            image = read_image(media.path)
        except SourceError:
            continue
        rows.append((str(media.path.relative_to(folder)), *extractor.image_hands(image)))
    return SourceLandmarks(
        source=folder.name, files=np.array([r[0] for r in rows]),
        teacher=np.stack([r[1][0] for r in rows]).astype(np.float32),
        teacher_handedness=np.array([r[1][1] for r in rows]),
        teacher_presence=np.array([r[1][2] for r in rows], dtype=np.float32),
        fasthand=np.stack([r[2][0] for r in rows]).astype(np.float32),
        fasthand_score=np.array([r[2][1] for r in rows], dtype=np.float32))


TEACHER_PREFIX = "teacher:"


def distilled_stills(label_folders: list[Path]) -> dict[str, dict[str, tuple[str, object]]]:
    """{source: {photo: (file, HandAnnotation)}} of the stills in distilled datasets
    (labels.json folders). A hand's "source" names its file, e.g.
    "teacher:mediapipe:<source>/<path>"; video frames are skipped; of several hands in an
    image the largest (landmark box) is kept, of Roboflow copies of a photo the first."""
    found: dict[str, dict[str, tuple[str, object]]] = {}
    for folder in label_folders:
        for record in iter_records(folder):
            where = record.source.split(":", 2)[-1] if record.source.startswith(TEACHER_PREFIX) else ""
            if "#" in where or "/" not in where or not record.hands:
                continue
            source, file = where.split("/", 1)
            hand = max(record.hands, key=lambda h: float(np.prod(np.ptp(h.keypoints, axis=0))))
            found.setdefault(source, {}).setdefault(original_photo(file), (file, hand))
    return found


def teacher_from_labels(stills: dict[str, dict[str, tuple[str, object]]], source: str,
                        label_folders: list[Path]) -> SourceLandmarks:
    """The teacher's hands of one source's stills (distilled_stills of label_folders), FastHand's left NaN."""
    if source not in stills:
        raise InputError(f"no teacher labels of {source} in {', '.join(map(str, label_folders))}; run `make distill`")
    rows = [stills[source][photo] for photo in sorted(stills[source])]
    count = len(rows)
    return SourceLandmarks(
        source=source, files=np.array([file for file, _ in rows]),
        teacher=np.stack([hand.keypoints for _, hand in rows]).astype(np.float32),
        teacher_handedness=np.array([{"left": "Left", "right": "Right"}.get(hand.handedness, "") for _, hand in rows]),
        teacher_presence=np.full(count, np.nan, np.float32),
        fasthand=np.full((count, NUM_KEYPOINTS, 3), np.nan, np.float32),
        fasthand_score=np.full(count, np.nan, np.float32), fasthand_run=False)


def add_fasthand(cache: SourceLandmarks, folder: Path, pipeline: HandPipeline) -> SourceLandmarks:
    """cache with FastHand's hand of each of its files (under folder, the source's folder;
    fasthand_hand: the one on the teacher's hand) filled in."""
    for row, file in enumerate(tqdm(cache.files, desc=f"{cache.source} (FastHand)", unit="image", mininterval=30)):
        cache.fasthand[row], cache.fasthand_score[row] = fasthand_hand(pipeline, read_image(folder / str(file)),
                                                                       cache.teacher[row])
    cache.fasthand_run = True
    return cache


def cache_path(folder: Path, source: str) -> Path:
    """The cache file of one source in folder."""
    return folder / f"{source}.npz"


def save_cache(cache: SourceLandmarks, folder: Path) -> Path:
    """Write cache to folder/<source>.npz (written whole, then renamed); returns the path."""
    folder.mkdir(parents=True, exist_ok=True)
    path = cache_path(folder, cache.source)
    partial = path.with_suffix(".partial.npz")
    np.savez_compressed(partial, **{f.name: np.asarray(getattr(cache, f.name)) for f in fields(cache)})
    partial.replace(path)
    return path


def load_cache(folder: Path, source: str) -> SourceLandmarks:
    """The cached landmarks of one source; InputError naming the make target when missing."""
    path = cache_path(folder, source)
    if not path.is_file():
        raise InputError(f"{path}: no cached landmarks for {source}; run `{MAKE_TARGET}` first")
    with np.load(path) as data:
        values = {f.name: data[f.name] for f in fields(SourceLandmarks)}
    values["source"], values["fasthand_run"] = str(values["source"]), bool(values["fasthand_run"])
    return SourceLandmarks(**values)
