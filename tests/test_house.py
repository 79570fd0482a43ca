"""The maintainer's rules of docs/maintaining.md, checked on the source tree.

Imports are read from the syntax tree (``ast``) of every module under ``src/specshade``,
those inside functions included, so a cycle cannot hide behind a lazy import. Importing
``a.b.c`` first runs the packages ``a`` and ``a.b``, so those count as imported too.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SOURCE = Path(__file__).resolve().parent.parent / "src"
PACKAGE = SOURCE / "specshade"
MAX_FILE_LINES = 600
MAX_FUNCTION_LINES = 100

# The third-party packages that an import inside a function may put off loading: heavy or
# optional ones that a caller may not need (docs/maintaining.md, "Lazy imports"). numba and
# scipy are not among them: ``import specshade`` loads both.
HEAVY = frozenset(
    {"trimesh", "moderngl", "wgpu", "matplotlib", "joblib", "PIL", "skimage", "playwright"}
)


def _modules() -> dict[str, Path]:
    modules = {}
    for path in PACKAGE.rglob("*.py"):
        parts = list(path.relative_to(SOURCE).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        modules[".".join(parts)] = path
    return modules


def _targets(module: str, path: Path, node: ast.AST, modules: dict) -> set[str]:
    """The names one import statement loads: ``from a import b`` counts as importing
    ``a.b`` where that is a module, else ``a``."""
    if isinstance(node, ast.Import):
        return {alias.name for alias in node.names}
    if not isinstance(node, ast.ImportFrom):
        return set()
    package = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
    base = package[: len(package) - node.level + 1] if node.level else []
    name = ".".join(base + ([node.module] if node.module else []))
    found = set()
    for alias in node.names:
        child = f"{name}.{alias.name}"
        found.add(child if child in modules else name)
    return found


def _import_nodes(tree: ast.AST, in_function: bool = False):
    """Every import statement of ``tree``, with whether it sits inside a function."""
    for node in ast.iter_child_nodes(tree):
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node, in_function
        inside = in_function or isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
        yield from _import_nodes(node, inside)


def _imported(module: str, path: Path, modules: dict, top_level: bool = False) -> set[str]:
    """The modules of ``modules`` that ``module`` imports anywhere in its text (only outside
    functions with ``top_level``), plus the top-level names of third-party packages when
    ``top_level``."""
    found = set()
    for node, in_function in _import_nodes(ast.parse(path.read_text(encoding="utf-8"))):
        if not (top_level and in_function):
            found.update(_targets(module, path, node, modules))
    if top_level:
        return {t if t in modules else t.split(".")[0] for t in found} - {module}
    return {target for target in found if target in modules and target != module}


def import_graph(top_level: bool = False) -> dict[str, set[str]]:
    modules = _modules()
    return {
        module: _imported(module, path, modules, top_level) for module, path in modules.items()
    }


def _packages_above(module: str) -> list[str]:
    """The packages that importing ``module`` runs before it: ``a`` and ``a.b`` for ``a.b.c``."""
    parts = module.split(".")
    return [".".join(parts[:i]) for i in range(1, len(parts))]


def with_packages(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    """``graph`` with the implicit edges of Python's import system: a module that imports
    ``a.b.c`` also runs the ``__init__`` of ``a`` and ``a.b``. A module's own packages are
    left out (they are running already when it is imported)."""
    return {
        module: {
            above
            for target in targets
            for above in [*_packages_above(target), target]
            if above in graph and above != module and above not in _packages_above(module)
        }
        for module, targets in graph.items()
    }


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm)."""
    index, low, on_stack, stack, found = {}, {}, set(), [], []
    counter = [0]

    def visit(node):
        index[node] = low[node] = counter[0]
        counter[0] += 1
        stack.append(node)
        on_stack.add(node)
        for target in sorted(graph[node]):
            if target not in index:
                visit(target)
                low[node] = min(low[node], low[target])
            elif target in on_stack:
                low[node] = min(low[node], index[target])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == node:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return found


def test_the_cycle_finder_finds_a_cycle():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert cycles(graph) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_imports_inside_functions_count(tmp_path):
    path = tmp_path / "module.py"
    path.write_text("def f():\n    from .other import thing\n")
    modules = {"package.module": path, "package.other": path}
    assert _imported("package.module", path, modules) == {"package.other"}


def test_no_import_cycle_between_modules():
    graph = import_graph()
    assert len(graph) > 50  # the whole package was read
    assert cycles(graph) == []


def test_a_cycle_through_a_package_init_is_found():
    # The registry ``p`` imports the method ``q.m``, which imports the primitive ``p.a``:
    # no module imports ``p`` by name, but importing ``p.a`` runs ``p/__init__.py``.
    graph = {"p": {"p.a", "q.m"}, "p.a": set(), "q": set(), "q.m": {"p.a"}}
    assert cycles(graph) == []
    assert cycles(with_packages(graph)) == [["p", "q.m"]]


def test_no_import_cycle_between_packages():
    assert cycles(with_packages(import_graph())) == []


def _top_level_closure(module: str, graph: dict[str, set[str]]) -> set[str]:
    """What importing ``module`` loads: its packages, the modules its top-level imports name
    and theirs, and the top-level names of the third-party packages among them."""
    seen: set[str] = set()
    pending = [*_packages_above(module), module]
    while pending:
        name = pending.pop()
        if name in seen:
            continue
        seen.add(name)
        for target in graph.get(name, ()):
            pending.extend([*_packages_above(target), target] if target in graph else [target])
    return seen


def needless_lazy_imports(modules: dict[str, Path]) -> list[str]:
    """The imports inside functions of a module of ``modules`` that load none of the
    :data:`HEAVY` packages the importer does not load already."""
    graph = {
        module: _imported(module, path, modules, top_level=True)
        for module, path in modules.items()
    }
    found = []
    for module, path in sorted(modules.items()):
        loaded = _top_level_closure(module, graph) & HEAVY
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node, in_function in _import_nodes(tree):
            for target in sorted(_targets(module, path, node, modules)):
                if in_function and target in modules:
                    if not (_top_level_closure(target, graph) & HEAVY) - loaded:
                        found.append(f"{module}:{node.lineno} imports {target}")
    return found


def test_a_needless_lazy_import_is_found(tmp_path):
    texts = {
        "__init__": "",
        "user": "def f():\n    from . import light\n    from . import plots\n",
        "light": "import numpy\n",
        "plots": "from .drawing import figure\n",
        "drawing": "import matplotlib\n",
    }
    modules = {}
    for name, text in texts.items():
        path = tmp_path / f"{name}.py"
        path.write_text(text)
        modules["package" if name == "__init__" else f"package.{name}"] = path
    assert needless_lazy_imports(modules) == ["package.user:2 imports package.light"]


def test_imports_inside_functions_load_heavy_packages_only():
    assert needless_lazy_imports(_modules()) == []


def _long_functions(path: Path):
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            length = node.end_lineno - node.lineno + 1
            if length > MAX_FUNCTION_LINES:
                yield f"{path.relative_to(SOURCE)}:{node.lineno} {node.name} ({length} lines)"


@pytest.mark.parametrize("path", sorted(PACKAGE.rglob("*.py")), ids=lambda p: p.name)
def test_files_and_functions_stay_small(path):
    lines = path.read_text(encoding="utf-8").count("\n")
    assert lines <= MAX_FILE_LINES, f"{path.relative_to(SOURCE)}: {lines} lines"
    assert list(_long_functions(path)) == []
