"""Headless Chromium for the tests that look at a page as a reader's browser shows it (Debian's chromium).

``load`` opens a URL with Chromium's own command line, no driver: it prints the page's DOM once
the page has settled, and its console (errors, failed loads, uncaught exceptions) on stderr.
"""

import shutil
import subprocess

import pytest

CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync", "--enable-logging=stderr", "--v=0",
                  "--virtual-time-budget=15000", "--dump-dom"]


def chromium(what: str) -> str:
    """The chromium command, or a skip that says which check (``what``) needs it."""
    found = shutil.which("chromium") or shutil.which("chromium-browser")
    if found is None:
        pytest.skip(f"chromium is not installed (Debian: apt-get install chromium): {what} needs it")
    return found


def load(command: str, url: str, profile) -> tuple[str, list[str], subprocess.CompletedProcess]:
    """The DOM of ``url`` after its scripts ran, its console lines as Chromium logs them, and the run."""
    run = subprocess.run([command, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", url],
                         capture_output=True, text=True, timeout=180)
    return run.stdout, [line for line in run.stderr.splitlines() if ":CONSOLE" in line], run
