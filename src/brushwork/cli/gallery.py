"""``brushwork gallery``: every technique and preset on a bundled photo, with an index page.

Nothing here names a technique: the gallery is whatever the registry holds, so a new technique
or preset appears in it without more code.  Each look is written as a JPEG next to the input,
and ``index.html`` shows them in a grid with the name, the summary and the time each took, so a
user can pick a look before running it on their own pictures.
"""

from __future__ import annotations

import html
import time
from pathlib import Path

import click

from .app import Mode, stderr_console, cli

__all__ = ["gallery_command"]

PHOTOS = ("astronaut", "coffee", "chelsea", "rocket")
"""scikit-image's photos the gallery can use."""


def _photo(name: str, width: int):
    import cv2
    from skimage import data

    from ..image import as_float32

    img = getattr(data, name)()
    h = max(1, round(img.shape[0] * width / img.shape[1]))
    mode = cv2.INTER_AREA if width < img.shape[1] else cv2.INTER_CUBIC
    return as_float32(cv2.resize(img, (width, h), interpolation=mode))


def _looks(only: str | None):
    from .. import registry

    table = registry.techniques()
    names = list(table) if not only else [n.strip() for n in only.split(",") if n.strip()]
    for name in names:
        tech = registry.get_technique(name)  # an unknown name: one line with the choices
        if tech.kind == "video":
            continue
        yield tech, None
        for preset in tech.presets:
            yield tech, preset


def _page(photo_name: str, cells: list[tuple[str, str, str, float]]) -> str:
    rows = "\n".join(
        f'<figure><img src="{html.escape(f)}" alt="{html.escape(n)}" loading="lazy">'
        f"<figcaption><b>{html.escape(n)}</b> <small>{s:.1f} s</small><br>"
        f"{html.escape(summary)}</figcaption></figure>" for f, n, summary, s in cells)
    return f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>brushwork gallery</title>
<style>
body {{ font-family: system-ui, sans-serif; margin: 1.5rem; background: #f4f2ee; }}
main {{ display: grid; grid-template-columns: repeat(auto-fill, minmax(300px, 1fr)); gap: 1rem; }}
figure {{ margin: 0; background: #fff; padding: .5rem; border-radius: 4px; }}
img {{ width: 100%; height: auto; display: block; }}
figcaption {{ font-size: .85rem; margin-top: .4rem; }}
</style></head><body>
<h1>brushwork gallery</h1>
<p>Every technique and preset on scikit-image's <i>{html.escape(photo_name)}</i>. Run one with
<code>brushwork run NAME[:PRESET] INPUT OUTPUT</code>.</p>
<main>
{rows}
</main></body></html>
"""


@cli.command("gallery")
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path),
              default=Path("brushwork-gallery"), show_default=True,
              help="Folder for the pictures and index.html.")
@click.option("--photo", type=click.Choice(PHOTOS), default="astronaut", show_default=True,
              help="Which of scikit-image's photos to stylize.")
@click.option("--width", type=click.IntRange(32, 4096), default=384, show_default=True,
              help="Width of the photo in pixels (the slow painters take a while at large sizes).")
@click.option("--only", default=None, metavar="NAME,...",
              help="Only these techniques (comma-separated), with all their presets.")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True)
@click.pass_obj
def gallery_command(mode: Mode, out_dir: Path, photo: str, width: int, only: str | None,
                    seed: int) -> None:
    """Every technique and preset on a bundled photo, with an index.html to compare them."""
    from ..io import images
    from ..runner import make_folder

    looks = list(_looks(only))  # unknown names fail before any work
    make_folder(out_dir)
    img = _photo(photo, width)
    images.write_image(out_dir / "input.jpg", img, quality=92)
    cells = [("input.jpg", "input", f"scikit-image's {photo}, {img.shape[1]} x {img.shape[0]}",
              0.0)]
    console = stderr_console()
    for i, (tech, preset) in enumerate(looks, 1):
        spec = tech.name + (f":{preset}" if preset else "")
        tick = time.perf_counter()
        result = tech.run(img, tech.resolve(preset), seed=seed)
        seconds = time.perf_counter() - tick
        name = spec.replace(":", "--") + ".jpg"
        images.write_image(out_dir / name, result, quality=92)
        summary = tech.preset(preset).summary if preset else tech.summary
        cells.append((name, spec, summary, seconds))
        if not mode.quiet:
            console.print(f"[{i}/{len(looks)}] {spec} ({seconds:.1f} s)", style="dim",
                          highlight=False)
    page = out_dir / "index.html"
    from ..strokes.model import write_text_atomic

    write_text_atomic(page, _page(photo, cells))
    click.echo(str(page))
