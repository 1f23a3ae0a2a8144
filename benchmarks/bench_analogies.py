"""PatchMatch, image analogies and keyframe video (loaded by run.py; or run alone: ``python
benchmarks/bench_analogies.py [--repeat 3] [--threads 2]``, which also prints the CPU seconds
of each case: on a shared machine the wall time depends on the others' load, the CPU time much
less, and CPU / threads is what an idle machine would take when the threads scale).

Goals (issue 13): a PatchMatch field at 640x480, 7x7 patches, 5 iterations, under 0.5 s;
``analogy`` at 512x512 under 30 s; keyframe video under 5 s per 640x360 frame on 2 cores.
Peers: the exact field by exhaustive search (NumPy, :func:`brushwork.analogies.
brute_force_field`) at a size it can hold, so the ratio is PatchMatch's speed-up at the same
size; there is no other open two-image guided PatchMatch to run beside it.
"""

from __future__ import annotations

import argparse
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).parent))
sys.path.insert(0, str(pathlib.Path(__file__).parents[1] / "tests"))  # helpers.clip
from run import photo, stolen  # noqa: E402

from brushwork.analogies import brute_force_field, nearest_neighbour_field  # noqa: E402


def cases():
    from brushwork.analogies.image_analogy import image_analogy
    from brushwork.registry import stylize

    a, b = photo("astronaut", (640, 480)), photo("coffee", (640, 480))
    yield ("patchmatch 7x7, 5 iterations", "640x480", "coffee->astronaut",
           lambda: nearest_neighbour_field(b, a, patch_radius=3, iterations=5), None, None)
    yield ("patchmatch 7x7, 5 iterations, 3 scales", "640x480", "coffee->astronaut",
           lambda: nearest_neighbour_field(b, a, patch_radius=3, iterations=5, scales=3),
           None, None)
    yield ("patchmatch 7x7, 5 iterations, 3 scales, fine search 8 px", "640x480",
           "coffee->astronaut",
           lambda: nearest_neighbour_field(b, a, patch_radius=3, iterations=5, scales=3,
                                           fine_search=8), None, None)
    sa, sb = photo("astronaut", (40, 30)), photo("coffee", (40, 30))
    yield ("patchmatch 7x7, 5 iterations", "40x30", "coffee->astronaut",
           lambda: nearest_neighbour_field(sb, sa, patch_radius=3, iterations=5),
           "exhaustive search (NumPy)", lambda: brute_force_field(sb, sa, patch_radius=3))
    yield _keyframe_case()
    a5, b5 = photo("astronaut", (512, 512)), photo("coffee", (512, 512))
    ap5 = stylize(a5, "kuwahara:anisotropic")
    yield ("analogy (learned kuwahara:anisotropic)", "512x512", "astronaut : coffee",
           lambda: image_analogy(a5, ap5, b5, seed=0), None, None)


def _keyframe_case():
    """One propagated frame of Big Buck Bunny at 640x360 (flow estimated beforehand; the
    ``keyframes`` method adds the flow of each frame pair, measured by bench_video)."""
    import cv2
    from helpers import clip

    from brushwork.analogies.keyframes import KeyframePropagation
    from brushwork.io.video import VideoReader
    from brushwork.registry import stylize
    from brushwork.video.motion import estimate_motion

    with VideoReader(clip("bigbuckbunny.mp4"), stop=2) as r:
        f0, f1 = (cv2.resize(f, (640, 360), interpolation=cv2.INTER_AREA) for f in r)
    kp = KeyframePropagation(f0, stylize(f0, "kuwahara:anisotropic"), seed=0)
    motion, start = estimate_motion(f0, f1), kp.get_state()

    def one_frame():
        kp.set_state(start)
        kp.step(f1, motion)

    return ("keyframe propagation, one frame (2 rounds)", "640x360", "bigbuckbunny", one_frame,
            None, None)


def _timed(fn, repeat: int) -> tuple[float, float, float]:
    """Median wall and CPU seconds of *fn* over *repeat* runs (after one warm-up run), and
    the most CPU seconds the hypervisor took from this machine during one of them (a run
    that lost much took longer for it)."""
    import statistics
    import time

    fn()
    wall, cpu, lost = [], [], []
    for _ in range(repeat):
        t, c, s = time.perf_counter(), time.process_time(), stolen()
        fn()
        wall.append(time.perf_counter() - t)
        cpu.append(time.process_time() - c)
        lost.append(stolen() - s)
    return statistics.median(wall), statistics.median(cpu), max(lost)


def main() -> None:
    import os

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--threads", type=int, default=None, help="numba threads (default: all)")
    ap.add_argument("--only", help="run only the cases whose name contains this text")
    args = ap.parse_args()
    if args.threads:
        import numba

        numba.set_num_threads(args.threads)
    print(f"load average {os.getloadavg()[0]:.1f} at the start", flush=True)
    for what, size, photo_name, ours, peer_name, peer in cases():
        if args.only and args.only not in what:
            continue
        wall, cpu, lost = _timed(ours, args.repeat)
        line = (f"{what:58s} {size:9s} {photo_name:20s} ours {wall:8.3f} s (CPU {cpu:7.3f} s, "
                f"stolen <= {lost:.2f} s)")
        if peer is not None:
            t_peer, _, _ = _timed(peer, args.repeat)
            line += f"   {peer_name} {t_peer:8.3f} s   ratio {t_peer / wall:7.1f}x"
        print(line, flush=True)
    print(f"load average {os.getloadavg()[0]:.1f} at the end", flush=True)


if __name__ == "__main__":
    main()
