"""The user-facing docs (README.md and docs/*.md): no page cites an issue number or a work
item a user cannot follow, and every relative link points to a file that exists."""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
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


def without_pending(nav, missing: set[str]):
    """The nav of mkdocs.yml less the pending pages that are not there yet."""
    kept = []
    for entry in nav:
        (title, value), = entry.items()
        if isinstance(value, list):
            kept.append({title: without_pending(value, missing)})
        elif value not in missing:
            kept.append(entry)
    return kept


def test_without_pending_drops_only_missing_pages():
    nav = [{"Home": "index.md"}, {"Ref": [{"A": "REALISM.md"}, {"B": "DESIGN.md"}]}]
    assert without_pending(nav, {"REALISM.md"}) == [{"Home": "index.md"},
                                                   {"Ref": [{"B": "DESIGN.md"}]}]


@pytest.mark.slow
@pytest.mark.skipif(importlib.util.find_spec("mkdocs") is None
                    or importlib.util.find_spec("material") is None,
                    reason="mkdocs-material not installed (the docs extra)")
def test_the_site_builds(tmp_path):
    """`mkdocs build --strict` of the guide. While one of the pages that land in parallel is
    missing, it is dropped from the nav and mkdocs reports links to it as info, not warnings
    (test_every_relative_link_points_to_a_file checks every other link meanwhile)."""
    import yaml

    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text(encoding="utf-8"))
    missing = {name for name in PENDING if not (ROOT / "docs" / name).exists()}
    if missing:
        config["nav"] = without_pending(config["nav"], missing)
        config["validation"] = {"links": {"not_found": "info"}}
    config["docs_dir"] = str(ROOT / "docs")
    config["site_dir"] = str(tmp_path / "site")
    (tmp_path / "mkdocs.yml").write_text(yaml.safe_dump(config), encoding="utf-8")
    command = [sys.executable, "-m", "mkdocs", "build", "--strict",
               "-f", str(tmp_path / "mkdocs.yml")]
    done = subprocess.run(command, cwd=tmp_path, capture_output=True, text=True, timeout=120,
                          env={**os.environ, "NO_MKDOCS_2_WARNING": "1"})
    assert done.returncode == 0, done.stderr[-3000:]
    for page in ("index.html", "RESULTS/index.html", "GETTING_STARTED/index.html"):
        assert (tmp_path / "site" / page).exists(), page
