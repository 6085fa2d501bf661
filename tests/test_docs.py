"""The user-facing docs (README.md and docs/*.md): no page cites an issue number or a work
item a user cannot follow, and every relative link points to a file that exists."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]

# Pages other work adds at merge time: a link to one of them is fine while it is missing.
PENDING = {"VALIDATE.md", "REALISM.md", "LOCOMOTION.md", "WORLDS.md", "DEPLOY.md",
           "EXPLORATION.md"}

CITATION = re.compile(
    r"\bissues?\s*#?\d+"                      # "issue 14", "issues 13"
    r"|\bitems?\s+\d+"                        # "item 5", "items 1 and 5"
    r"|\bmust[- ]shows?\b"                    # "must-show"
    r"|\bwork items?\b"
    r"|\bthe issue(?:'s)?\b"                  # "the issue asks for"
    r"|(?<![\w&/])#\d{1,4}\b(?![\d.])",       # "#14" (not an anchor, not a colour)
    re.IGNORECASE)

# [text](target) and ![alt](target); reference-style links are not used in these pages.
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")


def citations(text: str) -> list[str]:
    found = []
    for number, line in enumerate(text.splitlines(), 1):
        found += [f"{number}: {m.group(0)!r} in {line.strip()[:100]}"
                  for m in CITATION.finditer(line)]
    return found


def links(text: str) -> list[str]:
    """Relative link targets outside fenced code blocks and inline code."""
    text = re.sub(r"^```.*?^```", "", text, flags=re.MULTILINE | re.DOTALL)
    text = re.sub(r"`[^`\n]*`", "", text)
    return [t for t in LINK.findall(text)
            if not re.match(r"[a-z][a-z0-9+.-]*:", t)]


def anchors(text: str) -> set[str]:
    """The heading anchors of a page, as GitHub and mkdocs spell them."""
    text = re.sub(r"^```.*?^```", "", text, flags=re.MULTILINE | re.DOTALL)
    found = set()
    for heading in re.findall(r"^#{1,6}\s+(.+?)\s*$", text, flags=re.MULTILINE):
        slug = re.sub(r"[^\w\s-]", "", heading.lower()).strip()
        found.add(re.sub(r"\s+", "-", slug))
    return found


def test_the_pages_exist():
    names = {p.name for p in PAGES}
    assert {"README.md", "index.md", "RESULTS.md", "BENCHMARKS.md", "CHANGELOG.md",
            "GETTING_STARTED.md"} <= names


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_no_page_cites_an_issue_or_a_work_item(page):
    assert citations(page.read_text(encoding="utf-8")) == [], page


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_every_relative_link_points_to_a_file(page):
    broken = []
    for target in links(page.read_text(encoding="utf-8")):
        file, _, anchor = target.partition("#")
        path = (page.parent / file).resolve() if file else page
        if path.exists():
            assert ROOT in path.parents, f"{page.name} links outside the repository: {target}"
            if anchor and path.suffix == ".md":
                if anchor not in anchors(path.read_text(encoding="utf-8")):
                    broken.append(target)
        elif path.name not in PENDING:
            broken.append(target)
    assert broken == [], f"{page.name}: links to missing files: {broken}"


def test_the_checks_catch_what_they_look_for():
    assert citations("as issue 14 asks") and citations("(issue 15, item 3)")
    assert citations("items 1 and 5 of it") and citations("the must-show holds")
    assert citations("the issue's target") and citations("fixed in #17")
    assert not citations("an issue with drift, 5 items, [see](#results), colour #ffaa00")
    text = "[a](docs/X.md) ![b](fig.png) [c](https://x.org/y) [d](#anchor) `[e](no.md)`"
    assert links(text) == ["docs/X.md", "fig.png", "#anchor"]
    assert anchors("# A page\n## The paper's `sga`: (a)-(c)\n```\n# not a heading\n```") == {
        "a-page", "the-papers-sga-a-c"}
    assert links("```\n[f](in_code.md)\n```\n[g](G.md#part)") == ["G.md#part"]


def test_the_readme_is_a_first_page():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 160
    for needed in ("make demo", "make test", "trailblaze validate", "docs/index.md"):
        assert needed in text


@pytest.mark.skipif(shutil.which("mkdocs") is None, reason="mkdocs not installed (docs extra)")
def test_the_site_builds(tmp_path):
    done = subprocess.run(["mkdocs", "build", "--strict", "--site-dir", str(tmp_path / "site")],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    assert (tmp_path / "site" / "index.html").exists()
