"""The gallery's interactive 3-D views: written by the documentation build, and their screenshots.

Usage::

    python scripts/gallery_views.py           # redraw docs/img/view-*.png (needs plotly, playwright and chromium)
    python scripts/gallery_views.py certify   # only the views named

The documentation build (``scripts/mkdocs_hooks.py``) calls `write_views()` at every build: each
view is the page of one ``exoopt ... --html`` command of `VIEWS`, run from the repository's root,
with plotly.js served once beside them (``views/plotly.min.js``) instead of inline in each.
"""

from __future__ import annotations

import contextlib
import io
import os
import shutil
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAPER = "71.5,32.3,63.8,71.1,-25.7"
RINGS = ["--layout", "3-3", "--r1", "398", "--r2", "103", "--d1", "148", "--d2", "96"]
#: ``name -> command`` (after ``exoopt``, before ``--html name.html``): one view of each kind.
VIEWS: dict[str, list[str]] = {
    "show": ["show", f"--design={PAPER}", "--sweep", "0,-80,80,0", "--frames", "41"],
    "rom": ["rom", f"--design={PAPER}"],
    "cable": ["cable", *RINGS],
    "tensions": ["tensions", *RINGS, "--poses", "problems/rehab_exercise.csv", "--arm-mass", "2", "--tmin", "5",
                 "--tmax", "300"],
}  # fmt: skip
#: Views whose screenshot the gallery shows but that the documentation build does not write: the
#: certified ROM's paving takes its ``--time`` (and what a time budget paves differs from run to run).
STILL_VIEWS: dict[str, list[str]] = {
    "certify": ["certify", f"--design={PAPER}", "--time", "20"],
}
#: The file plotly.js is served from, beside the views.
PLOTLYJS = "plotly.min.js"


def command_text(name: str) -> str:
    """The shell command of view ``name``, as the gallery prints it."""
    return "exoopt " + " ".join({**VIEWS, **STILL_VIEWS}[name]) + f" --html {name}.html"


def write_views(
    folder: Path, self_contained: bool = False, views: dict[str, list[str]] | None = None
) -> dict[str, Path]:
    """Write every view of ``views`` (default `VIEWS`) into ``folder``; ``{name: path}`` of the files written.

    With ``self_contained`` each page carries plotly.js (as ``--html`` writes it); otherwise
    the pages load it from ``folder / PLOTLYJS``, written once.
    """
    sys.path.insert(0, str(ROOT))
    from exoopt.cli import main
    from exoopt.plotting.html import externalise_plotlyjs, plotlyjs_text

    folder.mkdir(parents=True, exist_ok=True)
    here = os.getcwd()
    out = {}
    try:
        os.chdir(ROOT)
        for name, args in (VIEWS if views is None else views).items():
            path = folder / f"{name}.html"
            with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()) as err:
                status = main([*args, "--html", str(path)])
            if status != 0:
                raise RuntimeError(f"{command_text(name)} failed ({status}): {err.getvalue().strip()}")
            if not self_contained:
                path.write_text(externalise_plotlyjs(path.read_text(encoding="utf-8"), PLOTLYJS), encoding="utf-8")
            out[name] = path
    finally:
        os.chdir(here)
    if not self_contained:
        (folder / PLOTLYJS).write_text(plotlyjs_text(), encoding="utf-8")
        out["plotly"] = folder / PLOTLYJS
    return out


#: What each screenshot shows: the script run in the page before it is taken.
SCREENSHOT_STEPS = {
    "show": "async () => { const s = document.getElementById('exoopt-slider'); s.value = '38';"
    " s.dispatchEvent(new Event('input')); await window.exoopt.drawn; }",
    "rom": "async () => { await window.exoopt.showRow(0, 'hover a sample to draw the mechanism there'); }",
    "cable": "async () => {}",
    "tensions": "async () => { const s = document.getElementById('exoopt-slider'); s.value = '20';"
    " s.dispatchEvent(new Event('input')); await window.exoopt.drawn; }",
    "certify": "async () => {}",
}


def screenshots(folder: Path, img: Path) -> None:
    """Open each self-contained view of ``folder`` in headless Chromium and save ``img/view-NAME.png``."""
    from playwright.sync_api import sync_playwright

    exe = os.environ.get("EXOOPT_CHROMIUM") or shutil.which("chromium") or "/usr/bin/chromium"
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=exe, args=["--no-sandbox", "--disable-dev-shm-usage"])
        try:
            for name in SCREENSHOT_STEPS:
                if not (folder / f"{name}.html").exists():
                    continue
                page = browser.new_page(viewport={"width": 1400, "height": 900})
                page.goto((folder / f"{name}.html").as_uri(), wait_until="load")
                page.wait_for_function("window.exoopt && window.exoopt.ready === true", timeout=60_000)
                page.evaluate(SCREENSHOT_STEPS[name])
                page.screenshot(path=str(img / f"view-{name}.png"))
                page.close()
                print(f"wrote {img / f'view-{name}.png'}")
        finally:
            browser.close()


def main(names: list[str] | None = None) -> None:
    every = {**VIEWS, **STILL_VIEWS}
    unknown = sorted(set(names or ()) - set(every))
    if unknown:
        raise SystemExit(f"no view {', '.join(unknown)}: the views are {', '.join(every)}")
    with tempfile.TemporaryDirectory(prefix="exoopt-views-") as tmp:
        views = write_views(
            Path(tmp), self_contained=True, views={k: v for k, v in every.items() if not names or k in names}
        )
        for name, path in views.items():
            print(f"{command_text(name)}: {path.stat().st_size / 1e6:.2f} MB")
        screenshots(Path(tmp), ROOT / "docs" / "img")


if __name__ == "__main__":
    main(sys.argv[1:])
