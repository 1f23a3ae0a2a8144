"""Speed of brushwork against its peers, measured side by side in one process.

    python benchmarks/run.py [--write BENCHMARKS.md] [--repeat 9]

Cases come from this file (the foundation: abstraction, structure tensor, ETF) and from every
``benchmarks/bench_*.py`` module, each of which defines ``cases()`` yielding
``(what, size_name, photo_name, ours, peer_name, peer)`` with ``ours``/``peer`` zero-argument
callables (``peer_name``/``peer`` may be None).  Helpers for them: :func:`photo`, ``SIZES``.

Every case is warmed up once (numba compiles or loads its cache, OpenCV allocates), then timed
``--repeat`` times in alternation with its peer, so both see the same machine load; the table
reports medians and the ratio peer / ours (above 1: we are faster).  Whole-process timings run
the installed ``brushwork`` command in a subprocess.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np
from skimage import data, feature

import brushwork
from brushwork.fields import edge_tangent_flow, structure_tensor, tensor_eigen
from brushwork.image import as_float32
from brushwork.io.images import write_image

SIZES = {"640x480": (640, 480), "1024x1024": (1024, 1024)}
BIG = {"2048x2048": (2048, 2048)}  # for linear-scaling checks
PHOTOS = ("astronaut", "coffee")


def stolen() -> float:
    """CPU seconds the hypervisor gave to other guests so far (``steal`` in /proc/stat; 0
    where there is none): on a virtual machine a run that lost many took longer for it."""
    try:
        with open("/proc/stat") as f:
            fields = f.readline().split()
        return int(fields[8]) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return 0.0


def photo(name: str, size: tuple[int, int]) -> np.ndarray:
    img = getattr(data, name)()
    return as_float32(cv2.resize(img, size, interpolation=cv2.INTER_AREA))


def timed(fn, repeat: int) -> list[float]:
    out = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return out


def side_by_side(ours, peer, repeat: int) -> tuple[float, float | None]:
    ours()
    if peer:
        peer()
    t_ours, t_peer = [], []
    for _ in range(repeat):  # alternate so drifting machine load hits both alike
        t_ours += timed(ours, 1)
        if peer:
            t_peer += timed(peer, 1)
    return statistics.median(t_ours), (statistics.median(t_peer) if peer else None)


def print_table(cases, repeat: int) -> None:
    """Print *cases* (``(what, size, photo, ours, peer name, peer)`` tuples) as a Markdown table,
    each timed side by side with its peer: what a single ``bench_*.py`` prints when run alone."""
    print("| what | size | photo | ours (ms) | peer | peer (ms) | ratio |")
    print("|---|---|---|---:|---|---:|---:|")
    for what, size, name, ours, peer_name, peer in cases:
        t_ours, t_peer = side_by_side(ours, peer, repeat)
        ratio = f"{t_peer / t_ours:.2f}x" if t_peer else "-"
        peer_ms = f"{t_peer * 1e3:.0f}" if t_peer else "-"
        print(f"| {what} | {size} | {name} | {t_ours * 1e3:.0f} | {peer_name or '-'} | "
              f"{peer_ms} | {ratio} |", flush=True)


def run_alone(cases, description: str | None = None) -> None:
    """``main()`` of a ``bench_*.py`` run by itself: ``--repeat N``, then :func:`print_table`."""
    import argparse

    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("--repeat", type=int, default=5)
    print_table(cases(), ap.parse_args().repeat)


def load_case_modules() -> list:
    """The ``bench_*.py`` modules beside this file, imported in name order."""
    mods = []
    for path in sorted(Path(__file__).parent.glob("bench_*.py")):
        spec = importlib.util.spec_from_file_location(path.stem, path)
        mod = importlib.util.module_from_spec(spec)
        sys.modules[path.stem] = mod
        spec.loader.exec_module(mod)
        mods.append(mod)
    return mods


def all_cases(only: str | None = None):
    groups = [foundation_cases] + [m.cases for m in load_case_modules()]
    for group in groups:
        for case in group():
            if only is None or only in case[0]:
                yield case


def foundation_cases():
    for size_name, size in SIZES.items():
        for name in PHOTOS:
            img = photo(name, size)
            u8 = np.ascontiguousarray((img * 255 + 0.5).astype(np.uint8)[..., ::-1])  # BGR for OpenCV
            yield (f"abstraction (toon)", size_name, name,
                   lambda img=img: brushwork.stylize(img, "abstraction:toon"),
                   "cv2.stylization", lambda u8=u8: cv2.stylization(u8))
            gray = img.mean(axis=2)
            yield ("structure tensor + eigen (sigma 2)", size_name, name,
                   lambda img=img: tensor_eigen(structure_tensor(img, sigma_smooth=2.0)),
                   "skimage.feature.structure_tensor + eigvals",
                   lambda g=gray: feature.structure_tensor_eigenvalues(
                       feature.structure_tensor(g, sigma=2.0, order="rc")))
            yield ("edge tangent flow (r 5, 3 iterations)", size_name, name,
                   lambda img=img: edge_tangent_flow(img, radius=5, iterations=3), None, None)


def process_timings(repeat: int) -> list[str]:
    """Wall time of `brushwork run abstraction` on a 1 MP photo, cold (fresh cache) and warm."""
    exe = Path(sys.executable).with_name("brushwork")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        src = write_image(Path(tmp) / "photo.png", photo("astronaut", (1024, 1024)))
        out = Path(tmp) / "out.png"
        cmd = [str(exe), "--quiet", "run", "abstraction", str(src), str(out)]
        cold_env = dict(os.environ, NUMBA_CACHE_DIR=str(Path(tmp) / "numba-cache"))
        t = time.perf_counter()
        subprocess.run(cmd, check=True, env=cold_env)
        cold = time.perf_counter() - t
        subprocess.run(cmd, check=True)  # make sure the ordinary cache is warm
        warm = statistics.median(
            timed(lambda: subprocess.run(cmd, check=True), max(3, repeat // 2)))
        t = time.perf_counter()
        subprocess.run([str(exe), "--help"], check=True, capture_output=True)
        help_s = time.perf_counter() - t
    rows.append(f"| `brushwork run abstraction` 1024x1024 PNG, first run (compiles kernels) | {cold:.2f} s |")
    rows.append(f"| `brushwork run abstraction` 1024x1024 PNG, numba cache warm | {warm:.2f} s |")
    rows.append(f"| `brushwork --help` | {help_s:.2f} s |")
    return rows


KEPT = "<!-- the sections below are written by hand or by other scripts; make bench keeps them -->"


def _kept(path: Path) -> str:
    """The part of an existing report from the :data:`KEPT` marker on (analyses, quality
    tables of other benchmarks), so that rewriting the timings does not drop them."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError:
        return ""
    at = text.find(KEPT)
    return "" if at < 0 else "\n" + text[at:]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--write", type=Path, help="write the markdown report to this file")
    ap.add_argument("--repeat", type=int, default=9)
    ap.add_argument("--only", help="run only the cases whose name contains this text")
    args = ap.parse_args()

    lines = [
        "# Benchmarks",
        "",
        "Written by `make bench` (`benchmarks/run.py`). Medians of "
        f"{args.repeat} runs after a warm-up, ours and the peer alternating in one process; "
        "ratio = peer time / our time (above 1: brushwork is faster). Absolute times drift "
        "30-60 % with the machine's load; compare ratios.",
        "",
        f"Machine: {os.cpu_count()} cores, {platform.machine()}, Python {platform.python_version()}, "
        f"numpy {np.__version__}, OpenCV {cv2.__version__}, brushwork {brushwork.__version__}. "
        f"Load average at the start: {os.getloadavg()[0]:.1f} (above ~0.5 the machine was shared "
        "and absolute times are inflated; ratios measured side by side still hold).",
        "",
        "| what | size | photo | ours (ms) | peer | peer (ms) | ratio | ours (fps) |",
        "|---|---|---|---:|---|---:|---:|---:|",
    ]
    for what, size, name, ours, peer_name, peer in all_cases(args.only):
        t_ours, t_peer = side_by_side(ours, peer, args.repeat)
        ratio = f"{t_peer / t_ours:.1f}x" if t_peer else "-"
        lines.append(f"| {what} | {size} | {name} | {t_ours * 1e3:.1f} | {peer_name or '-'} | "
                     f"{t_peer * 1e3 if t_peer else float('nan'):.1f} | {ratio} | {1 / t_ours:.1f} |"
                     .replace("| nan |", "| - |"))
        print(lines[-1], flush=True)
    if args.only is None:
        lines += ["", "## Whole process", "", "| command | wall time |", "|---|---:|"]
        lines += process_timings(args.repeat)
        print("\n".join(lines[-3:]))
    lines += ["", "Goals (issue 2): `abstraction` at 640x480 at 20 fps or more and at least 5x "
              "faster than `cv2.stylization`; `brushwork run abstraction` on a 1 MP photo under 2 s "
              "with a warm numba cache.", ""]
    if args.write and args.only is None:  # a partial run never overwrites the report
        args.write.write_text("\n".join(lines) + _kept(args.write))


if __name__ == "__main__":
    main()
