"""The registry: technique name -> :class:`Technique`, the single table behind every front end.

A technique is declared once::

    @register("abstraction", params=AbstractionParams, kind="image",
              references=["winnemoller2006", "pham2005"])
    def abstraction(image, params=None, /, **overrides): ...

with its papers cited by their keys in the bibliography (:mod:`brushwork.references`).

Named looks are TOML files in the package data, ``presets/<technique>/<preset>.toml``::

    summary = "Sharp luminance quantization: flat toon colour."
    [params]
    quantization_sharpness = 12.0

and are addressed as ``technique:preset``.  Later layers win: defaults < preset < config file <
explicit parameters.
"""

from __future__ import annotations

import functools
import importlib
import inspect
import pkgutil
import tomllib
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

import numpy as np

from .docstrings import technique_docstring
from .errors import ParameterError, UnknownTechniqueError, suggest
from .params import Params
from .references import Reference, cite_all

__all__ = [
    "Reference",
    "Preset",
    "Technique",
    "register",
    "techniques",
    "get_technique",
    "resolve",
    "stylize",
    "load_config",
]

KINDS = ("image", "strokes", "video")
# Subpackages whose public modules declare techniques (imported by discovery).
_ROOMS = ("filters", "strokes", "regions", "analogies", "video", "motion")
_REGISTRY: dict[str, "Technique"] = {}


@dataclass(frozen=True)
class Preset:
    """A named look: parameter values for one technique."""

    technique: str
    name: str
    summary: str
    values: Mapping[str, Any]


@dataclass(frozen=True)
class Technique:
    """One registered technique."""

    name: str
    fn: Callable[..., Any]
    params: type[Params]
    kind: str
    summary: str
    references: tuple[Reference, ...]
    stochastic: bool = field(default=False)
    render: Callable[..., Any] | None = field(default=None)
    guides: tuple[str, ...] = field(default=())
    painting: Callable[..., Any] | None = field(default=None)
    vector: Callable[..., Any] | None = field(default=None)
    #: its painting may run on a thread beside one running parallel kernels (every parallel
    #: kernel it calls goes through :func:`brushwork.jit.for_thread` or ``sized``)
    paints_beside: bool = field(default=False)

    @functools.cached_property
    def presets(self) -> dict[str, Preset]:
        """Presets shipped in ``presets/<name>/*.toml``, validated on load."""
        found: dict[str, Preset] = {}
        folder = resources.files("brushwork") / "presets" / self.name
        if not folder.is_dir():
            return found
        for entry in sorted(folder.iterdir(), key=lambda e: e.name):
            if not entry.name.endswith(".toml"):
                continue
            preset_name = entry.name[: -len(".toml")]
            data = tomllib.loads(entry.read_text(encoding="utf-8"))
            values = data.get("params", {})
            self.params.parse(values)  # a broken preset is a bug: fail loudly on load
            found[preset_name] = Preset(self.name, preset_name, str(data.get("summary", "")), values)
        return found

    def preset(self, name: str) -> Preset:
        try:
            return self.presets[name]
        except KeyError:
            names = sorted(self.presets)
            raise UnknownTechniqueError(
                f"unknown preset '{self.name}:{name}'{suggest(name, names)}; presets of "
                f"{self.name}: {', '.join(names) or '(none)'}") from None

    def resolve(self, preset: str | None = None, *layers: Mapping[str, Any] | None) -> Params:
        """Parameters from defaults < *preset* < each of *layers* in order."""
        merged: dict[str, Any] = {}
        if preset:
            merged.update(self.preset(preset).values)
        for layer in layers:
            if layer:
                merged.update({str(k).replace("-", "_"): v for k, v in layer.items()})
        return self.params.parse(merged)

    def run(self, image: np.ndarray, params: Params | None = None, *, seed=None,
            **guides: Any) -> np.ndarray:
        """Call the technique on a contract array and return the stylized image.

        A stroke technique paints a stroke set (:meth:`paint`), which its renderer turns into
        the picture; one that also composites its picture while painting (its *painting*
        function, e.g. Hertzmann's layers) hands that picture to the renderer as ``canvas=``,
        so it is not painted twice.  *guides* are user guidance arrays the technique accepts
        (:attr:`guides`, :mod:`brushwork.guides`).
        """
        if self.kind != "strokes":
            return self.paint(image, params, seed=seed, **guides)
        params = params if params is not None else self.params()
        if self.painting is not None:
            strokes, canvas = self._call(self.painting, image, params, seed, guides)
            return self.render(strokes, params, seed=seed, source=image, canvas=canvas)
        strokes = self.paint(image, params, seed=seed, **guides)
        return self.render(strokes, params, seed=seed, source=image)

    def paint(self, image: np.ndarray, params: Params | None = None, *, seed=None,
              **guides: Any) -> Any:
        """The technique's own result: the image for filters, the stroke set for painters."""
        if self.kind == "video":
            raise ParameterError(f"{self.name} is a video technique: it renders whole shots, "
                                 f"not single pictures; give it a video (brushwork run "
                                 f"{self.name} CLIP.mp4 OUT.mp4)")
        params = params if params is not None else self.params()
        return self._call(self.fn, image, params, seed, guides)

    def render_shot(self, shot, params: Params | None = None, *, seed=None,
                    **guides: Any) -> Iterator[np.ndarray]:
        """The frames of a video technique over a whole :class:`~brushwork.video.shot.Shot`
        (an iterator of ``len(shot)`` images); *guides* as for :meth:`run`."""
        if self.kind != "video":
            raise ParameterError(f"{self.name} is an {self.kind} technique; only video "
                                 "techniques render whole shots")
        params = params if params is not None else self.params()
        unknown = [g for g in guides if g not in self.guides]
        if unknown:
            raise ParameterError(f"{self.name} takes no {' or '.join(unknown)} guide; it takes "
                                 f"{', '.join(self.guides) or 'none'}")
        given = {k: v for k, v in guides.items() if v is not None}
        if self.stochastic:
            return iter(self.fn(shot, params, seed=seed, **given))
        return iter(self.fn(shot, params, **given))

    def vector_art(self, image: np.ndarray, params: Params | None = None, *, seed=None,
                   **guides: Any) -> Any:
        """The technique's vector art (an object with ``to_svg() -> str``), for a technique
        registered with a *vector* function; its picture is what :meth:`run` returns."""
        if self.vector is None:
            raise ParameterError(f"{self.name} makes no vector art (no .svg output)")
        params = params if params is not None else self.params()
        return self._call(self.vector, image, params, seed, guides)

    def _call(self, fn: Callable[..., Any], image, params: Params, seed, guides: dict) -> Any:
        unknown = [g for g in guides if g not in self.guides]
        if unknown:
            raise ParameterError(f"{self.name} takes no {' or '.join(unknown)} guide; it takes "
                                 f"{', '.join(self.guides) or 'none'}")
        given = {k: v for k, v in guides.items() if v is not None}
        from .guides import resolve_guides  # guides made from the input (salience emphasis)

        given = resolve_guides(given, image)
        if self.stochastic:
            return fn(image, params, seed=seed, **given)
        return fn(image, params, **given)


def register(
    name: str,
    *,
    params: type[Params],
    kind: str = "image",
    references: list[str] | tuple[str, ...] = (),
    render: Callable[..., Any] | None = None,
    painting: Callable[..., Any] | None = None,
    vector: Callable[..., Any] | None = None,
    paints_beside: bool = False,
) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """Class the decorated function as technique *name*; returns the function unchanged.

    The function's first docstring line becomes the summary.  *references* are keys of the
    bibliography (:mod:`brushwork.references`); an unknown key is an error here, at
    registration.  The docstring gets every field of *params* in its numpydoc ``Parameters``
    section and a ``References`` section (:mod:`brushwork.docstrings`), so that neither is
    written by hand.

    A ``kind="strokes"`` technique returns a :class:`~brushwork.strokes.StrokeSet` and names its
    *render* function, ``render(strokes, params, *, seed, source) -> image`` (``source`` is the
    input photo), which :meth:`Technique.run` applies; front ends export the stroke set itself
    as SVG or JSON.  A painter that composites its picture anyway may name a *painting*
    function too: the technique's arguments, returning ``(strokes, picture)``; ``run`` then
    calls ``render(strokes, params, seed=, source=, canvas=picture)``.

    An ``image`` technique whose picture is drawn from vector art (the region techniques'
    flat regions and outlines) names its *vector* function: the technique's arguments,
    returning an object with ``to_svg() -> str``; front ends write it for an ``.svg`` output
    (:meth:`Technique.vector_art`).

    *paints_beside* (a ``strokes`` technique) declares that its painting may run on a thread
    beside another that runs parallel kernels, under :func:`brushwork.jit.serial_kernels`:
    every parallel kernel it calls goes through :func:`~brushwork.jit.for_thread` or
    :func:`~brushwork.jit.sized` (numba's pool takes one caller at a time: a second one at
    once aborts the process).  The carried video methods then paint its fresh paintings in
    two halves at once (:mod:`brushwork.video._carried`): declare it where the fresh
    painting is a large part of a carried frame (pen and ink's streamlines, Hertzmann's
    layers; not Haeberli's dabs).  tests/test_registry.py paints each such technique, every
    preset and parameter choice, beside a busy thread.
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    if (kind == "strokes") != (render is not None):
        raise ValueError("a 'strokes' technique needs a render function, and only it takes one")
    if painting is not None and kind != "strokes":
        raise ValueError("only a 'strokes' technique takes a painting function")
    if vector is not None and kind != "image":
        raise ValueError("only an 'image' technique takes a vector function")
    if paints_beside and kind != "strokes":
        raise ValueError("only a 'strokes' technique paints beside")
    if not (isinstance(params, type) and issubclass(params, Params)):
        raise TypeError("params must be a Params subclass")
    cited = cite_all(references)

    def decorate(fn: Callable[..., Any]) -> Callable[..., Any]:
        if name in _REGISTRY and _REGISTRY[name].fn is not fn:
            raise ValueError(f"technique {name!r} is registered twice")
        doc = inspect.getdoc(fn) or ""
        summary = doc.strip().splitlines()[0] if doc.strip() else name
        if name not in _REGISTRY:  # a module imported twice must not document itself twice
            fn.__doc__ = technique_docstring(fn.__doc__, params, kind, cited)
        from .guides import guides_of

        stochastic = "seed" in inspect.signature(fn).parameters
        params.__technique__ = name
        _REGISTRY[name] = Technique(name, fn, params, kind, summary, cited, stochastic,
                                    render, guides_of(fn), painting, vector,
                                    paints_beside=bool(paints_beside))
        return fn

    return decorate


def _room_modules():
    """Every public module of the technique rooms, in order (their names, not imported)."""
    for room in _ROOMS:
        try:
            pkg = importlib.import_module(f"brushwork.{room}")
        except ModuleNotFoundError:
            continue
        for mod in pkgutil.iter_modules(pkg.__path__):
            if not mod.name.startswith("_"):
                yield f"brushwork.{room}.{mod.name}"


@functools.cache
def _discover() -> None:
    """Import every public module of the technique rooms so their ``@register`` runs."""
    for name in _room_modules():
        importlib.import_module(name)


def _discover_until(name: str) -> None:
    """Import the rooms' modules in order only until technique *name* is registered (the
    command line needs one technique; importing all of them costs ~0.2 s of start-up)."""
    if name in _REGISTRY:
        return
    for module in _room_modules():
        importlib.import_module(module)
        if name in _REGISTRY:
            return


def techniques() -> dict[str, Technique]:
    """All registered techniques by name, sorted."""
    _discover()
    return dict(sorted(_REGISTRY.items()))


def get_technique(name: str) -> Technique:
    """The technique called *name* (without a preset), or UnknownTechniqueError."""
    _discover_until(name)
    if name in _REGISTRY:
        return _REGISTRY[name]
    table = techniques()
    try:
        return table[name]
    except KeyError:
        raise UnknownTechniqueError(
            f"unknown technique '{name}'{suggest(name, table)}; "
            f"available: {', '.join(table)} (see `brushwork list`)") from None


def resolve(spec: str) -> tuple[Technique, str | None]:
    """Split ``"name[:preset]"`` and check both exist."""
    name, _, preset = spec.partition(":")
    tech = get_technique(name.strip())
    preset = preset.strip() or None
    if preset is not None:
        tech.preset(preset)
    return tech, preset


def load_config(path) -> dict[str, Any]:
    """Parameter values from a TOML config file (top-level keys or a ``[params]`` table);
    the file's other request settings are :func:`brushwork.request.load_request_config`'s."""
    from .request import load_request_config

    return load_request_config(path)["params"]


def stylize(image, spec: str, *, seed=0, **params: Any):
    """Stylize a contract image with technique ``"name[:preset]"``.

    Parameters
    ----------
    image : numpy.ndarray
        float32 (or float64) ``(H, W)`` or ``(H, W, 3)`` array with values in [0, 1].
    spec : str
        Technique name, optionally with a preset: ``"abstraction:toon"``.
    seed : int or None
        Seed of stochastic techniques (ignored by deterministic ones); the same seed gives
        the same picture (default 0); None draws a fresh one.
    **params
        Parameter values; they override the preset's.  The painters' user guidance
        (``orientation=``, ``emphasis=``, ``placements=``: :mod:`brushwork.guides`) is passed the
        same way, as arrays (or file paths, read as the CLI reads them).

    Returns
    -------
    numpy.ndarray
        The stylized image, float32 in [0, 1].
    """
    from .guides import GUIDES, read_guide
    from .image import check_image

    if not isinstance(spec, str) or not spec.strip():
        swapped = " (the image comes first)" if isinstance(image, str) else ""
        raise ParameterError("stylize(image, spec): spec must be a technique name such as "
                             f"'abstraction' or 'abstraction:toon', got {_shown(spec)}{swapped}")
    tech, preset = resolve(spec)
    guides = {k: params.pop(k) for k in list(params) if k in GUIDES and k in tech.guides}
    p = tech.resolve(preset, params)
    if guides:
        shape = check_image(image).shape[:2]
        guides = {k: read_guide(k, v, shape) for k, v in guides.items() if v is not None}
    return tech.run(image, p, seed=seed, **guides)


def _shown(value: Any) -> str:
    """A value for a one-line message: its repr, or its type for a big object (an array)."""
    text = repr(value)
    return text if len(text) <= 60 and "\n" not in text else f"a {type(value).__name__}"
