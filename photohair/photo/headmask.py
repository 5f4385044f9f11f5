"""The head's side-view silhouette in photo pixels, and the face sphere from the head's landmarks.

A photo project lines the head up with the photo (a ``Registration``); what lies on the head in
the photo follows from the head mesh: :func:`head_silhouette_px` fills the projection of every
triangle (orthographic side view, (u, v) = (z, y)) into a mask at the photo's size.  Proposals,
snapping (a hairline stays on the head) and the photo-pixel error messages use it.
"""

from __future__ import annotations

import cv2
import numpy as np

__all__ = ["head_silhouette_px", "hairline_allowed_px", "nearest_inside_px", "face_sphere_from_landmarks"]


def head_silhouette_px(head, registration, shape) -> np.ndarray:
    """(H, W) bool: photo pixels whose centre the head covers, seen from the registration's camera.

    Parameters
    ----------
    head : Head or trimesh.Trimesh
    registration : Registration
    shape : (H, W) or (H, W, C)
    """
    mesh = getattr(head, "mesh", head)
    h, w = int(shape[0]), int(shape[1])
    v = np.asarray(mesh.vertices, dtype=np.float64)
    if getattr(registration, "yaw_rad", 0.0) != 0.0:
        px = np.asarray(registration.project(v), dtype=np.float64)
    else:  # the profile: the side view's (u, v) = (z, y)
        px = np.asarray(registration.to_pixels(v[:, [2, 1]]), dtype=np.float64)
    tri = np.round(px[np.asarray(mesh.faces)] * 16).astype(np.int32)  # (F, 3, 2), 4 fraction bits
    out = np.zeros((h, w), np.uint8)
    # one triangle at a time: a single fillPoly of overlapping polygons fills by parity
    lo, hi = tri.min(axis=1), tri.max(axis=1)
    on = (hi[:, 0] >= 0) & (hi[:, 1] >= 0) & (lo[:, 0] < w * 16) & (lo[:, 1] < h * 16)
    for t in tri[on]:
        cv2.fillConvexPoly(out, t, 1, lineType=cv2.LINE_8, shift=4)
    return out.astype(bool)


def hairline_allowed_px(head, registration, shape, *, ear_fraction: float = 0.9) -> np.ndarray:
    """(H, W) bool: where a hairline may be snapped to: on the head's silhouette, not on the ear.

    Seen from the side the ear covers part of the skull; a hairline point moved onto it would
    project onto the ear (far out in x) and break the scalp.  The ear is the vertices whose |x|
    is at least ``ear_fraction`` of the head's half-width (as the ear landmark is found); the
    triangles among them are removed from the silhouette, grown by 2 px.
    """
    mesh = getattr(head, "mesh", head)
    sil = head_silhouette_px(mesh, registration, shape)
    v = np.asarray(mesh.vertices, dtype=np.float64)
    half = 0.5 * float(np.ptp(v[:, 0]))
    ear_v = np.abs(v[:, 0]) >= ear_fraction * half
    faces = np.asarray(mesh.faces)
    ear_f = ear_v[faces].all(axis=1)
    if not ear_f.any():
        return sil
    import trimesh

    ear = trimesh.Trimesh(v, faces[ear_f], process=False)
    ear_px = head_silhouette_px(ear, registration, shape)
    ear_px = cv2.dilate(ear_px.astype(np.uint8), np.ones((5, 5), np.uint8)) > 0
    return sil & ~ear_px


def nearest_inside_px(mask: np.ndarray, points_px) -> np.ndarray:
    """For each pixel point (n, 2) the nearest pixel centre inside ``mask`` (itself if inside).

    Returns (n, 2) float pixels; raises ValueError on an empty mask.
    """
    m = np.asarray(mask, bool)
    if not m.any():
        raise ValueError("the mask is empty")
    p = np.atleast_2d(np.asarray(points_px, dtype=np.float64))
    ys, xs = np.nonzero(m)
    from scipy.spatial import cKDTree

    _, idx = cKDTree(np.column_stack([xs, ys])).query(p)
    return np.column_stack([xs[idx], ys[idx]]).astype(np.float64)


def face_sphere_from_landmarks(landmarks) -> tuple:
    """The push-back sphere in front of the face, from the side-view landmarks.

    Centre height halfway between the forehead (glabella) and the chin, radius 0.59 of that
    distance, centre 0.45 radii in front of the nose tip: the sphere holds the hair off the
    forehead, eyes, nose and cheeks and ends about 4 cm behind the nose tip (on the bundled
    head: centre (0, -0.031, 0.140) m, radius 0.080 m, the sphere the samples were tuned with).

    Returns
    -------
    centre_m : (3,) tuple, radius_m : float
    """
    nose = np.asarray(landmarks["nose_tip"], dtype=np.float64)
    chin = np.asarray(landmarks["chin"], dtype=np.float64)
    brow = np.asarray(landmarks["forehead"], dtype=np.float64)
    r = 0.59 * float(brow[1] - chin[1])
    if not r > 0:
        raise ValueError("the forehead landmark is not above the chin")
    v = 0.5 * float(brow[1] + chin[1])
    u = float(nose[0]) + 0.45 * r
    return (0.0, v, u), r
