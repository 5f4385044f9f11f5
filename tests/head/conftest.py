"""Fixtures for the head tests: the bundled head, a fine sphere, a typical hairline."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from photohair.head import default_head, scalp_from_hairline

SPHERE_RADIUS_M = 0.1

#: A hairline as an artist would draw it on the bundled head's side view (u, v) metres:
#: from just in front of the forehead, down the temple, in front of and over the ear,
#: behind it and down to just behind the nape (both ends overshoot the outline a little).
HAIRLINE_UV = np.array(
    [
        (0.095, 0.075), (0.07, 0.07), (0.055, 0.045), (0.04, 0.02), (0.03, 0.0),
        (0.015, 0.025), (0.0, 0.04), (-0.02, 0.045), (-0.04, 0.03), (-0.05, 0.0),
        (-0.055, -0.04), (-0.065, -0.065), (-0.095, -0.07),
    ]
)


@pytest.fixture(scope="session")
def head():
    return default_head()


@pytest.fixture(scope="session")
def hairline_uv():
    return HAIRLINE_UV.copy()


@pytest.fixture(scope="session")
def head_scalp(head):
    return scalp_from_hairline(head, HAIRLINE_UV)


@pytest.fixture(scope="session")
def sphere():
    """Icosphere of radius 0.1 m (20,480 faces, edges about 3 mm), centred at the origin."""
    return trimesh.creation.icosphere(subdivisions=5, radius=SPHERE_RADIUS_M)


def latitude_stroke(height_m: float, radius_m: float = SPHERE_RADIUS_M, n: int = 60) -> np.ndarray:
    """Side view of the circle of latitude y = height_m on a sphere: a horizontal segment."""
    r = np.sqrt(radius_m**2 - height_m**2)
    u = np.linspace(-0.999 * r, 0.999 * r, n)
    return np.stack([u, np.full_like(u, height_m)], axis=1)


@pytest.fixture(scope="package", autouse=True)
def _no_disk_cache():
    """The head tests never write the distance-field cache to the user's home (package scope:
    the tests after these keep the cache, so that each process they start, a build or a batch
    worker, reads the head's distance field instead of computing it again)."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("PHOTOHAIR_CACHE_DIR", "")
        yield
