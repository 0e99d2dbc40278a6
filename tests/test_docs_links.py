"""Every relative link in README.md and docs/*.md points at a path that exists in the repository.

Links are Markdown links and images (``[text](path)``, ``![alt](path)``), reference definitions
(``[id]: path``) and HTML ``href``/``src`` attributes, outside code; web addresses and in-page
anchors are not checked. Repository paths quoted as code (``docs/scale-out.md``, a path that
starts with one of the repository's top folders) are checked the same way, since the pages point
at files that way too; build outputs (paths in .gitignore) are not. Quick: no Sphinx, only the files.
"""

import fnmatch
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
TOP_FOLDERS = ("docs", "src", "examples", "benchmarks", "tests", ".ci")

FENCE = re.compile(r"^(`{3,}|~{3,}).*?^\1[ \t]*$", re.MULTILINE | re.DOTALL)
CODE_SPAN = re.compile(r"(`+)(.+?)\1", re.DOTALL)
INLINE_LINK = re.compile(r"!?\[(?:[^\]\\]|\\.)*\]\(\s*<?([^)\s>]+)>?(?:\s+[\"'(][^)]*)?\)")
REFERENCE = re.compile(r"^[ ]{0,3}\[[^\]]+\]:\s*<?(\S+?)>?(?:\s.*)?$", re.MULTILINE)
HTML = re.compile(r"""\b(?:href|src)\s*=\s*["']([^"']+)["']""", re.IGNORECASE)
EXTERNAL = re.compile(r"^(?:[a-z][a-z0-9+.-]*:|//|#)", re.IGNORECASE)
PLACEHOLDER = re.compile(r"[<>*?{}\[\]$ ]|\.\.\.")


def links(text: str) -> list[str]:
    """The link targets of a Markdown page, code blocks and code spans left out."""
    prose = CODE_SPAN.sub(" ", FENCE.sub(" ", text))
    return [m.group(1) for pattern in (INLINE_LINK, REFERENCE, HTML) for m in pattern.finditer(prose)]


def ignored(path: str) -> bool:
    """Whether ``path`` is one the repository ignores (a build output such as docs/_build/html)."""
    patterns = [line.strip().rstrip("/") for line in (ROOT / ".gitignore").read_text().splitlines()
                if line.strip() and not line.startswith(("#", "!"))]
    parts = path.rstrip("/").split("/")
    prefixes = ["/".join(parts[:n]) for n in range(1, len(parts) + 1)]
    return any(fnmatch.fnmatch(prefix, pattern) or fnmatch.fnmatch(part, pattern)
               for prefix, part in zip(prefixes, parts) for pattern in patterns)


def quoted_paths(text: str) -> list[str]:
    """Repository paths written as code spans in the prose (``docs/verdicts.md``, ``src/rigdyn/``),
    build outputs (ignored paths) left out."""
    spans = (m.group(2).strip() for m in CODE_SPAN.finditer(FENCE.sub(" ", text)))
    return [s for s in spans if s.split("/")[0] in TOP_FOLDERS and "/" in s and not PLACEHOLDER.search(s)
            and not ignored(s)]


def target_path(page: Path, target: str) -> Path:
    target = target.split("#", 1)[0].split("?", 1)[0]
    return (page.parent / target).resolve()


def test_the_pages_are_found():
    assert (ROOT / "README.md").exists() and len(PAGES) >= 2


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_point_at_files(page):
    broken = []
    for target in links(page.read_text(encoding="utf-8")):
        if EXTERNAL.match(target):
            continue
        path = target_path(page, target)
        if not path.is_relative_to(ROOT):
            broken.append(f"{target} (outside the repository)")
        elif not path.exists():
            broken.append(target)
    assert not broken, f"{page.relative_to(ROOT)}: links to missing files: {broken}"


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_quoted_repository_paths_exist(page):
    missing = [p for p in quoted_paths(page.read_text(encoding="utf-8")) if not (ROOT / p).exists()]
    assert not missing, f"{page.relative_to(ROOT)}: names repository paths that do not exist: {missing}"


def test_the_link_finder_finds_links():
    text = ("See [the guide](docs/develop.md#tests), ![plot](img/a.png \"title\") and <a href=\"x.html\">x</a>.\n"
            "[ref]: ../other.md\n`[not](a-link.md)`\n```\n[nor](this.md)\n```\n")
    assert links(text) == ["docs/develop.md#tests", "img/a.png", "../other.md", "x.html"]
    assert quoted_paths("`docs/scale-out.md`, `src/rigdyn/<rig>/model.py`, `rigdyn run`, `docs/_build/html`") == [
        "docs/scale-out.md"]
