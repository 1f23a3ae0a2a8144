"""The test suite itself: no test hidden by a later one of the same name, every test asserts
something, and every expected exception is checked for its documented message (DESIGN.md:
``pytest.raises(match=)``).

Both read the test modules with :mod:`ast`; nothing is imported or run.
"""

from __future__ import annotations

import ast
import functools
from collections import Counter
from pathlib import Path

TESTS = Path(__file__).resolve().parent

RAISES_WITHOUT_MATCH_ALLOWED: frozenset[str] = frozenset()
"""Test modules (relative to tests/) not yet held to the ``match=`` rule.  Keep this short."""


def _modules() -> list[Path]:
    return sorted(p for p in TESTS.rglob("*.py") if "__pycache__" not in p.parts)


@functools.cache
def _tree(path: Path) -> ast.Module:
    return ast.parse(path.read_text(encoding="utf-8"), filename=str(path))


def _rel(path: Path) -> str:
    return path.relative_to(TESTS).as_posix()


def duplicate_definitions(tree: ast.Module) -> list[str]:
    """Names of functions and classes defined twice in one scope (module or class body): the
    later definition silently replaces the earlier, so the earlier test never runs."""
    found = []

    def scan(body, scope: str) -> None:
        names = Counter(n.name for n in body
                        if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)))
        found.extend(f"{scope}{name} (x{count})" for name, count in names.items() if count > 1)
        for n in body:
            if isinstance(n, ast.ClassDef):
                scan(n.body, f"{scope}{n.name}.")

    scan(tree.body, "")
    return found


def _is_raises(func: ast.expr) -> bool:
    return (isinstance(func, ast.Attribute) and func.attr == "raises"
            and isinstance(func.value, ast.Name) and func.value.id == "pytest") \
        or (isinstance(func, ast.Name) and func.id == "raises")


def raises_without_match(tree: ast.Module) -> list[int]:
    """Line numbers of ``pytest.raises(...)`` calls without ``match=`` (the function form,
    ``pytest.raises(E, f, *args)``, cannot take one and is reported too)."""
    return sorted(node.lineno for node in ast.walk(tree)
                  if isinstance(node, ast.Call) and _is_raises(node.func)
                  and not any(k.arg == "match" for k in node.keywords))


_CHECKS = {"raises", "warns", "deprecated_call", "fail"}


def _call_name(func: ast.expr) -> str:
    return func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", "")


def unasserting_tests(tree: ast.Module) -> list[str]:
    """Test functions with no ``assert``, no ``pytest.raises``/``warns``/``fail`` and no call of
    anything named ``*assert*`` (``np.testing.assert_allclose``, a module's ``_assert_...``)."""
    empty = []
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.name.startswith("test"):
            if not any(isinstance(n, ast.Assert)
                       or isinstance(n, ast.Call) and ("assert" in _call_name(n.func).lower()
                                                       or _call_name(n.func) in _CHECKS)
                       for n in ast.walk(node)):
                empty.append(node.name)
    return empty


def test_every_test_asserts_something():
    empty = {_rel(p): names for p in _modules() if (names := unasserting_tests(_tree(p)))}
    assert not empty, f"tests that can only fail by crashing: {empty}"


def test_no_test_module_defines_a_name_twice():
    shadowed = {_rel(p): d for p in _modules() if (d := duplicate_definitions(_tree(p)))}
    assert not shadowed, f"later definitions hide earlier ones (rename one): {shadowed}"


def test_every_pytest_raises_checks_the_message():
    missing = {_rel(p): lines for p in _modules()
               if _rel(p) not in RAISES_WITHOUT_MATCH_ALLOWED
               and (lines := raises_without_match(_tree(p)))}
    assert not missing, f"pytest.raises without match= at (file: lines): {missing}"


def test_the_allow_list_names_files_that_exist():
    for rel in RAISES_WITHOUT_MATCH_ALLOWED:
        assert (TESTS / rel).is_file(), f"{rel} is gone: drop it from the allow-list"


def test_the_checks_catch_what_they_are_for():
    code = ("import pytest\n"
            "def test_a():\n    pass\n"
            "class TestB:\n    def test_c(self): pass\n    def test_c(self): pass\n"
            "def test_a():\n"
            "    with pytest.raises(ValueError):\n        int('x')\n"
            "    with pytest.raises(ValueError, match='invalid literal'):\n        int('x')\n"
            "    pytest.raises(ValueError, int, 'x')\n")
    tree = ast.parse(code)
    assert duplicate_definitions(tree) == ["test_a (x2)", "TestB.test_c (x2)"]
    assert raises_without_match(tree) == [8, 12]
    assert duplicate_definitions(ast.parse("def test_a(): pass\ndef test_b(): pass\n")) == []
    assert unasserting_tests(tree) == ["test_a", "test_c", "test_c"]  # the first test_a
    assert unasserting_tests(ast.parse(
        "def test_x():\n    np.testing.assert_allclose(1, 1)\n"
        "def test_y():\n    _assert_one_line_error(r, 'x')\n")) == []

