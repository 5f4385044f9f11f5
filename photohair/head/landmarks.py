"""Side-view landmarks of a head, computed from its geometry (issue 4, part 1).

The sketching canvas and the photo registration need a few recognisable points of the head's
side view, in side-view coordinates (u, v) = (z, y), metres, in the centred head frame:

- ``nose_tip`` (pronasale): the most forward point of the sagittal profile;
- ``chin`` (gnathion): the most forward-and-down point (largest z - y) of the profile below the
  mouth (at least 3 cm below the nose tip);
- ``forehead`` (glabella): the most forward profile point above the nasion, where the nasion is
  the deepest (smallest z) profile point within 5 cm above the nose tip;
- ``top`` (vertex): the highest point of the profile;
- ``back`` (opisthocranion): the rearmost profile point above the nose tip's height;
- ``ear`` (tragus, approximate): the ear is taken as the vertices whose |x| is at least 90 % of
  the head's half-width; the landmark is its front edge (largest z) at its median height;
- ``eye_near`` and ``eye_far`` (the pupils, approximate; for three-quarter photos, where both eyes
  show): ``EYE_HALF_SPAN_M`` (half the mean adult interpupillary distance, 63 mm) from the
  sagittal plane at the nasion's height, as far forward as the rim of its orbit (the median depth
  of the face seen from the front on a 12 mm circle around it: a mesh with open eye sockets has no
  eyeball to hit); one side-view point for both, the eye nearer the camera and the other one
  (their depths differ: :func:`landmark_depths`).

The midline landmarks come from the sagittal section (the mesh cut by the plane x = 0), whose
front/back envelope is the side-view profile.  ``python docs/scripts/make_head_landmarks.py``
recomputes ``samples/heads/makehuman/landmarks.json`` for the bundled head.
"""

from __future__ import annotations

import numpy as np
import trimesh

from photohair.errors import MeshError

__all__ = ["LANDMARK_NAMES", "MIDLINE_LANDMARKS", "sagittal_profile", "compute_landmarks", "landmark_depths",
           "main"]

LANDMARK_NAMES = ("nose_tip", "chin", "forehead", "top", "back", "ear", "eye_near", "eye_far")
#: The landmarks on the sagittal plane (x = 0); the others lie on the side of the head.
MIDLINE_LANDMARKS = ("nose_tip", "chin", "forehead", "top", "back")
#: Half the mean adult interpupillary distance (63 mm; Dodgson 2004), metres.
EYE_HALF_SPAN_M = 0.0315


def sagittal_profile(mesh: trimesh.Trimesh) -> np.ndarray:
    """Return the points of the mesh's section by the sagittal plane x = 0 as (u, v) = (z, y).

    Parameters
    ----------
    mesh : trimesh.Trimesh

    Returns
    -------
    (n, 2) ndarray
        Section polyline vertices, metres (all loops concatenated).
    """
    section = mesh.section(plane_origin=[0.0, 0.0, 0.0], plane_normal=[1.0, 0.0, 0.0])
    loops = [] if section is None else [d for d in section.discrete if len(d)]
    if loops:
        return np.vstack(loops)[:, [2, 1]]
    # no closed section (e.g. an open mesh): the vertices nearest the plane
    v = np.asarray(mesh.vertices)
    near = v[np.abs(v[:, 0]) <= 0.05 * float(np.ptp(v[:, 0])) + 1e-9]
    if len(near) == 0:
        raise MeshError("the head mesh does not cross the sagittal plane x = 0")
    return near[:, [2, 1]]


def compute_landmarks(mesh: trimesh.Trimesh) -> dict:
    """Compute the side-view landmarks of a head mesh (see the module docstring).

    Parameters
    ----------
    mesh : trimesh.Trimesh
        Centred head, metres, +Y up, face toward +Z.

    Returns
    -------
    dict
        name -> (u, v) in metres.
    """
    prof = sagittal_profile(mesh)
    u, v = prof[:, 0], prof[:, 1]
    nose = prof[np.argmax(u)]
    top = prof[np.argmax(v)]
    below = prof[v < nose[1] - 0.03]
    chin = below[np.argmax(below[:, 0] - below[:, 1])] if len(below) else prof[np.argmin(v)]
    # front envelope of the profile (most forward point per 2 mm of height): the face outline
    # (only points less than 4 cm behind the nose tip: the face, not the back of the skull)
    face = prof[u > nose[0] - 0.04]
    bins = np.floor(face[:, 1] / 0.002).astype(np.int64)
    order = np.lexsort((-face[:, 0], bins))
    first = np.ones(len(order), dtype=bool)
    first[1:] = bins[order][1:] != bins[order][:-1]
    front = face[order[first]]  # sorted by height
    fu, fv = front[:, 0], front[:, 1]
    above = front[(fv > nose[1] + 0.005) & (fv < nose[1] + 0.05)]
    if len(above):
        nasion = above[np.argmin(above[:, 0])]
        fore = front[(fv > nasion[1]) & (fv < nasion[1] + 0.04)]
        forehead = fore[np.argmax(fore[:, 0])] if len(fore) else nasion
    else:
        forehead = top
        nasion = np.array([nose[0], nose[1] + 0.02])
    high = prof[v > nose[1]]
    back = high[np.argmin(high[:, 0])] if len(high) else prof[np.argmin(u)]
    verts = np.asarray(mesh.vertices)
    ax = np.abs(verts[:, 0])
    ear_v = verts[ax >= 0.9 * ax.max()]
    vy = np.median(ear_v[:, 1])
    near = ear_v[np.abs(ear_v[:, 1] - vy) < 0.01]
    if len(near) == 0:
        near = ear_v
    ear = (float(near[:, 2].max()), float(vy))
    eye = _eye(mesh, float(nasion[1]), float(nasion[0]))
    out = {
        "nose_tip": nose,
        "chin": chin,
        "forehead": forehead,
        "top": top,
        "back": back,
        "ear": ear,
        "eye_near": eye,
        "eye_far": eye,
    }
    return {k: (float(p[0]), float(p[1])) for k, p in out.items()}


def _eye(mesh: trimesh.Trimesh, height_m: float, fallback_z: float) -> tuple:
    """Side-view (u, v) of the pupil: at x = EYE_HALF_SPAN_M and the nasion's height, as far
    forward as the orbit's rim (the median depth of the face's front surface on a 12 mm circle
    around it, each ray's first hit from the front)."""
    hi = np.asarray(mesh.bounds)[1]
    a = np.linspace(0.0, 2.0 * np.pi, 16, endpoint=False)
    origins = np.column_stack([EYE_HALF_SPAN_M + 0.012 * np.cos(a), height_m + 0.012 * np.sin(a),
                               np.full(len(a), hi[2] + 0.1)])
    loc, ray, _ = mesh.ray.intersects_location(origins, np.tile([0.0, 0.0, -1.0], (len(a), 1)),
                                               multiple_hits=True)
    if len(loc) == 0:
        return fallback_z, height_m
    front = np.full(len(a), -np.inf)
    np.maximum.at(front, ray, loc[:, 2])
    return float(np.median(front[np.isfinite(front)])), height_m


def landmark_depths(mesh: trimesh.Trimesh, landmarks) -> dict:
    """Each landmark's distance from the sagittal plane toward the camera, metres: what a yawed
    photo sees of it (positive: on the photographed side of the head, negative: the far side).

    The midline landmarks (``MIDLINE_LANDMARKS``) are 0 by definition; ``eye_near`` is
    ``EYE_HALF_SPAN_M``, ``eye_far`` minus that.  Any other (the ``ear``, or a name of the user's
    landmarks file) lies on the photographed side of the head: the head's outermost |x| among the
    vertices within 1 cm of its side-view (u, v) (the tragus sits on the ear, which is the head's
    widest part at that place).

    Parameters
    ----------
    mesh : trimesh.Trimesh
        Centred head, metres.
    landmarks : dict name -> (u, v)

    Returns
    -------
    dict name -> float
    """
    v = np.asarray(mesh.vertices, dtype=np.float64)
    out = {}
    for name, uv in landmarks.items():
        if name in MIDLINE_LANDMARKS:
            out[name] = 0.0
            continue
        if name in ("eye_near", "eye_far"):
            out[name] = EYE_HALF_SPAN_M if name == "eye_near" else -EYE_HALF_SPAN_M
            continue
        near = np.hypot(v[:, 2] - float(uv[0]), v[:, 1] - float(uv[1])) <= 0.01
        out[name] = float(np.abs(v[near, 0]).max()) if near.any() else 0.0
    return out
