"""The head mesh: loading, checking and centring it (issue 4, part 1; paper Section 3).

The hairstyle is grown on a triangle mesh of a head.  This module reads any triangle mesh that
trimesh reads (OBJ, PLY, GLB/glTF, STL; a glTF scene is concatenated into one mesh), checks it
(faces present, finite vertices, head-like size in metres, watertightness, symmetry about the
sagittal plane x = 0) and wraps it in a :class:`Head`, which also carries the side-view landmarks
and lazily builds (and caches) the signed distance field used for collisions.

Frame (see ``docs/conventions.md``): metres, +Y up, the face toward +Z, sagittal plane x = 0.
:func:`load_head` centres a mesh by translating it in y and z only: the centre of its axis-aligned
bounding box goes to y = z = 0; x is kept, because the sagittal plane must stay x = 0.
"""

from __future__ import annotations

import functools
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping

import numpy as np
import trimesh

from photohair.errors import MeshError
from photohair.head.distance import DistanceField, distance_field, mesh_hash
from photohair.samples import SAMPLES_DIR

__all__ = [
    "MeshReport",
    "Head",
    "check_mesh",
    "head_from_mesh",
    "load_head",
    "default_head",
    "DEFAULT_HEAD_PATH",
    "MIN_EXTENT_M",
    "MAX_EXTENT_M",
]

#: The bundled CC0 MakeHuman head (package data: ``photohair/samples/heads/makehuman/``).
DEFAULT_HEAD_PATH = SAMPLES_DIR / "heads" / "makehuman" / "makehuman_head_m.obj"
#: Smallest accepted bounding-box extent (largest side), metres.
MIN_EXTENT_M = 0.05
#: Largest accepted bounding-box extent (largest side), metres.
MAX_EXTENT_M = 5.0
#: Mesh files larger than this are refused unread (bytes): a head needs far less.
MAX_MESH_BYTES = 512 * 2**20
#: Symmetry error above which the report warns, metres.
SYMMETRY_WARN_M = 0.005


@dataclass(frozen=True)
class MeshReport:
    """What :func:`check_mesh` found about a mesh.

    Attributes
    ----------
    n_vertices, n_faces : int
        Counts after trimesh's merging of duplicate vertices and removal of degenerate faces.
    bounds_m : (2, 3) tuple
        Axis-aligned bounding box (min corner, max corner), metres.
    watertight : bool
        Every edge shared by exactly two faces.  An open mesh still loads, but the distance
        field caps its holes first (see :func:`photohair.head.distance.distance_field`).
    winding_consistent : bool
        Face orientations agree across edges.
    symmetry_error_m : float
        Largest distance from a mirrored vertex (x -> -x) to the surface, over up to 2,000 vertices.
    warnings : tuple of str
        Human-readable problems that do not stop loading.
    """

    n_vertices: int
    n_faces: int
    bounds_m: tuple
    watertight: bool
    winding_consistent: bool
    symmetry_error_m: float
    warnings: tuple = ()


@dataclass(frozen=True, eq=False)
class Head:
    """A checked, centred head mesh with its side-view landmarks.

    Treat ``mesh`` as read-only: the distance field and the scalp refer to its faces by index.

    Attributes
    ----------
    mesh : trimesh.Trimesh
        The triangle mesh, metres, in the centred head frame.
    name : str
        A short name (the file stem for a loaded file).
    landmarks : Mapping[str, tuple of float]
        Side-view (u, v) = (z, y) in metres of ``nose_tip``, ``chin``, ``forehead`` (glabella),
        ``top`` (vertex), ``back`` (opisthocranion) and ``ear`` (tragus).
    translation_m : (3,) ndarray
        What was added to the file's coordinates to centre the mesh (x component is 0).
    report : MeshReport
        The checks made while loading.
    """

    mesh: trimesh.Trimesh
    name: str
    landmarks: Mapping[str, tuple]
    translation_m: np.ndarray = field(default_factory=lambda: np.zeros(3))
    report: MeshReport | None = None

    @functools.cached_property
    def mesh_hash(self) -> str:
        """SHA-1 of the vertex and face arrays (the cache key of the distance field)."""
        return mesh_hash(self.mesh)

    @functools.cached_property
    def distance_field(self) -> DistanceField:
        """Signed distance field of the head, built on first use with the default settings.

        Cached in memory per mesh hash and on disk (see
        :func:`photohair.head.distance.distance_field`).
        """
        return distance_field(self.mesh)

    @functools.cached_property
    def landmark_depths_m(self) -> dict:
        """name -> |x|, metres: each landmark's distance from the sagittal plane (0 on the midline;
        :func:`photohair.head.landmarks.landmark_depths`), for registering yawed photos."""
        from photohair.head.landmarks import landmark_depths

        return landmark_depths(self.mesh, self.landmarks)

    @property
    def bounds_m(self) -> np.ndarray:
        """(2, 3) axis-aligned bounding box of the centred mesh, metres."""
        return np.asarray(self.mesh.bounds, dtype=np.float64)

    @property
    def top_point_m(self) -> np.ndarray:
        """(3,) the highest vertex of the mesh (largest y), metres."""
        v = self.mesh.vertices
        return np.asarray(v[np.argmax(v[:, 1])], dtype=np.float64)


def _read_mesh(path: Path) -> trimesh.Trimesh:
    """Read a file into one Trimesh (scenes concatenated) or raise MeshError."""
    if not path.is_file():
        raise MeshError(f"head mesh file not found: '{path}'")
    size = path.stat().st_size
    if size == 0:
        raise MeshError(f"head mesh file '{path}' is empty (0 bytes)")
    if size > MAX_MESH_BYTES:
        raise MeshError(f"head mesh file '{path}' is {size / 2**20:.0f} MB, more than the "
                        f"{MAX_MESH_BYTES / 2**20:.0f} MB a head mesh may be; decimate it "
                        f"(a head needs well under a million triangles)")
    try:
        loaded = trimesh.load(str(path), force="mesh", process=True)
    except Exception as exc:  # trimesh raises many types for corrupt files
        raise MeshError(f"cannot read head mesh '{path}': {type(exc).__name__}: {exc}") from exc
    if isinstance(loaded, trimesh.Scene):  # force="mesh" on an empty scene
        loaded = loaded.to_mesh() if len(loaded.geometry) else trimesh.Trimesh()
    if not isinstance(loaded, trimesh.Trimesh):
        raise MeshError(
            f"head mesh '{path}' has no triangle faces (trimesh read a {type(loaded).__name__}); "
            "export the head as a triangle mesh"
        )
    return loaded


def check_mesh(mesh: trimesh.Trimesh, source: str = "mesh") -> MeshReport:
    """Check that a mesh can serve as a head and report what was found.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        The mesh, metres.
    source : str
        How to name the mesh in messages (e.g. its file name).

    Returns
    -------
    MeshReport
        The findings; non-fatal problems are listed in ``warnings``.

    Raises
    ------
    MeshError
        No faces, non-finite vertices, or a bounding box outside
        [``MIN_EXTENT_M``, ``MAX_EXTENT_M``] (e.g. a head in millimetres).
    """
    if not isinstance(mesh, trimesh.Trimesh):
        raise MeshError(f"{source}: expected a trimesh.Trimesh, got {type(mesh).__name__}")
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces)
    if len(faces) == 0 or len(vertices) == 0:
        raise MeshError(f"{source} has no faces ({len(vertices)} vertices, 0 triangles)")
    bad = ~np.isfinite(vertices).all(axis=1)
    if bad.any():
        raise MeshError(
            f"{source} has {int(bad.sum())} vertices with NaN or infinite coordinates "
            f"(first at index {int(np.flatnonzero(bad)[0])})"
        )
    bounds = np.array([vertices.min(axis=0), vertices.max(axis=0)])
    extent = float((bounds[1] - bounds[0]).max())
    if extent < MIN_EXTENT_M:
        raise MeshError(
            f"{source} is too small for a head: its bounding box is {extent:.4g} m across "
            f"(expected {MIN_EXTENT_M}..{MAX_EXTENT_M} m); the head must be in metres"
        )
    if extent > MAX_EXTENT_M:
        hint = " (it looks like millimetres: scale it by 0.001)" if 50 < extent < 5000 else ""
        raise MeshError(
            f"{source} is too large for a head: its bounding box is {extent:.4g} m across "
            f"(expected {MIN_EXTENT_M}..{MAX_EXTENT_M} m){hint}"
        )
    warnings = []
    watertight = bool(mesh.is_watertight)
    if not watertight:
        warnings.append(
            f"{source} is not watertight: its holes are capped (a fan per boundary loop) "
            "before the sign of the distance field is computed"
        )
    winding = bool(mesh.is_winding_consistent)
    if not winding:
        warnings.append(f"{source} has inconsistent face winding (normals may flip)")
    # symmetry about x = 0: distance from mirrored vertices to the surface
    rng = np.random.default_rng(0)
    idx = rng.choice(len(vertices), size=min(2000, len(vertices)), replace=False)
    mirrored = vertices[idx] * np.array([-1.0, 1.0, 1.0])
    _, dist, _ = trimesh.proximity.closest_point(mesh, mirrored)
    symmetry = float(np.max(dist))
    if symmetry > SYMMETRY_WARN_M:
        warnings.append(
            f"{source} is not symmetric about the sagittal plane x = 0 (a mirrored vertex is "
            f"{symmetry * 1000:.1f} mm off the surface): the mirrored hairline may leave the surface"
        )
    return MeshReport(
        n_vertices=len(vertices),
        n_faces=len(faces),
        bounds_m=tuple(map(tuple, bounds)),
        watertight=watertight,
        winding_consistent=winding,
        symmetry_error_m=symmetry,
        warnings=tuple(warnings),
    )


def head_from_mesh(
    mesh: trimesh.Trimesh,
    name: str = "head",
    *,
    centre: bool = True,
    landmarks: Mapping[str, tuple] | None = None,
) -> Head:
    """Check, centre and wrap a trimesh as a :class:`Head`.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        Head mesh in metres, +Y up, face toward +Z (not modified; a copy is kept).
    name : str
        Name of the head.
    centre : bool
        Translate in y and z so that the bounding-box centre goes to y = z = 0 (x is kept).
    landmarks : mapping, optional
        Side-view landmarks in the centred frame; computed from the geometry when omitted
        (:func:`photohair.head.landmarks.compute_landmarks`).

    Returns
    -------
    Head
    """
    from photohair.head.landmarks import compute_landmarks

    report = check_mesh(mesh, source=name)
    mesh = mesh.copy()
    nondegenerate = mesh.nondegenerate_faces()
    if not nondegenerate.all():
        mesh.update_faces(nondegenerate)
        mesh.remove_unreferenced_vertices()
    translation = np.zeros(3)
    if centre:
        centre_m = 0.5 * (mesh.bounds[0] + mesh.bounds[1])
        translation = np.array([0.0, -centre_m[1], -centre_m[2]])
        mesh.apply_translation(translation)
    if landmarks is None:
        landmarks = compute_landmarks(mesh)
    landmarks = {str(k): (float(v[0]), float(v[1])) for k, v in landmarks.items()}
    return Head(mesh=mesh, name=name, landmarks=landmarks, translation_m=translation, report=report)


def load_head(
    path: str | os.PathLike,
    *,
    name: str | None = None,
    centre: bool = True,
    landmarks_path: str | os.PathLike | None = None,
) -> Head:
    """Load a head mesh from a file (OBJ, PLY, GLB/glTF, STL, ...), check and centre it.

    Parameters
    ----------
    path : path-like
        Mesh file in metres, +Y up, face toward +Z.  A scene (glTF) is concatenated into one mesh.
    name : str, optional
        Name of the head; the file stem by default.
    centre : bool
        Translate in y and z so that the bounding-box centre goes to y = z = 0 (x is kept, the
        mesh must already be symmetric about x = 0).
    landmarks_path : path-like, optional
        JSON file ``{"landmarks": {name: [u, v]}}`` in the centred frame.  By default a
        ``landmarks.json`` beside the mesh is used if present, else landmarks are computed.

    Returns
    -------
    Head

    Raises
    ------
    MeshError
        The file is missing, empty, unreadable or not a usable head (see :func:`check_mesh`).
    """
    path = Path(path)
    mesh = _read_mesh(path)
    landmarks = None
    if landmarks_path is None and (path.parent / "landmarks.json").is_file() and centre:
        candidate = path.parent / "landmarks.json"
        data = _read_landmarks_json(candidate)
        if isinstance(data, dict) and data.get("mesh") == path.name:
            landmarks_path = candidate
    if landmarks_path is not None:
        landmarks = _landmarks_of(_read_landmarks_json(Path(landmarks_path)), landmarks_path)
    return head_from_mesh(mesh, name=name or path.stem, centre=centre, landmarks=landmarks)


def _read_landmarks_json(path: Path):
    """A landmarks file parsed, or MeshError naming it (too big, not UTF-8, not JSON)."""
    try:
        if path.stat().st_size > 1 << 20:
            raise MeshError(f"landmarks file '{path}' is larger than 1 MB; it holds a few points")
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError) as exc:
        raise MeshError(f"cannot read landmarks '{path}': {type(exc).__name__}: {exc}") from None


def _landmarks_of(data, path) -> dict:
    """``{"landmarks": {name: [u, v]}}`` -> {name: (u, v)}, or MeshError saying what is wrong."""
    marks = data.get("landmarks") if isinstance(data, dict) else None
    if not isinstance(marks, dict):
        raise MeshError(f"landmarks '{path}': expected an object {{\"landmarks\": {{name: "
                        f"[u, v]}}}}")
    out = {}
    for k, v in marks.items():
        ok = isinstance(v, list) and len(v) == 2 and all(
            isinstance(c, (int, float)) and not isinstance(c, bool) for c in v)
        try:
            ok = ok and all(math.isfinite(float(c)) and abs(float(c)) < 100 for c in v)
        except OverflowError:
            ok = False
        if not ok:
            raise MeshError(f"landmarks '{path}': $.landmarks.{k}: expected [u, v] finite "
                            f"numbers (metres), got {str(v)[:60]}")
        out[str(k)] = (float(v[0]), float(v[1]))
    return out


@functools.lru_cache(maxsize=1)
def default_head() -> Head:
    """Return the bundled CC0 MakeHuman head, centred (cached: do not modify it).

    Returns
    -------
    Head
        ``samples/heads/makehuman/makehuman_head_m.obj`` with its stored landmarks.
    """
    return load_head(DEFAULT_HEAD_PATH, name="makehuman")
