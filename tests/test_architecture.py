"""The layout is the architecture: no import cycle (imports inside functions count), the
explorer half free of the physics, modules small, every package folder installed."""

from __future__ import annotations

import ast
import re
import sys
from pathlib import Path

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

ROOT = Path(__file__).resolve().parent.parent
HALVES = {"trailblaze": ROOT / "trailblaze", "trailblaze.policy": ROOT / "policy",
          "trailblaze.sim": ROOT / "sim"}
MAX_LINES = 400
MAX_MODULES = 15
"""Modules one package folder may hold: past that a folder is a grab bag of several roles."""
OUTSIDE = r"\.\./" + r"shared|(?<![\w/])shared/(DESIGN|STYLE)"
"""A path out of the repository, to the workplace's shared folder."""


def _modules(halves: dict[str, Path] | None = None) -> dict[str, Path]:
    out = {}
    for pkg, folder in (HALVES if halves is None else halves).items():
        for f in sorted(folder.rglob("*.py")):
            rel = f.relative_to(folder).with_suffix("")
            parts = [p for p in rel.parts if p != "__init__"]
            out[".".join([pkg, *parts])] = f
    return out


def _imports(name: str, path: Path, known: set[str]) -> set[str]:
    """Project modules ``name`` imports anywhere in its file (functions included)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    is_pkg = path.name == "__init__.py"
    base = name.split(".") if is_pkg else name.split(".")[:-1]
    found: set[str] = set()
    for node in ast.walk(tree):
        targets: list[str] = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            mod = node.module or ""
            if node.level:
                mod = ".".join(base[: len(base) - node.level + 1] + ([mod] if mod else []))
            targets = [mod] + [f"{mod}.{a.name}" for a in node.names]
        for t in targets:
            while t and t not in known:
                t = t.rpartition(".")[0]
            if t and t != name:
                found.add(t)
    return found


def _graph(halves: dict[str, Path] | None = None) -> dict[str, set[str]]:
    mods = _modules(halves)
    return {m: _imports(m, p, set(mods)) for m, p in mods.items()}


def _package_graph(halves: dict[str, Path] | None = None) -> dict[str, set[str]]:
    """Package folder -> the package folders its modules import (imports inside functions
    included). A package's own parents and children are not edges: a parent imports its
    children's names by design and a child is imported after its parent."""
    mods = _modules(halves)
    graph = _graph(halves)

    def pkg(m: str) -> str:
        return m if mods[m].name == "__init__.py" else m.rpartition(".")[0]

    out: dict[str, set[str]] = {pkg(m): set() for m in mods}
    for m, deps in graph.items():
        a = pkg(m)
        for d in deps:
            b = pkg(d)
            if a != b and not b.startswith(a + ".") and not a.startswith(b + "."):
                out[a].add(b)
    return out


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    sys.setrecursionlimit(10_000)
    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_no_import_cycle() -> None:
    graph = _graph()
    # Package __init__ modules are imported before their children: an edge child -> parent is
    # implicit, so a parent importing its child is no cycle, but anything else is.
    for m in graph:
        graph[m] -= {p for p in graph[m] if m.startswith(p + ".") and p in graph}
    assert _cycles(graph) == []


def test_no_import_cycle_between_packages() -> None:
    assert _cycles(_package_graph()) == []


def test_the_package_cycle_check_finds_a_planted_cycle(tmp_path: Path) -> None:
    """Two package folders importing each other, one of them only inside a function."""
    root = tmp_path / "pkg"
    for sub, body in {"a": "from pkg.b.y import g\n",
                      "b": "def g():\n    from pkg.a.x import f\n    return f\n"}.items():
        (root / sub).mkdir(parents=True)
        (root / sub / "__init__.py").write_text("")
        (root / sub / ("x.py" if sub == "a" else "y.py")).write_text(body)
    (root / "__init__.py").write_text("")
    graph = _package_graph({"pkg": root})
    assert graph["pkg.a"] == {"pkg.b"} and graph["pkg.b"] == {"pkg.a"}
    assert _cycles(graph) == [["pkg.a", "pkg.b"]]


def test_no_package_folder_is_a_grab_bag() -> None:
    counts: dict[str, int] = {}
    for p in _modules().values():
        key = str(p.parent.relative_to(ROOT))
        counts[key] = counts.get(key, 0) + 1
    assert {k: n for k, n in counts.items() if n > MAX_MODULES} == {}


def test_the_design_doc_names_every_package_and_what_it_imports() -> None:
    """docs/DESIGN.md's package table: every package folder has a row and no row names a
    package that is not there; each row's "imports" cell lists (at least) every package its
    modules import."""
    text = (ROOT / "docs" / "DESIGN.md").read_text(encoding="utf-8")
    rows = re.findall(r"^\| `(policy|sim)/([\w/]*)` \|[^|]*\|([^|]*)\|$", text, re.M)
    named = {f"trailblaze.{half}" + (f".{sub.strip('/').replace('/', '.')}" if sub else ""):
             {f"trailblaze.{x}" for x in re.findall(r"`([\w.]+)`", cell)}
             for half, sub, cell in rows}
    graph = {p: deps for p, deps in _package_graph().items() if p.startswith(("trailblaze.policy",
                                                                              "trailblaze.sim"))}
    assert set(named) == set(graph)
    under = {p: sorted(deps - named[p]) for p, deps in graph.items() if deps - named[p]}
    assert under == {}


def test_the_explorer_never_imports_the_physics() -> None:
    bad = {}
    for f in (ROOT / "policy").rglob("*.py"):
        text = f.read_text(encoding="utf-8")
        hits = re.findall(r"^\s*(?:import|from)\s+(mujoco|rerun|dm_control|trailblaze\.sim)\b",
                          text, re.M)
        if hits:
            bad[str(f.relative_to(ROOT))] = hits
    assert bad == {}


def test_modules_stay_small() -> None:
    big = {str(p.relative_to(ROOT)): n for p in _modules().values()
           if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_LINES}
    assert big == {}


def test_every_package_folder_is_installed() -> None:
    conf = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    listed = set(conf["tool"]["setuptools"]["packages"])
    dirs = {"trailblaze.assets": ROOT / "assets", "trailblaze.scenarios": ROOT / "scenarios",
            **HALVES}
    want = set()
    for pkg, folder in dirs.items():
        for init in folder.rglob("__init__.py"):
            rel = init.parent.relative_to(folder).parts
            want.add(".".join([pkg, *rel]))
    assert want <= listed
    # Data folders (checkpoints, the Go1's MJCF, every folder of shipped scenarios) are listed
    # too, so a wheel carries them and setuptools has nothing to warn about.
    assert {"trailblaze.policy.checkpoints", "trailblaze.assets.go1"} <= listed
    data = {".".join(["trailblaze." + top, *d.relative_to(ROOT / top).parts])
            for top in ("scenarios", "assets") for d in (ROOT / top).rglob("*")
            if d.is_dir() and "__pycache__" not in d.parts}
    assert data - listed == set()


def test_nothing_cites_a_file_outside_the_repository() -> None:
    hits = []
    for f in ROOT.rglob("*"):
        if f.suffix not in {".py", ".md", ".toml", ".yaml", ".txt", ".cfg"} or ".venv" in f.parts:
            continue
        text = f.read_text(encoding="utf-8", errors="replace").replace("\\", "/")
        if re.search(OUTSIDE, text):
            hits.append(str(f.relative_to(ROOT)))
    assert hits == []


def test_tests_the_docs_cite_exist() -> None:
    """Every ``tests/...py[::test_name]`` a doc or docstring cites is there."""
    missing = []
    cite = re.compile(r"(tests/[\w/]+\.py)(?:::(\w+))?")
    sources = [*ROOT.glob("*.md"), *(ROOT / "docs").glob("*.md"), *_modules().values()]
    for src in sources:
        for path, name in cite.findall(src.read_text(encoding="utf-8")):
            f = ROOT / path
            if not f.is_file() or (name and f"def {name}(" not in f.read_text(encoding="utf-8")):
                missing.append(f"{src.relative_to(ROOT)}: {path}{'::' + name if name else ''}")
    assert missing == []
