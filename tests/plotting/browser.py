"""A real browser for the HTML views' tests: Debian's Chromium driven by Playwright.

`open_view()` serves a page from a local HTTP server on 127.0.0.1 (started and stopped around
the page), opens it in headless Chromium, and records every console error, page error and
request: a request to any other host is aborted and recorded, so a test can assert there was none.
Where Chromium or Playwright is missing, `require_browser()` skips with the reason and the fix; under
CI (``$CI`` set) it fails instead, since CI must run these tests.
"""

from __future__ import annotations

import contextlib
import functools
import http.server
import importlib
import os
import shutil
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

import pytest

#: Seconds a page may take to draw before it counts as hung (software WebGL on two busy shared cores
#: has taken 30 s for the 30,000-sample ROM view); the views' own budget is checked separately.
HANG_SECONDS = 90.0

#: Chromium from the system's package manager (``apt-get install chromium``); ``$EXOOPT_CHROMIUM`` overrides.
CHROMIUM_CANDIDATES = ("/usr/bin/chromium", "/usr/bin/chromium-browser", "/usr/bin/google-chrome")


def chromium_path() -> str | None:
    """The Chromium executable to drive, or None."""
    given = os.environ.get("EXOOPT_CHROMIUM")
    if given:
        return given if os.access(given, os.X_OK) else None
    for c in CHROMIUM_CANDIDATES:
        if os.access(c, os.X_OK):
            return c
    found = shutil.which("chromium")
    return found


def _missing(reason: str) -> None:
    """Skip with ``reason``; under CI (``$CI`` set, as ``.ci/run`` runs), where the browser must be had, fail."""
    if os.environ.get("CI"):
        pytest.fail(f"CI must run the browser tests: {reason}", pytrace=False)
    pytest.skip(reason)


def require_browser() -> str:
    """Skip the test unless Playwright and a Chromium are installed (fail under CI); the Chromium's path."""
    for module, reason in (
        ("plotly", "the HTML views need plotly: pip install 'exoopt[html]'"),
        ("playwright", "the browser tests drive Chromium with Playwright: pip install playwright"),
    ):
        try:
            importlib.import_module(module)
        except ImportError:
            _missing(reason)
    path = chromium_path()
    if path is None:
        _missing("no Chromium to run the HTML views in: apt-get install chromium (or set EXOOPT_CHROMIUM)")
    assert path is not None
    return path


@dataclass
class Visit:
    """What happened while a page was open."""

    page: Any
    url: str
    load_seconds: float
    console_errors: list[str] = field(default_factory=list)
    foreign_requests: list[str] = field(default_factory=list)
    requests: list[str] = field(default_factory=list)


class _Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format: str, *args: Any) -> None:
        pass


@contextlib.contextmanager
def local_server(folder: Path) -> Iterator[str]:
    """``http://127.0.0.1:PORT/`` serving ``folder`` for the duration."""
    handler = functools.partial(_Quiet, directory=str(folder))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}/"
    finally:
        server.shutdown()
        server.server_close()
        thread.join(5)


@contextlib.contextmanager
def open_view(path: Path, width: int = 1400, height: int = 900, from_disk: bool = False) -> Iterator[Visit]:
    """Open the page ``path`` in headless Chromium from a local server (or, ``from_disk``, as a
    ``file://`` address, as a user opens a saved page); yields the `Visit` once the view's script
    has run (``window.exoopt.ready``)."""
    exe = require_browser()
    from playwright.sync_api import sync_playwright

    server = contextlib.nullcontext(path.parent.as_uri() + "/") if from_disk else local_server(path.parent)
    with server as root, sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=exe, args=["--no-sandbox", "--disable-dev-shm-usage"])
        try:
            page = browser.new_page(viewport={"width": width, "height": height})
            visit = Visit(page, root + path.name, 0.0)
            host = urlsplit(root).netloc

            def route(r: Any) -> None:
                url = r.request.url
                visit.requests.append(url)
                parts = urlsplit(url)
                same = parts.scheme == "file" if from_disk else parts.netloc == host
                if parts.scheme in ("data", "blob") or same:
                    r.continue_()
                else:
                    visit.foreign_requests.append(url)
                    r.abort()

            page.route("**/*", route)
            page.on("console", lambda m: visit.console_errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: visit.console_errors.append(f"page error: {e}"))
            start = time.perf_counter()
            page.goto(visit.url, wait_until="load")
            page.wait_for_function("window.exoopt && window.exoopt.ready === true", timeout=HANG_SECONDS * 1000)
            visit.load_seconds = time.perf_counter() - start
            yield visit
        finally:
            browser.close()


def distinct_colours(png: bytes) -> int:
    """How many distinct colours a PNG screenshot holds (matplotlib reads it)."""
    import io

    import matplotlib.image as mpimg
    import numpy as np

    img = mpimg.imread(io.BytesIO(png), format="png")
    px = np.round(np.asarray(img)[..., :3] * 255).astype(int).reshape(-1, 3)
    return len(np.unique(px[:, 0] * 65536 + px[:, 1] * 256 + px[:, 2]))
