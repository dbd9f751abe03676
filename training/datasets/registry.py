"""``open_dataset(spec)``: one string names a dataset, so every CLI takes ``--data SPEC``.

Spec grammar: ``KIND:ARG[:ARG...]`` (arguments separated by ``:``; paths must not contain
``:``). In lists of specs (``open_mix``) a spec may end in ``@WEIGHT`` to weight it in a mix.

Kinds:

    labels:PATH                          a labels.json file or the folder holding one
                                         (data-engine output folders, ../shared/data/real_val)
    labels-by-source:PATH[:POWER[:views]]
                                         the same, each whole source (teacher source folder)
                                         drawn in proportion to its size ** POWER (default
                                         0.5), so one large source does not dominate a mix;
                                         ``views``: within a source, images with the back
                                         of a hand in view and the others drawn equally
    synth-crops:N[:SEED[:BG_DIR]]        N 256x256 landmark crops rendered on the fly by the
                                         data engine (training/synth/; seed 0 by default)
    synth-frames:N[:SEED[:BG_DIR]]       N 640x480 frames with 0-3 hands, likewise; with
                                         BG_DIR most backgrounds are crops of its real
                                         photos (the ``train`` split of backgrounds.py)
    backgrounds:DIR[:train|val|test|all] real photos without hands (detector negatives;
                                         default train; one in twenty each held out as val
                                         and as test)
    paste:LABELS:BG_DIR[:N[:SEED[:ROTATE]]]
                                         N frames (default 100000) of real labelled hands
                                         cut out and pasted onto BG_DIR photos at every scale;
                                         each turned by up to +-180 degrees with probability
                                         ROTATE (default 0)
    paste-scenes:LABELS:BG_DIR[:N[:SEED[:ROTATE]]]
                                         likewise, pasted beside the hands of LABELS' own
                                         photos of people (kept with their labels), at
                                         those hands' size: hands by faces and bodies
    rhd:ROOT[:training|evaluation]       RHD (default training)
    stb:ROOT[:train|test|all|SEQ,SEQ]    STB SK colour images (default all; test = B1)
    freihand:ROOT[:training|evaluation]  FreiHAND (default training)
    ganerated:ROOT                       GANeratedHands (every *_joint2D.txt under ROOT)
    youtube3d:ANNOTATIONS.json:IMAGE_ROOT:GROUPS.json[:SEED]
                                         YouTube3D as 256x256 crops (groups: youtube3d.py)
    coco:ANNOTATIONS.json:IMAGE_ROOT     COCO-WholeBody hands, OneHand10K, mmpose hand layouts

Examples: ``rhd:/data/RHD_published_v2:evaluation``, ``labels:../shared/data/real_val``,
``synth-crops:5000:1@0.7``.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Sequence

from training.datasets.base import HandDataset
from training.datasets.mix import ConcatDataset, MixedDataset


def _labels(path: str) -> HandDataset:
    from training.datasets.labels import LabelsDataset

    return LabelsDataset(path)


def _labels_by_source(path: str, power: str = "0.5", views: str = "") -> HandDataset:
    from training.datasets.labels import SourceBalancedLabels

    value = _number(power, "POWER", "a number in [0, 1]")
    if views not in ("", "views"):
        raise ValueError(f"the last field of labels-by-source must be 'views' (or nothing), got {views!r}")
    return SourceBalancedLabels(path, value, balance_views=views == "views")


def _synth(kind: str) -> Callable[..., HandDataset]:
    def make(count: str, seed: str = "0", background_dir: str = "") -> HandDataset:
        from training.datasets.synthetic import SyntheticDataset

        return SyntheticDataset(kind, _integer(count, "N"), _integer(seed, "SEED"),
                                background_dir=background_dir or None)

    return make


def _backgrounds(folder: str, split: str = "train") -> HandDataset:
    from training.datasets.backgrounds import BackgroundDataset

    return BackgroundDataset(folder, split)


def _rhd(root: str, split: str = "training") -> HandDataset:
    from training.datasets.rhd import RHDDataset

    return RHDDataset(root, split)


def _stb(root: str, sequences: str = "all") -> HandDataset:
    from training.datasets.stb import STBDataset

    return STBDataset(root, sequences)


def _freihand(root: str, split: str = "training") -> HandDataset:
    from training.datasets.freihand import FreiHANDDataset

    return FreiHANDDataset(root, split)


def _ganerated(root: str) -> HandDataset:
    from training.datasets.ganerated import GANeratedDataset

    return GANeratedDataset(root)


def _youtube3d(annotations: str, image_root: str, groups: str, seed: str = "0") -> HandDataset:
    from training.datasets.youtube3d import YouTube3DDataset, YouTubeCropConfig

    return YouTube3DDataset(annotations, image_root, groups, YouTubeCropConfig(seed=_integer(seed, "SEED")))


def _coco(annotations: str, image_root: str) -> HandDataset:
    from training.datasets.coco import CocoHandDataset

    return CocoHandDataset(annotations, image_root)


def _pasted(scenes: bool) -> Callable[..., HandDataset]:
    """The factory of ``paste:`` (onto hand-free photos) or ``paste-scenes:`` (beside the hands
    of the labels' own photos of people)."""

    def make(labels: str, background_dir: str, count: str = "100000", seed: str = "0", rotate: str = "0") -> HandDataset:
        from training.datasets.paste import PasteDataset, ScenePasteDataset

        kind = ScenePasteDataset if scenes else PasteDataset
        return kind(labels, background_dir, _integer(count, "N"), _integer(seed, "SEED"),
                    _number(rotate, "ROTATE", "a probability in [0, 1]"))

    return make


KINDS: dict[str, tuple[Callable[..., HandDataset], str]] = {
    "labels": (_labels, "labels:PATH"),
    "labels-by-source": (_labels_by_source, "labels-by-source:PATH[:POWER[:views]]"),
    "synth-crops": (_synth("crops"), "synth-crops:N[:SEED[:BG_DIR]]"),
    "synth-frames": (_synth("frames"), "synth-frames:N[:SEED[:BG_DIR]]"),
    "backgrounds": (_backgrounds, "backgrounds:DIR[:train|val|test|all]"),
    "paste": (_pasted(scenes=False), "paste:LABELS:BG_DIR[:N[:SEED[:ROTATE]]]"),
    "paste-scenes": (_pasted(scenes=True), "paste-scenes:LABELS:BG_DIR[:N[:SEED[:ROTATE]]]"),
    "rhd": (_rhd, "rhd:ROOT[:training|evaluation]"),
    "stb": (_stb, "stb:ROOT[:train|test|all|SEQ,SEQ...]"),
    "freihand": (_freihand, "freihand:ROOT[:training|evaluation]"),
    "ganerated": (_ganerated, "ganerated:ROOT"),
    "youtube3d": (_youtube3d, "youtube3d:ANNOTATIONS.json:IMAGE_ROOT:GROUPS.json[:SEED]"),
    "coco": (_coco, "coco:ANNOTATIONS.json:IMAGE_ROOT"),
}


def _number(text: str, what: str, must_be: str) -> float:
    """The float a spec field holds; ValueError "WHAT must be MUST_BE, got 'TEXT'" when it holds none."""
    try:
        return float(text)
    except ValueError:
        raise ValueError(f"{what} must be {must_be}, got {text!r}") from None


def _integer(text: str, what: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise ValueError(f"{what} must be an integer, got {text!r}") from None
    if value < 0:
        raise ValueError(f"{what} must be >= 0, got {value}")
    return value


def open_dataset(spec: str) -> HandDataset:
    """The dataset a spec names (grammar in the module docstring).

    Raises ValueError for a malformed spec or annotation, FileNotFoundError for missing files.
    """
    kind, sep, rest = spec.partition(":")
    if kind not in KINDS or not sep or not rest:
        usages = "\n  ".join(usage for _, usage in KINDS.values())
        raise ValueError(f"cannot parse dataset spec {spec!r}; use one of:\n  {usages}")
    factory, usage = KINDS[kind]
    args = rest.split(":")
    try:
        inspect.signature(factory).bind(*args)
    except TypeError:
        raise ValueError(f"dataset spec {spec!r} has {len(args)} argument(s); usage: {usage}") from None
    return factory(*args)


def split_weight(spec: str) -> tuple[str, float]:
    """``SPEC@WEIGHT`` -> (SPEC, WEIGHT); a spec without a numeric ``@`` suffix has weight 1."""
    head, sep, tail = spec.rpartition("@")
    if sep:
        try:
            weight = float(tail)
        except ValueError:
            return spec, 1.0
        if weight < 0:
            raise ValueError(f"weight of {head!r} must be >= 0, got {weight}")
        return head, weight
    return spec, 1.0


def open_concat(specs: Sequence[str]) -> HandDataset:
    """Every sample of every spec, each once, in order (validation sets): the dataset
    itself for one spec, else a ConcatDataset. ``@WEIGHT`` suffixes are not allowed."""
    if not specs:
        raise ValueError("no dataset given: pass at least one --val-data SPEC")
    weighted = [spec for spec in specs if split_weight(spec)[0] != spec]
    if weighted:
        raise ValueError(f"validation data is read whole, without weights: drop the @WEIGHT of {', '.join(weighted)}")
    datasets = [open_dataset(spec) for spec in specs]
    return datasets[0] if len(datasets) == 1 else ConcatDataset(datasets)


def open_mix(specs: Sequence[str], length: int | None = None, seed: int = 0) -> HandDataset:
    """One dataset from several specs: the dataset itself for one spec, else a MixedDataset by weights."""
    if not specs:
        raise ValueError("no dataset given: pass at least one --data SPEC")
    parsed = [split_weight(spec) for spec in specs]
    datasets = [open_dataset(spec) for spec, _ in parsed]
    if len(datasets) == 1 and length is None:
        return datasets[0]
    return MixedDataset(datasets, [w for _, w in parsed], length=length, seed=seed)
