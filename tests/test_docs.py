"""The documentation stays true: every ```python block in README.md and
docs/*.md runs, the README stays a short user's guide, and no link leaves
the repository.

A block runs in a fresh namespace with the repository root as working
directory.  A fence written ```python no-run is not run (for snippets that
need a trained run, take over a minute, or show a fragment).  Blocks that
drive the robot or the memory are marked `slow`.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import NamedTuple

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
README_MAX_BYTES = 10_000
#: Words that make a block slow: it runs a scenario, loads the network or builds the robot.
SLOW_WORDS = ("run_scenario", "EpisodicMemory", "RobotController")
#: `bt_exec.<name>` the docs already use while the refactor that exports them
#: (`bt_exec.api`) is in flight: a block using one that is missing is skipped,
#: not failed.  Once they all exist this has no effect; then delete it.
PENDING_API = ("run_scenario", "Scenario", "load_scenario", "World", "Behaviour", "Report")
#: Pages the other half of the docs work writes; their links are checked
#: only once they exist.
PENDING_PAGES = (ROOT / "docs" / "architecture.md", ROOT / "docs" / "extending.md")

_FENCE = re.compile(r"^(?P<indent> {0,3})(?P<fence>`{3,}|~{3,})(?P<info>.*)$")


def doc_files() -> list[Path]:
    return [README, *sorted((ROOT / "docs").glob("*.md"))]


class Block(NamedTuple):
    path: Path
    line: int  # 1-based line of the block's first code line
    info: str  # the fence's info string, e.g. "python" or "python no-run"
    code: str


def blocks(path: Path) -> list[Block]:
    """Every fenced block of a markdown file, with its info string."""
    out: list[Block] = []
    lines = path.read_text(encoding="utf-8").splitlines()
    i = 0
    while i < len(lines):
        m = _FENCE.match(lines[i])
        if m is None:
            i += 1
            continue
        fence, indent, info = m.group("fence"), len(m.group("indent")), m.group("info").strip()
        body: list[str] = []
        j = i + 1
        while j < len(lines):
            close = _FENCE.match(lines[j])
            if close is not None and close.group("fence")[0] == fence[0] and \
                    len(close.group("fence")) >= len(fence) and not close.group("info").strip():
                break
            body.append(re.sub(f"^ {{0,{indent}}}", "", lines[j]))  # drop the fence's own indent
            j += 1
        out.append(Block(path, i + 2, info, "\n".join(body) + "\n"))
        i = j + 1
    return out


def python_blocks() -> list[Block]:
    return [b for p in doc_files() for b in blocks(p)
            if b.info.split()[:1] == ["python"] and "no-run" not in b.info.split()[1:]]


def _param(b: Block) -> object:
    marks = [pytest.mark.slow] if any(w in b.code for w in SLOW_WORDS) else []
    return pytest.param(b, marks=marks, id=f"{b.path.relative_to(ROOT).as_posix()}:{b.line}")


@pytest.mark.parametrize("block", [_param(b) for b in python_blocks()])
def test_python_block_runs(block: Block, monkeypatch: pytest.MonkeyPatch) -> None:
    import bt_exec

    used = set(re.findall(r"\bbt_exec\.([A-Za-z_]\w*)", block.code))
    for names in re.findall(r"^\s*from\s+bt_exec\s+import\s+\(?([\w\s,]+)\)?", block.code, re.M):
        used |= {n.strip() for n in names.split(",") if n.strip()}
    missing = sorted(n for n in used if n in PENDING_API and not hasattr(bt_exec, n))
    if missing:
        pytest.skip(f"bt_exec does not export {', '.join(missing)} yet")
    monkeypatch.chdir(ROOT)
    # pad with blank lines so a traceback's line numbers are the markdown file's
    source = "\n" * (block.line - 1) + block.code
    code = compile(source, str(block.path.relative_to(ROOT)), "exec")
    exec(code, {"__name__": "__docs__"})


def test_the_docs_have_runnable_examples() -> None:
    found = python_blocks()
    assert any(b.path == README for b in found), "the README's Python API example is not a ```python block"
    assert len(found) >= 5


def test_readme_is_short() -> None:
    size = len(README.read_bytes())
    assert size < README_MAX_BYTES, f"README.md is {size} bytes; keep it a user's guide under {README_MAX_BYTES}"


# -- links ------------------------------------------------------------------

_INLINE_LINK = re.compile(r"!?\[(?:[^\[\]]|\[[^\]]*\])*\]\(\s*<?([^)\s>]*)>?(?:\s+[\"'(][^)]*)?\)")
_REF_DEF = re.compile(r"^\s{0,3}\[[^\]]+\]:\s*<?(\S+?)>?(?:\s+.*)?$", re.M)
_HTML_LINK = re.compile(r"<(?:a|img|source)\b[^>]*?\b(?:href|src)\s*=\s*[\"']([^\"']+)[\"']", re.I)
_AUTOLINK = re.compile(r"<([a-z][a-z0-9+.-]*:[^>\s]*)>", re.I)
_URL = re.compile(r"\b(?:https?|ftp)://", re.I)
_SCHEME = re.compile(r"^[a-z][a-z0-9+.-]*:", re.I)


def _prose(path: Path) -> str:
    """The file without its fenced blocks and inline code: what renders as text."""
    lines = path.read_text(encoding="utf-8").splitlines()
    fenced = {n for b in blocks(path) for n in range(b.line - 2, b.line + b.code.count("\n"))}
    text = "\n".join("" if i in fenced else line for i, line in enumerate(lines))
    return re.sub(r"(`+)(?:(?!\1).)+?\1", "", text, flags=re.S)


def links(path: Path) -> list[str]:
    text = _prose(path)
    return [*_INLINE_LINK.findall(text), *_REF_DEF.findall(text), *_HTML_LINK.findall(text),
            *_AUTOLINK.findall(text)]


def _slug(heading: str) -> str:
    """GitHub's anchor for a heading."""
    text = re.sub(r"[`*_]|!?\[([^\]]*)\]\([^)]*\)", r"\1", heading.strip().lower())
    return re.sub(r"\s", "-", re.sub(r"[^\w\- ]", "", text))


def anchors(path: Path) -> set[str]:
    seen: dict[str, int] = {}
    out: set[str] = set()
    for m in re.finditer(r"^#{1,6}\s+(.+?)\s*#*\s*$", _prose(path), re.M):
        slug = _slug(m.group(1))
        n = seen.get(slug, 0)
        seen[slug] = n + 1
        out.add(slug if n == 0 else f"{slug}-{n}")
    return out


@pytest.mark.parametrize("path", doc_files(), ids=lambda p: p.relative_to(ROOT).as_posix())
def test_links_stay_in_the_repository(path: Path) -> None:
    problems: list[str] = []
    for url in _URL.findall(_prose(path)):
        problems.append(f"a web address ({url}...) in the text: name it, do not link it")
    for target in links(path):
        if not target:
            problems.append("an empty link target")
            continue
        if _SCHEME.match(target) or target.startswith("//"):
            problems.append(f"{target}: points outside the repository")
            continue
        file_part, _, fragment = target.partition("#")
        file_part = file_part.split("?")[0]
        if file_part.startswith("/"):
            problems.append(f"{target}: an absolute path; use a path relative to {path.name}")
            continue
        dest = (path.parent / file_part).resolve() if file_part else path
        if not dest.is_relative_to(ROOT):
            problems.append(f"{target}: leaves the repository")
            continue
        if not dest.exists():
            # architecture.md and extending.md are written separately; until
            # they land, a link to them is not an error.
            if dest in PENDING_PAGES:
                continue
            problems.append(f"{target}: {dest.relative_to(ROOT)} does not exist")
            continue
        if fragment and dest.suffix == ".md" and fragment not in anchors(dest):
            problems.append(f"{target}: no heading '#{fragment}' in {dest.relative_to(ROOT)}")
    assert not problems, f"{path.relative_to(ROOT)}:\n  " + "\n  ".join(problems)


@pytest.mark.parametrize("path", doc_files(), ids=lambda p: p.relative_to(ROOT).as_posix())
def test_no_reference_outside_the_repository(path: Path) -> None:
    # users of the repository have nothing beside it, not even in code spans
    assert "../shared" not in path.read_text(encoding="utf-8")


def test_the_index_lists_every_page() -> None:
    index = ROOT / "docs" / "index.md"
    listed = {(index.parent / t.partition("#")[0]).resolve() for t in links(index)}
    pages = set((ROOT / "docs").glob("*.md")) | set(PENDING_PAGES)
    unlisted = sorted(p.name for p in pages - {index} if p.resolve() not in listed)
    assert not unlisted, f"docs/index.md does not link {', '.join(unlisted)}"
