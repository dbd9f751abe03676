"""runtime/json_report.py: strict JSON reports and clear errors for unwritable paths."""

import json

import pytest

from runtime.errors import OutputError
from runtime.json_report import json_safe, write_json


def test_reports_are_strict_json_and_unwritable_paths_are_output_errors(tmp_path):
    assert json_safe({"a": [float("nan"), 1.0], "b": float("inf")}) == {"a": [None, 1.0], "b": None}
    write_json(tmp_path / "deep" / "r.json", {"x": 1, "y": [float("nan")]}, "the report")
    assert json.loads((tmp_path / "deep" / "r.json").read_text()) == {"x": 1, "y": [None]}
    (tmp_path / "file").write_text("")
    with pytest.raises(OutputError, match="cannot write the report: .*choose another path"):
        write_json(tmp_path / "file" / "r.json", {}, "the report")
