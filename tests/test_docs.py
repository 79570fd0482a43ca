"""Every public function and class carries a numpydoc docstring that names its parameters.

For each name in the ``__all__`` of the public packages that is a function or a class, the
docstring must have a ``Parameters`` section (for classes: ``Parameters`` or ``Attributes``)
that names every parameter of the signature, and a function that returns a value must have
a ``Returns`` section. The sections are read by a small, strict parser of the numpydoc
layout: a title line at the docstring's left margin, underlined by as many dashes, and
entries ``name`` or ``name : type`` (``a, b : type`` names both) at that margin.
"""

from __future__ import annotations

import ast
import importlib
import inspect
import re
import textwrap
from pathlib import Path

import pytest

PACKAGES = (
    "specshade",
    "specshade.lobes",
    "specshade.fitting",
    "specshade.codegen",
    "specshade.glsl",
    "specshade.render",
    "specshade.analysis",
    "specshade.gl",
    "specshade.bench",
)

_ENTRY = re.compile(r"^(\*{0,2}[A-Za-z_]\w*(?:\s*,\s*\*{0,2}[A-Za-z_]\w*)*)\s*(?::.*)?$")


def _public_objects() -> list[tuple[str, object]]:
    found = []
    for package in PACKAGES:
        module = importlib.import_module(package)
        for name in module.__all__:
            value = getattr(module, name)
            if inspect.isclass(value) or inspect.isroutine(value) or hasattr(value, "__wrapped__"):
                found.append((f"{package}.{name}", value))
    return found


def _docstring(value) -> str:
    """The object's own docstring, dedented (a class's generated or inherited text is not
    documentation of its parameters)."""
    text = value.__doc__ if inspect.isclass(value) else inspect.getdoc(value)
    return inspect.cleandoc(text) if text else ""


def sections(doc: str) -> dict[str, list[str]]:
    """The numpydoc sections of ``doc``: each title mapped to the lines below its underline.

    Parameters
    ----------
    doc : str
        A dedented docstring.

    Returns
    -------
    dict of str to list of str
        Each section's title and its lines, up to the next title or the end.

    Examples
    --------
    >>> sections("Sum.\\n\\nParameters\\n----------\\nx : int\\n    A value.\\n")
    {'Parameters': ['x : int', '    A value.']}
    """
    lines = doc.splitlines()
    found: dict[str, list[str]] = {}
    title = None
    index = 0
    while index < len(lines):
        line = lines[index]
        underline = lines[index + 1] if index + 1 < len(lines) else ""
        if (
            line.strip()
            and not line[0].isspace()
            and re.fullmatch(r"-{3,}", underline)
            and len(underline) == len(line.rstrip())
        ):
            title = line.rstrip()
            found[title] = []
            index += 2
            continue
        if title is not None:
            found[title].append(line)
        index += 1
    return found


def entry_names(lines: list[str]) -> set[str]:
    """The names that a Parameters-style section's entries document, stars kept.

    Parameters
    ----------
    lines : list of str
        A section's lines, as :func:`sections` returns them.

    Returns
    -------
    set of str
        Each name at the section's margin (``a, b : float`` gives ``a`` and ``b``).

    Examples
    --------
    >>> sorted(entry_names(["x, y : float", "    Coordinates.", "**options", "    More."]))
    ['**options', 'x', 'y']
    """
    names = set()
    for line in lines:
        if not line.strip() or line[0].isspace():
            continue
        match = _ENTRY.match(line.rstrip())
        if match:
            names.update(part.strip() for part in match.group(1).split(","))
    return names


def _documented(parameter: inspect.Parameter, names: set[str]) -> bool:
    if parameter.kind is inspect.Parameter.VAR_KEYWORD:
        return any(name.startswith("**") for name in names) or parameter.name in names
    if parameter.kind is inspect.Parameter.VAR_POSITIONAL:
        return any(name.startswith("*") for name in names) or parameter.name in names
    return parameter.name in names


def _parameters(value) -> list[inspect.Parameter]:
    try:
        signature = inspect.signature(value)
    except (TypeError, ValueError):  # builtin bases (an exception class) have none
        return []
    return [p for p in signature.parameters.values() if p.name not in ("self", "cls")]


def _returns_value(function) -> bool:
    """Whether ``function`` returns something: its annotation says so, or (unannotated)
    its body holds a ``return <value>`` or a ``yield`` outside any nested definition."""
    function = inspect.unwrap(function)
    annotation = inspect.signature(function).return_annotation
    if annotation is not inspect.Signature.empty:
        return annotation not in (None, "None")
    tree = ast.parse(textwrap.dedent(inspect.getsource(function))).body[0]
    nested = (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda, ast.ClassDef)

    def walk(node):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, nested):
                continue
            if isinstance(child, ast.Return) and child.value is not None:
                return True
            if isinstance(child, ast.Yield | ast.YieldFrom) or walk(child):
                return True
        return False

    return walk(tree)


def problems(value) -> list[str]:
    """What the docstring of ``value`` lacks.

    Parameters
    ----------
    value : function or class
        A public object.

    Returns
    -------
    list of str
        One line per missing section or undocumented parameter; empty when complete.
    """
    found = sections(_docstring(value))
    parameters = _parameters(value)
    missing = []
    if inspect.isclass(value):
        titles = [title for title in ("Parameters", "Attributes") if title in found]
        if parameters and not titles:
            missing.append("no Parameters or Attributes section")
        names = set().union(*(entry_names(found[title]) for title in titles))
    else:
        if parameters and "Parameters" not in found:
            missing.append("no Parameters section")
        names = entry_names(found.get("Parameters", []))
        if _returns_value(value) and "Returns" not in found and "Yields" not in found:
            missing.append("no Returns section")
    if names or not missing:
        undocumented = [p.name for p in parameters if not _documented(p, names)]
        if undocumented:
            missing.append("parameters not documented: " + ", ".join(undocumented))
    return missing


PUBLIC = _public_objects()


def test_the_public_names_are_found():
    assert len(PUBLIC) > 80


@pytest.mark.parametrize(("name", "value"), PUBLIC, ids=[name for name, _ in PUBLIC])
def test_docstring_names_every_parameter(name, value):
    missing = problems(value)
    assert not missing, f"{name}: " + "; ".join(missing)


def test_the_parser_is_strict():
    ragged = "Sum.\n\nParameters\n-----\nx\n    A value.\n"
    assert sections(ragged) == {}
    indented = "Sum.\n\n    Parameters\n    ----------\n    x\n"
    assert sections(indented) == {}
    assert entry_names(["    x : int", "x", "not a name here"]) == {"x"}


def test_no_source_file_holds_a_control_character():
    """A backslash swallowed by a non-raw string (``"\\a"`` of ``\\arccos``, ``"\\r"`` of
    ``\\rfloor``) leaves a control byte in the text: none but newline and tab anywhere."""
    root = Path(importlib.import_module("specshade").__file__).parent
    files = sorted(root.rglob("*.py")) + sorted(root.rglob("*.js")) + sorted(root.rglob("*.html"))
    assert len(files) > 50
    for path in files:
        data = path.read_bytes()
        bad = sorted({byte for byte in data if byte < 32 and byte not in (9, 10)})
        assert bad == [], f"{path}: control bytes {bad}"
