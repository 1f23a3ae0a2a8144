"""numba set-up: the first run says it compiles; the next run loads kernels from the disk cache."""

import os
import subprocess
import sys

SCRIPT = """
import logging, sys
logging.basicConfig(stream=sys.stderr, level=logging.INFO, format="%(name)s: %(message)s")
import numpy as np
from brushwork.image import rgb_to_lab
from brushwork import jit
rgb_to_lab(np.zeros((4, 4, 3), np.float32))
print(f"compile_seconds={jit.compile_seconds():.3f}")
import numba
print("layer", numba.config.THREADING_LAYER)
"""


def _run(cache_dir):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache_dir))
    return subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True,
                          env=env, timeout=300, check=True)


def test_first_run_announces_compilation_second_run_uses_cache(tmp_path):
    first = _run(tmp_path)
    assert "compiling numba kernels" in first.stderr
    assert float(first.stdout.split("compile_seconds=")[1].split()[0]) > 0
    assert any(tmp_path.rglob("*.nbi")), "the index of the cached kernel is on disk"
    second = _run(tmp_path)
    assert "compiling" not in second.stderr
    assert "compile_seconds=0.000" in second.stdout
    assert "layer workqueue" in second.stdout


PIXELS = """
import hashlib
import numpy as np
from skimage import data
import brushwork
img = brushwork.as_float32(data.astronaut()[100:164, 150:214])
out = brushwork.stylize(img, "kuwahara:anisotropic")
print(hashlib.sha1(np.ascontiguousarray(out).tobytes()).hexdigest())
"""


def test_a_kernel_compiled_in_this_process_gives_the_pixels_of_the_cached_one(tmp_path):
    """The first run of a technique (its kernels compiled in the process) and every later run
    (loaded from the cache) give the same bytes.  With LLVM free to reassociate float sums
    they did not: the anisotropic Kuwahara filter, whose helpers are inlined, differed by up to
    1e-4 on most pixels between the two (see jit.py)."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    runs = [subprocess.run([sys.executable, "-c", PIXELS], capture_output=True, text=True,
                           env=env, timeout=600, check=True).stdout.strip() for _ in range(2)]
    assert any(tmp_path.rglob("*.nbi"))
    assert runs[0] == runs[1]


def test_loading_kernels_skips_numbas_blas_probe_but_linear_algebra_still_compiles():
    """numba probes for a BLAS by importing scipy.linalg (0.2-0.3 s of every cold run); jit.py
    skips the probe, and a kernel using np.dot still compiles and runs."""
    code = """
import sys
import numpy as np
from brushwork.filters.kuwahara import kuwahara
kuwahara(np.zeros((8, 8, 3), np.float32), method="classic")
print("after kernel", "scipy.linalg" in sys.modules)
import numba
dot = numba.njit(lambda a, b: np.dot(a, b))
print("dot", dot(np.ones((2, 2)), np.ones((2, 2)))[0, 0])
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300, check=True).stdout
    assert "after kernel False" in out
    assert "dot 2.0" in out


def test_importing_every_technique_loads_no_numba_until_a_kernel_runs():
    """Kernels are bound on first call (jit.LazyKernel): listing the techniques, which imports
    every room, costs no numba start-up (0.3-0.5 s); running one loads numba, and a kernel
    calling kernels of another module (the image analogy's PatchMatch) works."""
    code = """
import sys
import numpy as np
from brushwork.registry import techniques, stylize
from brushwork import jit
names = techniques()
print("listed", len(names) > 25, "numba" in sys.modules, jit.numba_loaded())
img = np.random.default_rng(0).random((24, 24, 3), dtype=np.float32)
stylize(img, "kuwahara:classic")
print("ran", "numba" in sys.modules, jit.numba_loaded())
from brushwork.analogies import nearest_neighbour_field
field = nearest_neighbour_field(img, img[::-1].copy(), patch_radius=1, iterations=2)
print("field", field.field.shape)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300, check=True).stdout
    assert "listed True False False" in out
    assert "ran True True" in out
    assert "field (24, 24, 2)" in out


LIGHT = """
import sys
import numpy as np
import brushwork
img = np.random.default_rng(0).random((40, 40, 3), dtype=np.float32)
out = brushwork.stylize(img, "kuwahara:classic", radius=3)
print("sum", float(out.astype(np.float64).sum()))
print("registries", [m for m in ("numba.typed.typeddict", "numba.np.random.generator_methods",
                                 "numba.np.linalg", "numba.np.arraymath") if m in sys.modules])
import numba
from numba import typed, types
@numba.njit
def tally(a):
    d = typed.Dict.empty(types.int64, types.int64)
    for v in a:
        d[v] = d.get(v, 0) + 1
    return len(d), np.random.randint(1, 2)
print("compiled later", tally(np.array([1, 1, 2, 5])))
"""


def test_a_cached_kernel_loads_without_numbas_lowering_registries(tmp_path):
    """Loading a kernel from the disk cache does not build numba's whole CPU target (0.3-0.45 s
    of a cold run: typed containers, random generators, linear algebra...; jit._load_cached).
    The first run compiles (and builds it); the second loads the same machine code with none of
    those modules imported, gives the same pixels, and a kernel compiled after it, using typed
    dicts and NumPy's random module, still compiles and runs."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    first, second = (subprocess.run([sys.executable, "-c", LIGHT], capture_output=True,
                                    text=True, env=env, timeout=600, check=True).stdout
                     for _ in range(2))
    assert "numba.typed.typeddict" in first  # compiling refreshes the whole target
    assert "registries []" in second
    assert first.split("registries")[0] == second.split("registries")[0]  # same pixels
    assert "compiled later (3, 1)" in second


def test_a_cached_kernel_is_compiled_again_when_a_kernel_it_calls_changes(tmp_path):
    """numba inlines the kernels a kernel calls; its own cache stamp (its file's time and
    size) would keep the old callee after an upgrade that changed only the callee's file
    (jit._stamp_with_dependencies)."""
    pkg = tmp_path / "brushwork_deptest"  # outside the package: the kernels are the test's
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    callee = pkg / "callee.py"
    callee.write_text("from brushwork.jit import kernel\n\n@kernel\ndef f(x):\n"
                      "    return x + 1\n")
    (pkg / "caller.py").write_text("from brushwork.jit import kernel\nfrom .callee import f\n\n"
                                   "@kernel\ndef g(x):\n    return f(x) * 2\n")
    code = ("import sys; sys.path.insert(0, sys.argv[1])\n"
            "from brushwork_deptest.caller import g\nprint(g(10))\n")
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))

    def run():
        return subprocess.run([sys.executable, "-c", code, str(tmp_path)], capture_output=True,
                              text=True, env=env, timeout=300, check=True).stdout.strip()

    assert run() == "22"
    assert run() == "22"  # from the cache
    callee.write_text("from brushwork.jit import kernel\n\n@kernel\ndef f(x):\n"
                      "    return x + 2\n\n\n")  # another size, whatever the clock says
    assert run() == "24"


def _every_call(monkeypatch, items: int):
    """The orientation fill and bilinear samples (every kernel called through jit.sized), in
    parallel (*items* 0) or by the serial twins (*items* huge)."""
    import numpy as np
    from skimage import data

    import brushwork
    from brushwork import jit
    from brushwork.fields.orientation import fill_orientation
    from brushwork.strokes.litwinowicz import bilinear_colors

    monkeypatch.setattr(jit, "PARALLEL_ITEMS", items)
    img = brushwork.as_float32(data.astronaut()[80:176, 140:268])
    rng = np.random.default_rng(3)
    angle = rng.uniform(0, np.pi, img.shape[:2])
    tangent = np.stack([np.cos(angle), np.sin(angle)], -1).astype(np.float32)
    known = rng.random(img.shape[:2]) < 0.02
    x = rng.uniform(-2, 130, 500).astype(np.float32)
    y = rng.uniform(-2, 98, 500).astype(np.float32)
    return [fill_orientation(tangent, known), fill_orientation(tangent, ~known),
            bilinear_colors(img, x, y)]


def test_a_kernels_serial_twin_gives_the_bits_of_the_parallel_kernel(monkeypatch):
    """jit.sized runs a parallel kernel's serial twin for calls with little work (a launch of
    the thread pool costs more); the twin is the same function without ``prange`` threads and
    must give the same bits, so the size of a call never changes a picture.  (Not every
    kernel's does: with the fast-math flags, LLVM vectorizes the two differently, and the
    twins of the stroke flattening, the render's segment table and Hertzmann's kernels were a
    rounding off; those are not called through sized.)"""
    from brushwork import jit

    parallel = _every_call(monkeypatch, 0)
    serial = _every_call(monkeypatch, 1 << 62)
    for a, b in zip(parallel, serial):
        assert a.dtype == b.dtype and a.shape == b.shape
        assert a.tobytes() == b.tobytes()
    twins = {twin.py_func.__qualname__ for _, twin in jit._TWINS.values()}
    assert {"jacobi_step_serial", "restrict_serial", "doubled_angle_serial",
            "tangent_from_doubled_serial", "sample_rgb_serial"} <= twins


def test_sized_picks_the_twin_below_the_threshold_only():
    from brushwork import jit
    from brushwork.strokes import _sampling_kernels as K

    assert jit.sized(K.sample_rgb, jit.PARALLEL_ITEMS) is K.sample_rgb
    twin = jit.sized(K.sample_rgb, jit.PARALLEL_ITEMS - 1)
    assert twin is jit.sized(K.sample_rgb, 10)  # made once
    assert twin.py_func.__qualname__ == "sample_rgb_serial"
    assert "parallel" not in twin._options



TWINS = """
import numpy as np
from brushwork import jit
from brushwork.strokes.litwinowicz import bilinear_colors
bilinear_colors(np.zeros((4, 4, 3), np.float32), np.zeros(3, np.float32), np.zeros(3, np.float32))
(k, twin), = jit._TWINS.values()
print("before", len(twin.signatures), len(k.signatures))
jit.compile_parallel_of_twins()
print("after", set(twin.signatures) <= set(k.signatures))
"""


def test_warmup_compiles_the_parallel_kernels_whose_twins_ran():
    """brushwork warmup renders tiny pictures, which run only the serial twins; it then
    compiles their parallel kernels too (jit.compile_parallel_of_twins, at the end of each
    warmup task), so a first full-sized picture compiles nothing."""
    out = subprocess.run([sys.executable, "-c", TWINS], capture_output=True, text=True,
                         timeout=600, check=True).stdout
    assert "before 1 0" in out  # a small call ran the twin alone
    assert "after True" in out
