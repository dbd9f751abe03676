"""The project's documentation links only to files that exist, and cites its own design document."""

import os
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCUMENTS = sorted([ROOT / "README.md", *(ROOT / "docs").glob("*.md"), ROOT / "runtime" / "README.md",
                    ROOT / "runtime" / "peer" / "README.md", ROOT / "training" / "synth" / "README.md",
                    ROOT / "models" / "weights" / "README.md"])
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")
FENCED_CODE = re.compile(r"^```.*?^```", re.MULTILINE | re.DOTALL)
EXTERNAL = ("http://", "https://", "mailto:")
GENERATED = {".git", ".venv", "__pycache__", ".pytest_cache", "build", "out", "exports", "runs", "data",
             "peer_models"}
"""Folders of generated or fetched files (.gitignore), never searched for citations."""
TEXT_SUFFIXES = {".py", ".md", ".toml", ".txt", ".cfg", ".yml", ".yaml", ".json", ".sh", ""}
RETIRED_DESIGN_NAME = "DESIGN" + ".md"
"""The design document's old name (spelt in two parts so that this file does not cite it)."""


def relative_links(document: Path) -> list[str]:
    """The relative link targets of a markdown file (outside fenced code), anchors dropped."""
    text = FENCED_CODE.sub("", document.read_text(encoding="utf-8"))
    targets = [target.split("#", 1)[0] for target in LINK.findall(text)]
    return [target for target in targets if target and not target.startswith(EXTERNAL)]


def repository_text_files() -> list[Path]:
    """Every text file of the repository outside generated folders."""
    files = []
    for folder, subfolders, names in os.walk(ROOT):
        subfolders[:] = [name for name in subfolders if name not in GENERATED]
        files += [Path(folder) / name for name in names if Path(name).suffix in TEXT_SUFFIXES]
    return files


def test_the_documents_exist_and_link_the_design_document():
    assert all(document.is_file() for document in DOCUMENTS)
    assert "docs/design.md" in relative_links(ROOT / "README.md")


@pytest.mark.parametrize("document", DOCUMENTS, ids=lambda path: str(path.relative_to(ROOT)))
def test_every_relative_link_names_a_file_of_the_repository(document):
    broken = []
    for target in relative_links(document):
        path = (document.parent / target).resolve()
        if not path.exists() or not path.is_relative_to(ROOT):
            broken.append(target)
    assert not broken, f"{document.relative_to(ROOT)} links to missing or outside files: {broken}"


def test_no_file_cites_the_retired_design_document_name():
    citing = []
    for path in repository_text_files():
        try:
            text = path.read_text(encoding="utf-8")
        except (UnicodeDecodeError, OSError):
            continue
        if RETIRED_DESIGN_NAME in text:
            citing.append(str(path.relative_to(ROOT)))
    assert not citing, f"cite {RETIRED_DESIGN_NAME}, which is docs/design.md now: {citing}"
