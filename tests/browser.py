"""Headless Chromium for the tests of photohair's HTML pages (the batch index, reports): the
page as a user's browser shows it, its DOM after the page's scripts ran, or a screenshot."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

__all__ = ["chromium", "run_chromium", "page_dom", "screenshot"]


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


def page_dom(url: str, profile: Path, parser):
    """The page's DOM after its scripts ran (5 s of virtual time) fed to ``parser`` (an
    :class:`html.parser.HTMLParser`), which is returned."""
    res = run_chromium(["--dump-dom", "--virtual-time-budget=5000"], url, profile)
    assert res.returncode == 0, res.stderr[-2000:]
    parser.feed(res.stdout)
    return parser


def screenshot(url: str, profile: Path, width: int, height: int):
    """The page as a ``width`` x ``height`` window shows it (no scrollbars): (height, width, 3)
    uint8 RGB, saved beside ``profile`` as ``screenshot.png``."""
    import numpy as np
    from PIL import Image

    shot = Path(profile).parent / "screenshot.png"
    res = run_chromium(["--hide-scrollbars", f"--window-size={width},{height}",
                        f"--screenshot={shot}"], url, profile)
    assert res.returncode == 0 and shot.is_file(), res.stderr[-2000:]
    img = np.asarray(Image.open(shot).convert("RGB"))
    assert img.shape[:2] == (height, width)
    return img
