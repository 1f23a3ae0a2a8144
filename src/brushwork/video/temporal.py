"""Temporal methods: how a technique made for one picture is carried through a video.

The stylizer protocol
---------------------
A *stylizer* turns a stream of original frames into stylized frames.  It has

``reset(frame) -> frame``
    Start anew on *frame*: the first frame of a shot (the driver calls it at every scene cut).
``step(frame, motion) -> frame``
    The next frame of the shot, with the :class:`~brushwork.video.motion.Motion` from the
    previous *original* frame to this one (``motion.backward`` on this frame's grid,
    ``motion.valid`` where it is reliable).
``uses_motion`` (optional attribute, default True)
    False tells the driver not to estimate flow for it; ``step`` then gets ``motion=None``.
``get_state() -> dict`` and ``set_state(dict)``
    Everything ``step`` depends on, so a render killed after frame t and resumed from the saved
    state gives the same frames as one that never stopped.  Values are NumPy arrays or plain
    JSON values (numbers, strings, lists, dicts: e.g. ``StrokeSet.to_dict()`` or a
    ``Generator``'s ``bit_generator.state``).

A stylizer never reads files and never estimates flow: the driver
(:mod:`brushwork.video.driver`: plan, render_shot, assemble) owns I/O, flow, scene cuts,
progress and resume.  Each shot gets a stylizer of its own (``first_index`` its first frame),
so shots can be rendered apart; ``reset`` must therefore not depend on earlier shots.
Frames are contract images (float32 RGB in [0, 1]); what a stylizer returns is checked and
made RGB.  The driver copies each returned frame before encoding it in the background.  A
stylizer with a ``defer_render`` attribute (the stroke methods) has it set by the driver
(unless debug views are asked for); its ``reset`` and ``step`` may then return a
:class:`concurrent.futures.Future` of the frame, rendered on a worker thread while the next
frame's work goes on (:func:`~._pipeline.render_beside`), which the driver hands to the encoder.

Temporal methods
----------------
A temporal method is a named stylizer class declared once with :func:`register_temporal`,
with its own :class:`~brushwork.params.Params` (the CLI options ``--<method>-<param>`` are
derived from them), the technique kinds it applies to, and a rank: the default method of a
kind is the highest-ranked coherent one registered for it (never ``per-frame``).  The class is
built as ``cls(technique, params, options, seed=seed, first_index=index)``: the registered
:class:`~brushwork.registry.Technique`, its validated parameters, the method's own validated
parameters, the base seed (an int) and the index of the first frame it will see in the input
video (frames are numbered from there on, also across resets).

Here: ``per-frame`` (the naive baseline; a fresh seed per frame) and ``whole-shot`` (the one
method of techniques of kind ``"video"``, which render whole shots: :mod:`.shot`);
``flow-blend`` (filters) is in :mod:`.flow_blend`.  A method that must see the whole shot
before its first frame (``whole_shot = True``) implements ``render_shot(shot)`` instead of
the protocol above (:mod:`.shot`).  The stroke methods (``litwinowicz``, ``paint-over``, ``hays-essa``)
register themselves the same way from their own modules in this package, with
``kinds=("strokes",)`` and a rank above ``flow-blend``'s, which makes them the default for
stroke techniques as soon as they exist.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

from ..errors import InputError, ParameterError, suggest
from ..image import check_image, to_rgb
from ..params import Params

__all__ = ["Stylizer", "TemporalMethod", "register_temporal", "temporal_methods",
           "get_temporal", "default_temporal", "make_stylizer", "frame_seed", "run_technique",
           "PerFrame", "PerFrameParams", "WholeShot", "WholeShotParams", "video_guides"]


@runtime_checkable
class Stylizer(Protocol):
    """What the driver needs of a temporal method (see the module's docstring)."""

    def reset(self, frame: np.ndarray) -> np.ndarray: ...

    def step(self, frame: np.ndarray, motion) -> np.ndarray: ...

    def get_state(self) -> dict[str, Any]: ...

    def set_state(self, state: Mapping[str, Any]) -> None: ...


@dataclass(frozen=True)
class TemporalMethod:
    """A registered temporal method."""

    name: str
    cls: Callable[..., Stylizer]
    params: type[Params]
    kinds: tuple[str, ...]
    summary: str
    rank: int
    coherent: bool
    references: tuple = ()
    techniques: tuple[str, ...] = ()  # non-empty: only these techniques (and their default)
    guides: tuple[str, ...] = ()  # user guides the method reads (its class's ``guides``)

    def applies_to(self, technique) -> bool:
        """Whether this method can carry *technique* (a Technique) through a video."""
        return technique.kind in self.kinds and (not self.techniques or
                                                 technique.name in self.techniques)

    def check(self, technique) -> None:
        """ParameterError unless this method applies to *technique*'s kind."""
        if technique.kind not in self.kinds:
            raise ParameterError(f"temporal method '{self.name}' applies to {'/'.join(self.kinds)}"
                                 f" techniques; '{technique.name}' is a {technique.kind} technique")
        if not self.applies_to(technique):
            raise ParameterError(f"temporal method '{self.name}' applies to "
                                 f"{', '.join(self.techniques)} only, not '{technique.name}'")

    def options(self, options=None) -> Params:
        """The method's parameters validated (a Params, a mapping or None)."""
        return options if isinstance(options, self.params) else \
            self.params.from_call(options, {})

    def create(self, technique, params: Params | None = None, options=None, *, seed: int = 0,
               first_index: int = 0) -> Stylizer:
        """A stylizer of this method for *technique* (a Technique) with its *params*."""
        self.check(technique)
        p = params if params is not None else technique.params()
        return self.cls(technique, p, self.options(options), seed=int(seed),
                        first_index=int(first_index))


_METHODS: dict[str, TemporalMethod] = {}


def register_temporal(name: str, *, params: type[Params], kinds: tuple[str, ...], rank: int = 0,
                      coherent: bool = True, references=(), techniques: tuple[str, ...] = ()):
    """Class decorator: register a stylizer class as temporal method *name*.

    Parameters
    ----------
    params : Params subclass
        The method's own parameters.
    kinds : tuple of str
        Technique kinds it applies to ("image", "strokes", "video").
    rank : int
        Preference as a default: the highest-ranked coherent method of a kind is its default.
    coherent : bool
        False only for baselines (``per-frame``), which are never a default.
    references : sequence of :class:`~brushwork.registry.Reference`
        The papers it follows; appended to the class docstring as a numpydoc ``References``
        section and listed by ``brushwork list``.
    techniques : tuple of str
        Non-empty for a method made for some techniques only (``texture-advection`` carries
        ``watercolor``'s textures): it applies to those alone and is their default.

    A whole-shot class may name the user guides it reads (``guides = ("mask",)``, names of
    :data:`brushwork.guides.GUIDES`): a video request with that method then accepts them for
    any technique, and the method reads them with ``shot.guide(name)``.
    """
    def decorate(cls):
        if name in _METHODS and _METHODS[name].cls is not cls:
            raise ValueError(f"temporal method {name!r} is registered twice")
        doc = " ".join((inspect.getdoc(cls) or name).split("\n\n")[0].split())  # 1st paragraph
        if references:
            cites = "\n".join(f"    .. [{i}] {r}" for i, r in enumerate(references, 1))
            cls.__doc__ = (cls.__doc__ or "").rstrip() + "\n\n    References\n    ----------\n" + \
                cites + "\n"
        params.__technique__ = name
        _METHODS[name] = TemporalMethod(name, cls, params, tuple(kinds), doc, rank, coherent,
                                        tuple(references), tuple(techniques),
                                        tuple(getattr(cls, "guides", ())))
        return cls
    return decorate


def temporal_methods() -> dict[str, TemporalMethod]:
    """Every registered temporal method by name (discovers the video room's modules)."""
    from .. import registry

    registry.techniques()  # imports brushwork.video.*, where the methods register
    return dict(sorted(_METHODS.items()))


def get_temporal(name: str) -> TemporalMethod:
    """The temporal method called *name*, or ParameterError naming the choices."""
    table = temporal_methods()
    try:
        return table[name]
    except KeyError:
        raise ParameterError(f"unknown temporal method '{name}'{suggest(name, table)}; "
                             f"available: {', '.join(table)}") from None


def video_guides(technique) -> dict[str, tuple[str, ...]]:
    """The guides temporal methods that apply to *technique* (a Technique) read, beyond its
    own: guide name -> the methods that read it."""
    out: dict[str, list[str]] = {}
    for m in temporal_methods().values():
        if m.applies_to(technique):
            for g in m.guides:
                if g not in technique.guides:
                    out.setdefault(g, []).append(m.name)
    return {g: tuple(ms) for g, ms in out.items()}


def default_temporal(kind: str, technique: str | None = None) -> str:
    """Name of the best coherent temporal method for a technique kind (and, given its name,
    for *technique*: a method made for it comes first)."""
    fits = [m for m in temporal_methods().values() if kind in m.kinds and m.coherent and
            (not m.techniques or technique in m.techniques)]
    if not fits:
        raise ParameterError(f"no temporal method applies to {kind} techniques")
    return max(fits, key=lambda m: (technique in m.techniques, m.rank, m.name)).name


def make_stylizer(technique, params=None, temporal: str | None = None, options=None, *,
                  seed: int | None = None, first_index: int = 0) -> Stylizer:
    """A stylizer for *technique* (a Technique or ``"name[:preset]"``).

    *params* are the technique's (a Params, a mapping layered over the preset, or None);
    *temporal* defaults to :func:`default_temporal` of the technique's kind; *options* are the
    method's parameters; *seed* None means 0 (a video render is always reproducible).
    """
    from .. import registry

    if isinstance(technique, str):
        technique, preset = registry.resolve(technique)
    else:
        preset = None
    if not isinstance(params, Params):
        params = technique.resolve(preset, params)
    method = get_temporal(temporal or default_temporal(technique.kind, technique.name))
    return method.create(technique, params, options, seed=0 if seed is None else seed,
                         first_index=first_index)


def frame_seed(seed: int, index: int) -> int:
    """The seed of frame *index* of a render with base *seed*: independent streams per frame,
    the same on every run."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ParameterError(f"seed must be a non-negative integer, got {seed!r}")
    return int(np.random.SeedSequence([int(seed), int(index)]).generate_state(1, np.uint32)[0])


def run_technique(technique, frame: np.ndarray, params, seed: int) -> np.ndarray:
    """Run an image technique on one frame and return an RGB contract frame of its size."""
    out = technique.run(frame, params, seed=seed)
    if not isinstance(out, np.ndarray):
        raise InputError(f"technique '{technique.name}' returned {type(out).__name__}, not an "
                         "image; it cannot be used on video frame by frame")
    img = to_rgb(check_image(out, name=f"output of '{technique.name}'"))
    if img.shape[:2] != frame.shape[:2]:
        raise InputError(f"technique '{technique.name}' returned {img.shape[1]} x "
                         f"{img.shape[0]} pixels for a {frame.shape[1]} x {frame.shape[0]} frame")
    return img


class PerFrameParams(Params):
    """The per-frame method has no parameters of its own."""


@register_temporal("per-frame", params=PerFrameParams, kinds=("image", "strokes"),
                   coherent=False)
class PerFrame:
    """Each frame stylized on its own with a fresh seed (the naive baseline: it flickers)."""

    uses_motion = False

    def __init__(self, technique, params, options=None, *, seed: int = 0, first_index: int = 0):
        self.technique, self.params, self.seed = technique, params, seed
        self.index = first_index

    def _run(self, frame) -> np.ndarray:
        out = run_technique(self.technique, frame, self.params, frame_seed(self.seed, self.index))
        self.index += 1
        return out

    def reset(self, frame):
        return self._run(frame)

    def step(self, frame, motion):
        return self._run(frame)

    def get_state(self) -> dict[str, Any]:
        return {"index": self.index}

    def set_state(self, state) -> None:
        self.index = int(state["index"])


class WholeShotParams(Params):
    """The whole-shot method has no parameters of its own (the technique's are its)."""


@register_temporal("whole-shot", params=WholeShotParams, kinds=("video",))
class WholeShot:
    """The technique itself renders each whole shot (the method of every video technique).

    A technique of kind ``"video"`` (space-time toon, motion cues) analyses a shot as a
    volume: it gets the :class:`~brushwork.video.shot.Shot` and yields its frames
    (:meth:`brushwork.registry.Technique.render_shot`).  The user's guides of the render
    (``--mask FILE``) reach it read at the frames' size (:meth:`Shot.guide
    <brushwork.video.shot.Shot.guide>`).  Each shot gets the seed ``frame_seed(seed, first
    frame)``, so shots are independent and the same on every run.
    """

    whole_shot = True

    def __init__(self, technique, params, options=None, *, seed: int = 0, first_index: int = 0):
        self.technique, self.params, self.seed = technique, params, seed
        self.first_index = first_index

    def render_shot(self, shot):
        guides = {name: shot.guide(name) for name in self.technique.guides
                  if name in shot.guides}
        return self.technique.render_shot(shot, self.params,
                                          seed=frame_seed(self.seed, self.first_index), **guides)
