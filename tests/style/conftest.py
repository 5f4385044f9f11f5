"""Fixtures of the style tests: the bundled head with the short sample's scalp and roots."""

from __future__ import annotations

from pathlib import Path

import pytest

from photohair.head import default_head, spread_roots
from photohair.io import load_project
from photohair.style.hairstyle import project_scalp

SAMPLES = Path(__file__).resolve().parents[2] / "samples"


@pytest.fixture(scope="session")
def scalp_scene():
    """(head, short_straight project, its scalp, 400 evenly spread roots on it)."""
    head = default_head()
    project = load_project(SAMPLES / "short_straight.project.json")
    scalp = project_scalp(head, project.hairline.points)
    return head, project, scalp, spread_roots(head, scalp, 400, seed=3)
