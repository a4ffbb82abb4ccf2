"""The built guide in a real browser: its start page and its API page load with nothing on the console.

The site is what ``make docs`` builds into build/site; the pages are served over loopback HTTP, as
a reader's browser gets them (the search box's worker does not start from a file:// page).
"""

import contextlib
import functools
import http.server
import re
import threading
from pathlib import Path

import pytest

from tests import browser

SITE = Path(__file__).resolve().parents[2] / "build" / "site"


@contextlib.contextmanager
def served(folder: Path):
    """A loopback HTTP server of ``folder``: its root URL, and the list of requests it could not serve."""
    failed: list[str] = []

    class Handler(http.server.SimpleHTTPRequestHandler):
        def log_request(self, code="-", size="-"):
            if int(code) >= 400:  # Chromium's log has no line for a file that failed to load
                failed.append(f"{self.path} {int(code)}")

        def log_message(self, format, *args):  # the test reads the failures, not the server's log
            pass

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(Handler, directory=str(folder)))
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}", failed
    finally:
        server.shutdown()
        server.server_close()


@pytest.fixture(scope="module")
def site():
    if not (SITE / "index.html").is_file():
        pytest.skip(f"the guide is not built ({SITE / 'index.html'} is absent): run make docs first")
    return SITE


def look(chromium: str, url: str, root: str, failed: list[str], profile) -> tuple[str, list[str]]:
    """The page's DOM, and what went wrong: console lines, files the server could not serve, files from elsewhere."""
    dom, console, run = browser.load(chromium, url, profile)
    assert "</body>" in dom, f"chromium showed nothing of {url} (exit {run.returncode}): {run.stderr[-2000:]}"
    # a file from elsewhere would fail offline with no line in either list: the page may ask for none
    asked = re.findall(r'<(?:script|link|img)\b[^>]*?(?:src|href)="([^"]+)"', dom)
    elsewhere = [f"{url} is not served here" for url in asked if re.match(r"(https?:)?//", url) and not url.startswith(root)]
    return dom, [*console, *failed, *elsewhere]


@pytest.mark.parametrize(("page", "expected"), [
    ("", "Getting started"),
    ("reference/api/", 'id="rvq.agents.make_agent"'),
])
def test_a_built_page_loads_whole_with_no_console_message(site, tmp_path, page, expected):
    chromium = browser.chromium("the guide's browser check")
    with served(site) as (root, failed):
        dom, problems = look(chromium, f"{root}/{page}", root, failed, tmp_path / "profile")
    assert expected in dom
    assert problems == []


def test_the_check_sees_a_script_error_a_missing_file_and_a_file_from_elsewhere(tmp_path):
    chromium = browser.chromium("the guide's browser check")
    (tmp_path / "index.html").write_text(
        "<!doctype html><html><head><meta charset='utf-8'><link rel='icon' href='data:,'><script src='gone.js'></script>"
        "<link rel='stylesheet' href='//cdn.invalid/a.css'></head><body>page<script>undefinedName()</script></body></html>")
    with served(tmp_path) as (root, failed):
        _, problems = look(chromium, f"{root}/", root, failed, tmp_path / "profile")
    assert len(problems) == 3
    assert "undefinedName is not defined" in problems[0] and ":CONSOLE" in problems[0]
    assert problems[1:] == ["/gone.js 404", "//cdn.invalid/a.css is not served here"]
