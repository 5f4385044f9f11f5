"""Headless Chromium for the tests of photohair's HTML pages (the batch index, reports): the
page as a user's browser shows it, its DOM after the page's scripts ran, or a screenshot."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

__all__ = ["chromium", "run_chromium"]


def chromium() -> str:
    """The Chromium executable; skips the test when there is none."""
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    pytest.skip("Chromium is not installed (scripts/apt-deps.sh installs it)")


def run_chromium(args, url: str, profile: Path, timeout: float = 90) -> subprocess.CompletedProcess:
    """Run headless Chromium on ``url`` with ``args`` (``--dump-dom``, ``--screenshot=...``),
    a fresh profile in ``profile`` and no network of its own."""
    cmd = [chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
           "--no-first-run", "--disable-background-networking", "--disable-component-update",
           "--disable-sync",
           f"--user-data-dir={profile}", *args, url]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
