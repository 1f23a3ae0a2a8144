"""The house rules of docs/architecture.md that can be read off the source, checked by parsing
``src/brushwork`` with :mod:`ast` (nothing is imported):

* no import cycle among brushwork modules (module-level imports: what runs on ``import``);
* no private name (leading underscore) used outside its module: not imported by name, not read
  as ``module._name``; a private *module* (the ``_<algorithm>_kernels.py`` files) is used only
  inside its own package.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGE = "brushwork"

# Modules that still read private names of others, owned by the video/io refactor of issue 8
# (items 1, 2; the muxing moving into io/): they import ``_q``/``_reason`` from io.images (public
# in io.paths as quote_path, error_reason) and ``_list_frames`` from io.sequences (now
# list_frames).  Shrink this as they switch; never grow it.
PRIVATE_NAMES_PENDING: set[str] = set()


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(SRC).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


MODULES = {_module_name(p): p for p in sorted((SRC / PACKAGE).rglob("*.py"))}
PACKAGES = {m for m, p in MODULES.items() if p.name == "__init__.py"}


def _resolve(module: str, node: ast.ImportFrom) -> str:
    """The absolute module a ``from ... import`` statement of *module* names."""
    if node.level == 0:
        return node.module or ""
    base = module.split(".") if module in PACKAGES else module.split(".")[:-1]
    base = base[:len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _import_time_statements(body):
    """Statements that run when the module is imported (not in functions, not TYPE_CHECKING)."""
    for node in body:
        if isinstance(node, ast.If):
            if not _is_type_checking(node.test):
                yield from _import_time_statements(node.body)
            yield from _import_time_statements(node.orelse)
        elif isinstance(node, ast.Try):
            for block in (node.body, node.orelse, node.finalbody, *(h.body for h in node.handlers)):
                yield from _import_time_statements(block)
        elif isinstance(node, (ast.With, ast.ClassDef)):
            yield from _import_time_statements(node.body)
        else:
            yield node


def _targets(module: str, node: ast.stmt) -> set[str]:
    """brushwork modules an import statement loads (a name imported from a package counts as
    its submodule when there is one)."""
    found = set()
    if isinstance(node, ast.Import):
        found = {a.name for a in node.names}
    elif isinstance(node, ast.ImportFrom):
        target = _resolve(module, node)
        for a in node.names:
            found.add(f"{target}.{a.name}" if f"{target}.{a.name}" in MODULES else target)
    return {t for t in found if t in MODULES}


def import_graph() -> dict[str, set[str]]:
    graph = {}
    for module, path in MODULES.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        edges = set()
        for node in _import_time_statements(tree.body):
            edges |= _targets(module, node)
        graph[module] = edges - {module}
    return graph


def find_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    cycles = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return cycles


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def private_uses(module: str, path: Path) -> list[str]:
    """Private names of other brushwork modules that *module* uses, as readable lines."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = module if module in PACKAGES else module.rpartition(".")[0]
    bad = []
    aliases: dict[str, str] = {}  # local name -> brushwork module it is bound to
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            target = _resolve(module, node)
            if not target.startswith(PACKAGE):
                continue
            for a in node.names:
                full = f"{target}.{a.name}"
                if full in MODULES:  # a module: private ones only from their own package
                    aliases[a.asname or a.name] = full
                    if _private(a.name) and target != package:
                        bad.append(f"{module}:{node.lineno} imports the private module {full}")
                elif _private(a.name) and target != module:
                    bad.append(f"{module}:{node.lineno} imports {target}.{a.name}")
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name in MODULES and a.asname:
                    aliases[a.asname] = a.name
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                and node.value.id in aliases and _private(node.attr)
                and f"{aliases[node.value.id]}.{node.attr}" not in MODULES):
            bad.append(f"{module}:{node.lineno} reads {aliases[node.value.id]}.{node.attr}")
    return bad


def test_the_checks_see_the_whole_package(tmp_path):
    graph = import_graph()
    assert len(MODULES) > 60 and "brushwork.filters.dog" in graph
    assert "brushwork.filters.isotropic_dog" in graph["brushwork.filters.dog"]
    assert "brushwork.strokes.model" not in graph["brushwork.strokes.curves"]  # TYPE_CHECKING only
    # a deliberate cycle and deliberate private uses are found
    assert find_cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    probe = tmp_path / "probe.py"
    probe.write_text("from ..io.images import _q, read_image\nfrom . import _dog_kernels\n"
                     "from ..io import images\nfrom ..strokes import _render_kernels\n"
                     "x = images._reason\n")
    found = private_uses("brushwork.filters.probe", probe)
    assert [line.split(" ", 1)[1] for line in found] == [
        "imports brushwork.io.images._q", "imports the private module brushwork.strokes._render_kernels",
        "reads brushwork.io.images._reason"]


def test_no_import_cycles():
    cycles = find_cycles(import_graph())
    assert not cycles, "import cycles (module-level imports): " + "; ".join(
        " <-> ".join(c) for c in cycles)


@pytest.mark.parametrize("module", sorted(MODULES))
def test_no_private_name_crosses_a_module_border(module):
    bad = private_uses(module, MODULES[module])
    if module in PRIVATE_NAMES_PENDING:
        pytest.skip(f"allow-listed until its refactor lands ({len(bad)} uses)")
    assert not bad, "\n".join(bad)


def test_the_allow_list_only_names_modules_that_still_need_it():
    stale = sorted(m for m in PRIVATE_NAMES_PENDING
                   if m in MODULES and not private_uses(m, MODULES[m]))
    assert not stale, f"remove from PRIVATE_NAMES_PENDING: {', '.join(stale)}"
