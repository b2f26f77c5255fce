"""The repository explains itself: no reference to files outside it, and every citation of
docs/spec-notes.md names a section that exists there.

Scanned: every text file of the repository (``git ls-files``, tracked and untracked but not ignored;
a plain directory walk without git), except CHANGELOG.md (history, left as written) and this file
(it spells the forbidden strings).
"""

from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SPEC_NOTES = REPO / "docs" / "spec-notes.md"
THIS_FILE = Path(__file__).resolve().relative_to(REPO).as_posix()

#: Not scanned: the project's history, and this file.
EXEMPT = {"CHANGELOG.md", THIS_FILE}

#: The folder of working notes beside the repository (spelled in two parts so that this file itself
#: does not name it to a plain text search).
_NOTES_DIR = "../" + "shared"

#: What a file may not mention: the working notes outside the repository and machine paths.
FORBIDDEN = {
    _NOTES_DIR: re.compile(re.escape(_NOTES_DIR)),
    "SPEC.md": re.compile(re.escape("SPEC.md")),
    "SPEC §n": re.compile(r"\bSPEC\s*§"),
    "/root/": re.compile(re.escape("/root/")),
    "/work/": re.compile(re.escape("/work/")),
}

TEXT_SUFFIXES = {".py", ".md", ".toml", ".js", ".html", ".css", ".txt", ".json", ".cfg", ".ini", ".yml", ".yaml",
                 ".sh", ".rst", ".csv", ".typed", ""}
SKIP_DIRS = {".git", "__pycache__", ".pytest_cache", ".ruff_cache", ".hypothesis", ".venv", "venv", "node_modules",
             "runs", "build", "dist"}

#: A citation: "spec-notes §6", "spec-notes.md §6–§7", "docs/spec-notes.md §4.2, §5".
CITATION = re.compile(r"spec-notes(?:\.md)?\)?,?\s+((?:§\d+(?:\.\d+)*)(?:\s*(?:[–,/-]|and)\s*§\d+(?:\.\d+)*)*)")
SECTION_NUMBER = re.compile(r"§(\d+(?:\.\d+)*)")
HEADING = re.compile(r"^#{1,6}\s+§(\d+(?:\.\d+)*)\s", re.MULTILINE)


def repository_files() -> list[str]:
    """Repository-relative paths of the files to scan (POSIX separators)."""
    try:
        out = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard", "-z"], cwd=REPO,
                             capture_output=True, check=True, timeout=60).stdout
        names = [n for n in out.decode("utf-8").split("\0") if n]
    except (OSError, subprocess.SubprocessError):
        names = []
        for root, dirs, files in os.walk(REPO):
            dirs[:] = [d for d in dirs if d not in SKIP_DIRS and not d.endswith(".egg-info")]
            names += [(Path(root) / f).relative_to(REPO).as_posix() for f in files]
    return sorted(n for n in names if (REPO / n).is_file())


def text_of(name: str) -> str | None:
    """The file's text, or ``None`` for a binary file."""
    path = REPO / name
    if path.suffix.lower() not in TEXT_SUFFIXES:
        return None
    data = path.read_bytes()
    if b"\0" in data:
        return None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        return None


def offences(name: str) -> list[str]:
    """``"path:line: mentions X"`` for every forbidden string in a file."""
    text = text_of(name)
    if text is None:
        return []
    found = []
    for number, line in enumerate(text.splitlines(), start=1):
        for label, pattern in FORBIDDEN.items():
            if pattern.search(line):
                found.append(f"{name}:{number}: mentions {label!r}: {line.strip()[:100]}")
    return found


def spec_notes_sections() -> set[str]:
    """Section numbers of the headings of docs/spec-notes.md ("## §4.2 Landing ..." gives "4.2")."""
    return set(HEADING.findall(SPEC_NOTES.read_text(encoding="utf-8")))


def citations(name: str) -> list[tuple[int, str]]:
    """``(line, section)`` for every "spec-notes §N" citation in a file."""
    text = text_of(name)
    if text is None:
        return []
    found = []
    for number, line in enumerate(text.splitlines(), start=1):
        for match in CITATION.finditer(line):
            found += [(number, s) for s in SECTION_NUMBER.findall(match.group(1))]
    return found


def test_the_scan_sees_the_repository():
    """The scan is not vacuous: it reads the package, the tests and the docs."""
    names = set(repository_files())
    assert {"morphwalk/simulator.py", "docs/spec-notes.md", "README.md", "pyproject.toml"} <= names
    assert THIS_FILE in names
    assert all(text_of(n) is not None for n in ("morphwalk/simulator.py", "docs/spec-notes.md"))


def test_no_file_refers_outside_the_repository():
    """No file cites the working notes outside the repository or a machine-specific path."""
    found = [o for name in repository_files() if name not in EXEMPT for o in offences(name)]
    assert found == [], "\n".join(found)


def test_spec_notes_has_the_numbered_sections():
    """§1–§10 of docs/spec-notes.md exist (the code cites them), with §4.1 and §4.2."""
    sections = spec_notes_sections()
    missing = [s for s in [str(n) for n in range(1, 11)] + ["4.1", "4.2"] if s not in sections]
    assert missing == [], f"docs/spec-notes.md has no heading for §{', §'.join(missing)}"


def test_citations_name_existing_sections():
    """Every "spec-notes §N" in the repository names a heading of docs/spec-notes.md."""
    sections = spec_notes_sections()
    found = [(name, line, s) for name in repository_files() if name not in EXEMPT for line, s in citations(name)]
    assert len(found) >= 20, f"only {len(found)} citations found: is the pattern still right?"
    bad = [f"{name}:{line}: spec-notes §{s}" for name, line, s in found if s not in sections]
    assert bad == [], "no such section in docs/spec-notes.md:\n" + "\n".join(bad)


@pytest.mark.parametrize("text, expected", [
    ("(spec-notes §6)", ["6"]),
    ("see docs/spec-notes.md §6–§7.", ["6", "7"]),
    ("docs/spec-notes.md §4.2, §5 and §10", ["4.2", "5", "10"]),
    ("docs/spec-notes.md, \"Stepping reflex\"", []),
])
def test_citation_pattern(text, expected):
    """The citation pattern reads single sections, ranges and lists."""
    found = [SECTION_NUMBER.findall(m.group(1)) for m in CITATION.finditer(text)]
    assert [s for group in found for s in group] == expected
