"""The project's head, scalp and base colour, cached between builds of one project (the app's
updates, benchmarks and reports rebuild often; the mesh and the hairline walk do not change).
"""

from __future__ import annotations

from collections import OrderedDict
from pathlib import Path

import numpy as np

from photohair.errors import ProjectFileError
from photohair.head import Head, load_head, scalp_from_hairline
from photohair.head.scalp import Scalp

#: Default hair colour (sRGB 0..1): a medium brown.
DEFAULT_HAIR_COLOUR = (0.36, 0.23, 0.14)

#: Heads and scalps of recent builds, so that repeated builds of one project (the app's
#: updates, benchmarks, reports) skip re-reading the mesh and re-walking the hairline.
_HEADS: "OrderedDict[tuple, Head]" = OrderedDict()
_SCALPS: "OrderedDict[tuple, Scalp]" = OrderedDict()
_CACHE_SIZE = 4


def _remember(cache: OrderedDict, key, make):
    if key in cache:
        cache.move_to_end(key)
        return cache[key]
    value = make()
    cache[key] = value
    while len(cache) > _CACHE_SIZE:
        cache.popitem(last=False)
    return value


def load_project_head(project) -> Head:
    """The project's head mesh, loaded and centred (photohair.head.load_head); cached by
    path, size and modification time."""
    path = Path(project.head_mesh)
    if not path.exists():
        raise ProjectFileError(f"$.head.mesh: head mesh file not found: {path}")
    st = path.stat()
    return _remember(_HEADS, (str(path.resolve()), st.st_size, st.st_mtime_ns),
                     lambda: load_head(path))


def project_scalp(head: Head, hairline_uv: np.ndarray) -> Scalp:
    """The scalp of a hairline on a head (Section 3.2), cached by mesh and stroke."""
    uv = np.ascontiguousarray(hairline_uv, dtype=np.float64)
    return _remember(_SCALPS, (head.mesh_hash, uv.tobytes()),
                     lambda: scalp_from_hairline(head, uv))


def hair_colour(project) -> tuple:
    """Base colour: the manual setting, else the photo's sampled colour, else the default."""
    if project.settings.hair_colour is not None:
        return tuple(float(c) for c in project.settings.hair_colour)
    photo = project.photo
    if photo is not None and photo.hair_colour:
        base = photo.hair_colour.get("base") if isinstance(photo.hair_colour, dict) else None
        if base is not None:
            return tuple(float(c) for c in base)
    return DEFAULT_HAIR_COLOUR
