"""The docs point only at files that exist, and the README reads in five minutes (issue 32).

Every relative link and every project path in backticks in README.md, DESIGN.md,
CONTRIBUTING.md and docs/ names a file or directory of the repository (a path with a
placeholder, ``data/models/<model>.json``, or a pipeline output under ``data/`` or
``recordings/``, or the run state under ``.pipeline/``, is not checked: DVC and the commands make those).
"""

from __future__ import annotations

import re
import statistics
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = sorted(
    [ROOT / "README.md", ROOT / "DESIGN.md", *[ROOT / "CONTRIBUTING.md"] * (ROOT / "CONTRIBUTING.md").is_file()]
    + list((ROOT / "docs").rglob("*.md"))
)
# A path in backticks: one with a slash that names a file (an extension) or a directory (a
# trailing slash) or starts in one of the project's folders, or one of the project's files.
PROJECT_DIRS = ("pipeline/", "tests/", "docs/", "benchmarks/", ".ci/", "recordings/fixtures/")
PROJECT_FILES = ("params.yaml", "dvc.yaml", "dvc.lock", "ablations.yaml", "pyproject.toml", ".dvcignore")
EXTENSIONS = (".py", ".md", ".txt", ".yaml", ".yml", ".toml", ".json", ".sh", ".png", ".mcap")
OUTPUTS = ("data/", "recordings/", ".pipeline/")  # DVC's, a user's recordings, run state; the fixtures are checked
PLACEHOLDER = re.compile(r"[<>*{}…$]|\.\.\.")


def _links(text: str) -> list[str]:
    """Relative targets of markdown links and images, without their #fragment."""
    found = re.findall(r"\]\(([^)\s]+)\)", text)
    out = []
    for target in found:
        if re.match(r"[a-z][a-z0-9+.-]*:", target) or target.startswith("#"):
            continue  # a URL, an anchor in the same page
        out.append(target.split("#", 1)[0])
    return out


def _paths(text: str) -> list[str]:
    """Project paths written in backticks (``pipeline/registry.py``, ``docs/speed.md``)."""
    out = []
    for token in re.findall(r"`([^`\s]+)`", text):
        token = token.rstrip(".,;:)")
        if PLACEHOLDER.search(token):
            continue
        token = token.split("::", 1)[0]  # a test's node id
        if token.startswith(OUTPUTS) and not token.startswith("recordings/fixtures/"):
            continue
        if (
            token in PROJECT_FILES
            or token.startswith(PROJECT_DIRS)
            or (
                "/" in token
                and not token.startswith("/")
                and not re.match(r"[a-z][a-z0-9+.-]*://", token)
                and token.endswith((*EXTENSIONS, "/"))
            )
        ):
            out.append(token)
    return out


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_link_and_path_in_the_docs_exists(doc):
    text = doc.read_text()
    missing = [t for t in _links(text) if not (doc.parent / t).exists()]
    missing += [p for p in _paths(text) if not (ROOT / p).exists()]
    assert not missing, f"{doc.relative_to(ROOT)} names what is not in the repository: {missing}"


def test_the_path_check_can_fail():
    found = _paths("`pipeline/nowhere.py`, `data/models/<m>.json`, `seed/000.txt`, `sensor_msgs/msg/Image`")
    assert found == ["pipeline/nowhere.py", "seed/000.txt"]
    assert _links("[a](docs/x.md#y) [b](https://example.org) [c](#z)") == ["docs/x.md"]


def _sentences(markdown: str) -> list[str]:
    """The README's prose sentences: code blocks, tables, headings and link targets left out."""
    text = re.sub(r"```.*?```", " ", markdown, flags=re.S)
    lines = [line for line in text.splitlines() if line.strip() and not line.lstrip().startswith(("|", "#", "<", "!["))]
    prose = " ".join(lines)
    prose = re.sub(r"\]\([^)]*\)", "]", prose)  # keep a link's words, not its target
    prose = re.sub(r"`[^`]*`", "CODE", prose)
    parts = re.split(r"(?<=[.!?])\s+(?=[A-Z`(\[*])|\s+-\s+|^\s*[-*]\s+", prose)
    return [p for p in (s.strip(" -*") for s in parts) if len(p.split()) >= 3]


def test_the_readme_reads_in_five_minutes():
    readme = (ROOT / "README.md").read_text()
    lengths = [len(s.split()) for s in _sentences(readme)]
    assert len(readme.encode()) <= 8 * 1024, f"README.md is {len(readme.encode())} bytes"
    assert statistics.median(lengths) <= 20, f"median sentence {statistics.median(lengths)} words"
    assert max(lengths) <= 40, f"{sum(n > 40 for n in lengths)} sentences over 40 words, the longest {max(lengths)}"
