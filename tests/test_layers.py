"""The package's architecture, read from its imports (every import statement, those inside functions
included): no import circles, OpenGL only in gl/, a NumPy reference that reads no files, and a command
line that nothing below it imports. docs/DESIGN.md says why."""

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"


def _module(path: Path) -> str:
    parts = list(path.relative_to(SRC).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports() -> dict[str, set[str]]:
    """Each impasto module and everything it imports: impasto modules by their full name, others by
    their top-level package."""
    paths = {_module(p): p for p in SRC.rglob("*.py")}
    graph = {}
    for name, path in paths.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        found = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                found |= {a.name if a.name.startswith("impasto") else a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")[: len(package.split(".")) - node.level + 1]
                    target = ".".join(base + ([node.module] if node.module else []))
                else:
                    target = node.module
                if not target.startswith("impasto"):
                    found.add(target.split(".")[0])
                    continue
                for alias in node.names:  # "from . import x" imports the module x
                    full = f"{target}.{alias.name}"
                    found.add(full if full in paths else target)
        graph[name] = found - {name}
    return graph


GRAPH = _imports()


def _cycles(graph) -> list[list[str]]:
    """The import circles among impasto's modules (strongly connected components of more than one)."""
    inner = {m: {d for d in deps if d in graph} for m, deps in graph.items()}
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in inner[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            part = []
            while True:
                w = stack.pop()
                on.discard(w)
                part.append(w)
                if w == v:
                    break
            if len(part) > 1:
                out.append(sorted(part))

    for v in inner:
        if v not in index:
            visit(v)
    return out


def test_the_reading_of_imports_sees_every_kind():
    # the test reads what it must: function-local, relative, "from . import" and absolute imports
    assert "impasto.gl.renderer" in GRAPH["impasto.render"] or "impasto.gl" in GRAPH["impasto.render"]  # local, inside render()
    assert "impasto.painter.ribbons" in GRAPH["impasto.painter.record"]
    assert "moderngl" in GRAPH["impasto.gl.context"] and "numpy" in GRAPH["impasto.heightfield"]
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_import_circles():
    assert _cycles(GRAPH) == []


def test_only_gl_imports_opengl():
    users = sorted(m for m, deps in GRAPH.items() if "moderngl" in deps or "glcontext" in deps)
    assert users and all(m.startswith("impasto.gl.") or m == "impasto.gl" for m in users), users


def test_the_numpy_reference_reads_no_files_and_draws_nothing():
    for module in ("impasto.heightfield", "impasto.scene", "impasto.camera", "impasto.color", "impasto.validate"):
        deps = GRAPH[module]
        assert not deps & {"PIL", "png", "moderngl", "impasto.io", "impasto.folder", "impasto.gl"}, (module, deps)


def test_nothing_below_the_command_line_imports_it():
    below = [m for m in GRAPH if not m.startswith("impasto.cli")]
    assert not [m for m in below if any(d.startswith("impasto.cli") for d in GRAPH[m])]


def test_tests_benchmarks_and_tools_use_impasto_as_its_users_do():
    """They import impasto's public names only (no ``_private`` ones: a test would pin what is free to
    change), and no test module imports another (shared helpers live in tests/helpers)."""
    root = SRC.parent
    test_modules = {p.stem for p in (root / "tests").glob("test_*.py")}
    found = []
    for folder in ("tests", "benchmarks", "tools"):
        for path in sorted((root / folder).rglob("*.py")):
            if "node_modules" in path.parts:
                continue
            for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
                if isinstance(node, ast.ImportFrom) and node.module and not node.level:
                    if node.module.startswith("impasto"):
                        found += [(path.name, f"{node.module}.{a.name}") for a in node.names
                                  if a.name.startswith("_") and a.name != "__version__"]
                        found += [(path.name, node.module) for part in node.module.split(".") if part.startswith("_")
                                  and part != "_version"]
                    if node.module in test_modules:
                        found.append((path.name, node.module))
                elif isinstance(node, ast.Import):
                    found += [(path.name, a.name) for a in node.names if a.name in test_modules]
    assert not found, found
