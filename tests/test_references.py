"""The bibliography (brushwork.references): every paper once, every citation resolved through it,
and the generated docstrings that list every parameter."""

from __future__ import annotations

import ast
import pydoc
import re
from pathlib import Path

import pytest

import brushwork
from brushwork import registry
from brushwork.params import Params, param
from brushwork.references import BIBLIOGRAPHY, Reference, cite
from brushwork.video.temporal import temporal_methods

SRC = Path(__file__).resolve().parents[1] / "src" / "brushwork"
TECHNIQUES = sorted(brushwork.techniques())


def _cited_keys_in_source() -> list[tuple[str, str]]:
    """(file:line, key) of every key written in a ``references=[...]`` or a ``cite(...)``."""
    found = []
    for path in sorted(SRC.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            values = []
            if isinstance(node, ast.keyword) and node.arg == "references" \
                    and isinstance(node.value, (ast.List, ast.Tuple)):
                values = node.value.elts
            elif isinstance(node, ast.Call) and getattr(node.func, "id", "") == "cite":
                values = node.args
            for v in values:
                if isinstance(v, ast.Constant) and isinstance(v.value, str):
                    found.append((f"{path.relative_to(SRC)}:{v.lineno}", v.value))
    return found


def test_every_key_written_in_the_source_is_in_the_bibliography():
    cited = _cited_keys_in_source()
    assert len(cited) >= 30  # the walk sees the techniques' and the temporal methods' citations
    unknown = [f"{where} {key!r}" for where, key in cited if key not in BIBLIOGRAPHY]
    assert not unknown, "unknown reference keys: " + ", ".join(unknown)


def test_every_registered_citation_is_a_bibliography_entry():
    entries = {id(r) for r in BIBLIOGRAPHY.values()}
    for name in TECHNIQUES:
        refs = brushwork.get_technique(name).references
        assert refs and all(id(r) in entries for r in refs), name
    for name, method in temporal_methods().items():
        assert all(id(r) in entries for r in method.references), name


def test_every_paper_is_declared_once():
    def norm(title: str) -> str:
        return re.sub(r"[^a-z0-9]", "", title.lower())

    titles: dict[str, str] = {}
    for key, ref in BIBLIOGRAPHY.items():
        assert norm(ref.title) not in titles, f"{key} and {titles[norm(ref.title)]} are one paper"
        titles[norm(ref.title)] = key
    for key, ref in BIBLIOGRAPHY.items():
        assert re.fullmatch(r"[a-z]+\d{4}", key) and key.endswith(str(ref.year)), key
        assert ref.authors and ref.venue and 1900 < ref.year < 2100, key


def test_every_entry_is_cited_somewhere():
    used = {id(r) for name in TECHNIQUES for r in brushwork.get_technique(name).references}
    used |= {id(r) for m in temporal_methods().values() for r in m.references}
    orphans = sorted(k for k, r in BIBLIOGRAPHY.items() if id(r) not in used)
    assert not orphans, f"cited by nothing: {', '.join(orphans)}"


def test_unknown_key_fails_at_registration_with_the_closest_key():
    class Probe(Params):
        size: int = param(1, "A size.", ge=0, le=2)

    with pytest.raises(KeyError, match="unknown reference key 'winnemoller2066'.*winnemoller2006"):
        registry.register("probe-unknown-key", params=Probe, references=["winnemoller2066"])
    with pytest.raises(TypeError, match="cited by key"):
        cite(BIBLIOGRAPHY["kang2007"])
    assert "probe-unknown-key" not in registry._REGISTRY


def test_reference_stays_importable_from_the_registry():
    assert registry.Reference is Reference
    assert BIBLIOGRAPHY["pham2005"].short == "Pham & van Vliet 2005"
    assert BIBLIOGRAPHY["kang2009"].short == "Kang et al. 2009"


@pytest.mark.parametrize("name", TECHNIQUES)
def test_every_parameter_is_in_the_docstring(name):
    tech = brushwork.get_technique(name)
    doc = tech.fn.__doc__ or ""
    section = doc[doc.index("    Parameters\n    ----------\n"):]
    section = section[:section.index("\n    References\n")]
    for info in tech.params.describe():
        entry = re.search(rf"^    {info.name} : (.*)\n((?:        .*\n)+)", section, re.M)
        assert entry, f"{name}: no entry for {info.name}"
        assert f"default {info.default!r}" in entry.group(1)
        text = " ".join(entry.group(2).split())
        assert info.description.split()[0] in text
        if info.symbol:
            assert f"``{info.symbol}``" in text
        if info.choices is None and info.type is not bool:
            assert f"Allowed: {info.allowed}." in text
    assert doc.count("    References\n    ----------\n") == 1
    for i, ref in enumerate(tech.references, 1):
        assert f".. [{i}] {ref}" in doc


def test_help_shows_the_kuwahara_radius():
    from brushwork.filters.kuwahara import kuwahara

    text = pydoc.render_doc(kuwahara, renderer=pydoc.plaintext)
    assert "radius : int, default 6" in text and "Allowed: [1, 24]. Symbol ``r``." in text
