"""The studio in a real browser (Playwright driving Debian's chromium, headless): a photo from
upload to a downloaded PNG that `brushwork run` with the copied command reproduces byte for
byte; guides drawn by mouse that give the CLI's picture with the downloaded guide files;
Haeberli's strokes placed by drag; a video job with its cuts and its MP4."""

from __future__ import annotations

import contextlib
import json
import shlex
import shutil

import numpy as np
from helpers import run_cli

_IDLE = ("before => !window.studio.pending && window.studio.shown === window.studio.seq "
         "&& window.studio.shown > before")
_PIXELS = """async () => {
  const img = document.querySelector('#after');
  await img.decode();
  const c = document.createElement('canvas');
  c.width = img.naturalWidth; c.height = img.naturalHeight;
  const x = c.getContext('2d'); x.drawImage(img, 0, 0);
  return Array.from(x.getImageData(0, 0, c.width, c.height).data);
}"""


def _after_change(page, action):
    """Do *action* and wait until the preview it starts is shown."""
    before = page.evaluate("window.studio.shown")
    action()
    page.wait_for_function(_IDLE, arg=before, timeout=240_000)  # a cold numba cache compiles
    assert not page.locator("#status.error").count(), page.inner_text("#status")


def _pixels(page) -> np.ndarray:
    return np.array(page.evaluate(_PIXELS), np.uint8)


def _open(page, path, technique):
    """Choose *technique* (first: no preview of the default one) and open *path*."""
    page.select_option("#technique", technique)
    page.wait_for_function("t => window.studio.schema && window.studio.schema.name === t",
                           arg=technique)
    _after_change(page, lambda: page.set_input_files("#file", str(path)))


def _drag(page, points):
    """Drag the mouse through *points* given as fractions of the shown picture."""
    box = page.locator("#before").bounding_box()
    xy = [(box["x"] + fx * box["width"], box["y"] + fy * box["height"]) for fx, fy in points]
    page.mouse.move(*xy[0])
    page.mouse.down()
    for p in xy[1:]:
        page.mouse.move(*p, steps=4)
    page.mouse.up()


def _render(page, studio):
    with page.expect_response(lambda r: r.url.endswith("/api/jobs")
                              and r.request.method == "POST") as answer:
        page.click("#render")
    job_id = answer.value.json()["id"]
    page.wait_for_selector(f".job[data-job='{job_id}'][data-state=done], "
                           f".job[data-job='{job_id}'][data-state=failed]", timeout=300_000)
    with studio.client() as c:
        job = c.get(f"/api/jobs/{job_id}").json()
    assert job["state"] == "done", job.get("error")
    job["selector"] = f".job[data-job='{job_id}']"
    return job


def _download(page, selector, folder):
    with page.expect_download() as info:
        page.click(selector)
    target = folder / info.value.suggested_filename
    info.value.save_as(target)
    return target


def _run_copied(command: str, folder):
    args = shlex.split(command)
    assert args[:2] == ["brushwork", "run"]
    r = run_cli(*args[1:], cwd=folder)
    assert r.code == 0, r.err


def _same_file(cli, studio_file):
    """The CLI's file is the studio's, byte for byte (else say how the pictures differ)."""
    if cli.read_bytes() != studio_file.read_bytes():
        from brushwork.io.images import read_image

        a, b = read_image(cli), read_image(studio_file)
        diff = np.abs(a - b) if a.shape == b.shape else None
        raise AssertionError(f"{cli.name}: the CLI's and the studio's files differ: shapes "
                             f"{a.shape} {b.shape}" + ("" if diff is None else
                             f", {int((diff > 0).sum())} values, at most {diff.max():.4f}"))


def test_a_photo_from_upload_to_the_png_the_copied_command_remakes(page, studio, photo_file,
                                                                  tmp_path):
    _open(page, photo_file, "kuwahara")
    _after_change(page, lambda: page.click(".chip[data-preset=anisotropic]"))
    first = _pixels(page)
    slider = page.locator("[data-param=radius] input[type=range]")
    _after_change(page, lambda: slider.fill("2"))
    second = _pixels(page)
    assert first.shape == second.shape and np.abs(first.astype(int) - second).max() > 30
    assert page.input_value("[data-param=radius] input[type=number]") == "2"

    knob = page.locator("#split .knob").bounding_box()
    view = page.locator("#viewport").bounding_box()
    page.mouse.move(knob["x"] + knob["width"] / 2, knob["y"] + knob["height"] / 2)
    page.mouse.down()
    page.mouse.move(view["x"] + 0.25 * view["width"], knob["y"], steps=5)
    page.mouse.up()
    clip = page.eval_on_selector("#after-layer", "e => e.style.clipPath")
    assert abs(float(clip.split()[-1].rstrip("px)")) - 0.25 * view["width"]) < 3

    job = _render(page, studio)
    page.click("#copy-command")
    command = page.input_value("#reproduce")
    assert command == job["command"] and "--radius 2" in command
    ours = _download(page, job["selector"] + " a[data-download=output]", tmp_path)
    remake = tmp_path / "cli"
    remake.mkdir()
    shutil.copy(photo_file, remake / photo_file.name)
    _run_copied(command, remake)
    _same_file(remake / ours.name, ours)
    page.click("#copy-python")
    python = page.input_value("#reproduce")
    assert python == job["python"]
    (remake / ours.name).unlink()
    with contextlib.chdir(remake):
        exec(compile(python, "copied.py", "exec"), {})
    _same_file(remake / ours.name, ours)
    assert not page.errors


def test_guides_drawn_by_mouse_give_the_clis_picture(page, studio, photo_file, tmp_path):
    _open(page, photo_file, "hertzmann")
    plain = _pixels(page)
    page.click("[data-tool=emphasis]")
    _after_change(page, lambda: _drag(page, [(0.3, 0.3), (0.5, 0.35), (0.6, 0.5)]))
    page.click("[data-tool=orientation]")
    _after_change(page, lambda: _drag(page, [(0.1, 0.8), (0.4, 0.6), (0.7, 0.5), (0.9, 0.2)]))
    _after_change(page, lambda: _drag(page, [(0.1, 0.1), (0.2, 0.4), (0.3, 0.9)]))
    assert page.evaluate("window.studio.guides.orientation") is not None
    assert np.abs(_pixels(page).astype(int) - plain).max() > 30  # the guides changed it

    job = _render(page, studio)
    remake = tmp_path / "cli"
    remake.mkdir()
    for name in ("emphasis", "orientation"):
        _download(page, f"a[data-guide-file={name}]", remake)
        assert f"--{name} {name}.png" in job["command"]
    ours = _download(page, job["selector"] + " a[data-download=output]", tmp_path)
    shutil.copy(photo_file, remake / photo_file.name)
    _run_copied(job["command"], remake)
    _same_file(remake / ours.name, ours)

    # the painter's debug views over the preview: the direction field the curves gave
    page.select_option("#view", "?")
    page.wait_for_function("() => !document.querySelector('#debug').hidden", timeout=240_000)
    views = page.eval_on_selector_all("#view option", "os => os.map(o => o.value)")
    assert any("direction" in v for v in views) and page.input_value("#view") in views
    assert not page.errors


def test_three_haeberli_strokes_placed_by_drag(page, studio, photo_file, tmp_path):
    _open(page, photo_file, "haeberli")
    page.click("[data-tool=placements]")
    drags = [[(0.3, 0.3), (0.4, 0.3)], [(0.6, 0.6), (0.6, 0.75)], [(0.5, 0.2), (0.6, 0.3)]]
    shown = []
    for d in drags:
        _after_change(page, lambda d=d: _drag(page, d))
        shown.append(_pixels(page))
    assert all(np.abs(a.astype(int) - b).max() > 30 for a, b in zip(shown, shown[1:]))
    placements = json.loads(_download(page, "a[data-guide-file=placements]", tmp_path)
                            .read_text())
    w, h = page.evaluate("[window.studio.upload.width, window.studio.upload.height]")
    diagonal = np.degrees(np.arctan2(0.1 * h, 0.1 * w))
    assert np.allclose([p["angle"] for p in placements], [0, 90, diagonal], atol=2)
    assert [p["order"] for p in placements] == [0, 1, 2]
    assert abs(placements[0]["size"] - 2 * 0.1 * w) < 3  # twice the drag: centre to tip
    _after_change(page, lambda: page.click("#guide-undo"))
    again = json.loads(_download(page, "a[data-guide-file=placements]", tmp_path / "undo")
                       .read_text())
    assert again == placements[:2]
    assert not page.errors


def test_a_video_job_reaches_the_end_shows_its_cut_and_decodes(page, studio, tmp_path):
    from skimage import data

    from brushwork.io.video import open_reader, open_writer

    clip = tmp_path / "clip.mp4"
    a, b = data.astronaut()[40:88, 160:224], data.coffee()[100:148, 200:264]
    with open_writer(clip, fps=10) as w:
        for t in range(20):  # a cut at 10: the detector's shortest shot is 10 frames
            scene = a if t < 10 else b
            w.write(np.roll(scene, t, axis=1).astype(np.float32) / 255)
    _open(page, clip, "kuwahara")
    assert page.input_value("#format") == "mp4"
    job = _render(page, studio)
    assert job["progress"]["done"] == job["progress"]["total"] > 0
    assert page.inner_text(job["selector"] + " .state").startswith("done")
    assert page.eval_on_selector(job["selector"] + " .meter i", "e => e.style.width") == "100%"
    page.wait_for_selector("#cut-list")
    assert "frame 10 (1.00 s)" in page.inner_text("#cut-list")
    assert [c["frame"] for c in job["result"]["cuts"]] == [10]
    assert len(job["result"]["shots"]) == 2 and "coherence" in job["result"]["shots"][1]
    page.reload()  # the job is found again by its id: its report and its frames
    page.wait_for_selector("body[data-ready='1']")
    assert "frame 10" in page.inner_text("#cut-list")
    assert page.get_attribute("#after", "src").endswith(f"/api/jobs/{job['id']}/frames/0")
    video = _download(page, job["selector"] + " a[data-download=output]", tmp_path)
    with open_reader(video) as r:
        frames = list(r)
    assert len(frames) == 20 and frames[0].shape == (48, 64, 3)

    # again, on a clip long enough to be cancelled while it runs (the 20 frames above take a
    # warm worker 0.2 s: that job could end before the click on cancel reached it)
    long_clip = tmp_path / "long.mp4"
    with open_writer(long_clip, fps=10) as w:
        for t in range(400):
            w.write(np.roll(a, t, axis=1).astype(np.float32) / 255)
    _open(page, long_clip, "kuwahara")
    with page.expect_response(lambda r: r.url.endswith("/api/jobs")
                              and r.request.method == "POST") as answer:
        page.click("#render")
    card = f".job[data-job='{answer.value.json()['id']}']"
    page.click(f"{card} button:text('cancel')")
    page.wait_for_selector(f"{card}[data-state=cancelled]", timeout=60_000)
    assert not page.errors
