"""runtime/options.py: one vocabulary for every command line, with the older spellings as aliases."""

import argparse

import pytest

from runtime import options


def parser(*adders):
    built = argparse.ArgumentParser()
    for add in adders:
        add(built)
    return built


def test_defaults_are_the_same_everywhere():
    args = parser(options.add_model, options.add_folders, options.add_provider, options.add_detection).parse_args([])
    assert (args.model, args.exports, args.peer_models, args.provider) == ("fasthand", "exports", "peer_models", "cpu")
    assert args.max_hands == 2 and args.detection_threshold is None and args.tracking_confidence is None
    assert args.follow_confidence is None
    assert args.tracking and not args.allow_fallback and not args.fp16


@pytest.mark.parametrize("flag", ["--detection-threshold", "--threshold", "--fasthand-threshold", "--score-threshold"])
def test_every_spelling_of_the_detection_threshold_sets_one_value(flag):
    assert parser(options.add_detection).parse_args([flag, "0.3"]).detection_threshold == 0.3


def test_tracking_is_switched_off_by_either_spelling():
    built = parser(options.add_detection)
    assert not built.parse_args(["--no-tracking"]).tracking
    assert not built.parse_args(["--detect-every-frame"]).tracking


def test_several_models_and_the_compare_alias():
    built = argparse.ArgumentParser()
    options.add_models(built, None, aliases=("--compare",))
    assert built.parse_args([]).models is None
    assert built.parse_args(["--compare", "fasthand, mediapipe"]).models == ["fasthand", "mediapipe"]


@pytest.mark.parametrize("argv", [["--detection-threshold", "1.5"], ["--detection-threshold", "high"],
                                  ["--max-hands", "0"], ["--tracking-confidence", "-0.1"]])
def test_bad_values_are_argument_errors(argv, capsys):
    with pytest.raises(SystemExit) as stop:
        parser(options.add_detection).parse_args(argv)
    assert stop.value.code == 2 and argv[0] in capsys.readouterr().err


def test_threads_are_offered_where_asked_and_must_not_be_negative(capsys):
    assert not hasattr(parser(options.add_provider).parse_args([]), "threads")
    built = argparse.ArgumentParser()
    options.add_provider(built, engine=True)
    assert built.parse_args([]).threads == 0 and built.parse_args(["--threads", "1"]).threads == 1
    assert not built.parse_args([]).spin and built.parse_args(["--spin"]).spin
    with pytest.raises(SystemExit):
        built.parse_args(["--threads", "-1"])
    assert "--threads" in capsys.readouterr().err


@pytest.mark.parametrize("text", ["fasthand,openpose", "fasthand,fasthand", ","])
def test_model_lists_must_name_distinct_known_pipelines(text):
    with pytest.raises(argparse.ArgumentTypeError):
        options.model_list(text)
