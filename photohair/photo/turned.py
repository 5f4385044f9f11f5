"""Strokes traced over a photo of a turned head, in the side view (issue 12: three-quarter photos).

A side view loses the depth x of what it shows; a photo of a head turned by a yaw psi
(:class:`~photohair.photo.registration.Registration`) mixes it into the picture: a point (x, y, z)
lands at ``m z cos(psi) + x sin(psi)`` across the photo.  So a stroke traced on the photo needs
a depth to become a side-view stroke, and each kind has its own, from what it stands for:

* **hairline** (a curve on the scalp): each point is where its pixel's ray first meets the head
  mesh; points whose ray misses the head take the depth of the nearest point that hits (along
  the stroke).
* **strand** (a strand, drawn root first, hanging in a plane along the head as a side-view
  stroke does): its root is where the root pixel's ray meets the head (or the head's point
  nearest that ray), and the whole stroke lies in the plane x = x_root, parallel to the
  sagittal plane.  With the body under the head (:mod:`photohair.head.body`), a point drawn
  over the body (its ray meets the body before the head, or only the body) is hair lying on
  it, seen in front of it: it takes the depth of that first hit (a strand drawn over the
  shoulder comes forward over it, out of its root's plane); the points between (and after)
  take depths linear by point index between the root's and those on the body (held after the
  last), so a strand that is nowhere drawn over the body stays in its root's plane.
* **volume** and **cut** (the hair's outline): the outline of a body turned about its vertical
  axis is not on one plane.  The head's horizontal section is taken as an ellipse of half-width A
  (x) and half-depth B (z) about the head's axis: its outline seen at yaw psi lies
  ``sqrt(A^2 sin^2 psi + B^2 cos^2 psi)`` from the axis, its side-view outline B, so an outline
  stroke's u is the photo's stretched by ``B / sqrt(A^2 sin^2 psi + B^2 cos^2 psi)`` (1 for a round
  head, 1 / cos(psi) for a flat one).
* anything else (parting, tie, ...): the sagittal plane (``Registration.to_side_view``).

At psi = 0 every rule is ``Registration.to_side_view`` itself (the profile, unchanged).

:func:`side_view_to_photo` is the way back (where a side-view stroke shows on the photo: the
hair mask's seeds, the traced strokes of the comparison): a hairline point's depth is the head's
surface seen from the camera's side along X at its (u, v), a strand's the root's, so that
tracing a stroke and mapping it back gives the traced pixels (where the ray's first hit is also
the head's outermost point along X, i.e. away from the ear's and the nose's shadows).  A strand
point whose line along X meets the body where the camera sees it is read back as lying there
(of two such places, the one nearest the previous point's depth), the others by the same
interpolation: a strand drawn on the body and beside it maps back to its pixels.  Only a point
that cannot lie in its root's plane is read back on the body: one whose ray from the camera, at
the root's depth, would meet the body first (tracing would have put it there); a point traced
hanging free beside the body stays in the plane even where its side-view line meets the body's
visible side (read back on the body, the bundled 3/4 sample's strands down her back landed on her
sweater, and seeded the hair mask there).

Limits: a strand's plane is its root's, so a strand that leaves the crown and falls down the
side of the head is placed as if it hung in the root's plane; the app's side-view canvas maps
the photo through the sagittal plane and shows each stroke where this module puts it on the
photo (``photohair.app`` ``Controller.shown_points``).
"""

from __future__ import annotations

import math

import numpy as np

from photohair.errors import RegistrationError

__all__ = ["stroke_to_side_view", "side_view_to_photo", "outline_registration", "outline_stretch"]

#: Stroke kinds taken as the hair's outline.
OUTLINE_KINDS = ("volume", "cut")


def _sagittal_points(px, registration) -> np.ndarray:
    """(n, 3) the sagittal-plane points (0, v, u) under the pixels."""
    uv = np.asarray(registration.to_side_view(px), dtype=np.float64).reshape(-1, 2)
    return np.column_stack([np.zeros(len(uv)), uv[:, 1], uv[:, 0]])


def _first_hits(mesh, origins, direction) -> np.ndarray:
    """(n, 3) where each ray (origin, direction) first meets the mesh; NaN for a miss."""
    out = np.full((len(origins), 3), np.nan)
    if len(origins) == 0:
        return out
    dirs = np.broadcast_to(direction, origins.shape).copy()
    loc, ray, _ = mesh.ray.intersects_location(origins, dirs, multiple_hits=True)
    if len(loc) == 0:
        return out
    t = np.einsum("ij,ij->i", loc - origins[ray], dirs[ray])
    order = np.lexsort((t, ray))
    first = np.ones(len(order), bool)
    first[1:] = ray[order][1:] != ray[order][:-1]
    out[ray[order][first]] = loc[order][first]
    return out


def _nearest_on_ray(mesh, origin, direction, reach_m: float) -> np.ndarray:
    """The head point nearest a ray that misses it (sampled along ``+-reach_m``)."""
    import trimesh

    ts = np.linspace(-reach_m, reach_m, 81)
    pts = origin[None] + ts[:, None] * direction[None]
    closest, dist, _ = trimesh.proximity.closest_point(mesh, pts)
    return closest[int(np.argmin(dist))]


def _rays(px, registration, head):
    mesh = getattr(head, "mesh", head)
    f = np.asarray(registration.view_direction, dtype=np.float64)
    reach = 2.0 * float(np.max(np.abs(np.asarray(mesh.bounds)))) + 0.1
    on_plane = _sagittal_points(px, registration)
    return mesh, f, reach, on_plane


def _at_depth(on_plane, f, x) -> np.ndarray:
    """Side-view (u, v) of the points of the pixels' rays at depth x (the rays cross x = 0 at
    ``on_plane``; ``f`` their direction, never parallel to the sagittal plane below 90 deg yaw)."""
    t = np.asarray(x, dtype=np.float64) / f[0]
    p = on_plane + t[:, None] * f[None]
    return np.column_stack([p[:, 2], p[:, 1]])


def outline_stretch(registration, head) -> float:
    """``B / sqrt(A^2 sin^2 psi + B^2 cos^2 psi)``: how much an outline's u is stretched from the
    photo (see the module), A and B the head's half-width and half-depth (its bounding box)."""
    from photohair.head.sideview import outline_stretch as stretch

    return stretch(float(registration.yaw_rad), getattr(head, "mesh", head))


def outline_registration(registration, head):
    """The registration whose side-view map the outline strokes use: the same camera but the
    yaw whose 1 / cos is :func:`outline_stretch` (the head's axis stays where it is)."""
    from photohair.photo.registration import Registration

    if registration.yaw_rad == 0.0:
        return registration
    k = outline_stretch(registration, head)
    eff = math.acos(min(1.0, 1.0 / k)) if k > 1.0 else 0.0
    return Registration(registration.scale_px_per_m, registration.rotation_rad, registration.translation_px,
                        registration.mirror, math.copysign(eff, registration.yaw_rad))


def stroke_to_side_view(px, kind: str, registration, head, body=None) -> np.ndarray:
    """Side-view (u, v) metres of a stroke traced on a registered photo (the module's rules).

    Parameters
    ----------
    px : (n, 2) array_like
        The stroke in photo pixels, in drawing order (a strand's root first).
    kind : str
        The stroke kind (``hairline``, ``strand``, ``volume``, ``cut``, ...).
    registration : Registration
    head : Head or trimesh.Trimesh
        The registered head (centred frame).
    body : photohair.head.body.Body, optional
        The body under the head: strand points drawn over it lie on it (see the module).

    Returns
    -------
    (n, 2) float64
    """
    pts = np.asarray(px, dtype=np.float64).reshape(-1, 2)
    if not np.all(np.isfinite(pts)):
        raise RegistrationError("the stroke's photo pixels contain NaN or inf")
    planar = _without_depth(pts, kind, registration, head, to_side_view=True)
    if planar is not None:
        return planar
    mesh, f, reach, on_plane = _rays(pts, registration, head)
    if kind == "strand":
        hit = _first_hits(mesh, on_plane[:1] - reach * f, f)[0]
        if not np.all(np.isfinite(hit)):
            hit = _nearest_on_ray(mesh, on_plane[0], f, reach)
        x = np.full(len(pts), np.nan)
        x[0] = hit[0]
        if body is not None and len(pts) > 1:
            on_body = _body_hits(mesh, body.mesh(), on_plane[1:] - reach * f, f)
            x[1:] = on_body[:, 0]
        return _at_depth(on_plane, f, _by_index(x))
    x = _filled_along(pts, _first_hits(mesh, on_plane - reach * f, f)[:, 0])
    if x is None:
        x = np.full(len(pts), _nearest_on_ray(mesh, on_plane[0], f, reach)[0])
    return _at_depth(on_plane, f, x)


def _without_depth(pts, kind, registration, head, *, to_side_view: bool):
    """The map of the strokes that need no depth (any stroke in profile, the outlines, the
    midline kinds): side-view (n, 2) or pixels (n, 2); None for a hairline or strand over a
    turned head."""
    if registration.yaw_rad != 0.0 and len(pts) and kind in ("hairline", "strand"):
        return None
    reg = outline_registration(registration, head) if kind in OUTLINE_KINDS else registration
    out = reg.to_side_view(pts) if to_side_view else reg.to_pixels(pts)
    return np.asarray(out, dtype=np.float64).reshape(-1, 2)


def _body_hits(mesh, body_mesh, origins, direction) -> np.ndarray:
    """(n, 3) where each ray first meets the body when it meets it before the head (NaN
    elsewhere): hair drawn there lies on the body, in front of it."""
    on_body = _first_hits(body_mesh, origins, direction)
    on_head = _first_hits(mesh, origins, direction)
    t_body = (on_body - origins) @ direction
    t_head = (on_head - origins) @ direction
    on_body[np.isfinite(t_head) & ~(t_body < t_head)] = np.nan
    return on_body


def _by_index(x):
    """Depths x (n,) with their NaN filled linearly by point index between the known ones
    (held after the last; x[0] is always known)."""
    ok = np.isfinite(x)
    i = np.arange(len(x))
    return np.interp(i, i[ok], x[ok])


def _filled_along(pts, x):
    """Depths x (n,) with their NaN (misses) filled from the nearest hits along the stroke
    (linear in arc length, held at the ends); None when every point missed."""
    ok = np.isfinite(x)
    if not ok.any():
        return None
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    return np.interp(s, s[ok], x[ok])


def _side_depths(mesh, uv, camera_side: float, reach: float) -> np.ndarray:
    """x of the head's surface first met along X from the camera's side (``camera_side`` -1: the
    camera at -X) at each side-view (u, v); NaN where the line misses the head."""
    origins = np.column_stack([np.full(len(uv), camera_side * reach), uv[:, 1], uv[:, 0]])
    return _first_hits(mesh, origins, np.array([-camera_side, 0.0, 0.0]))[:, 0]


def side_view_to_photo(uv, kind: str, registration, head, body=None) -> np.ndarray:
    """Photo pixels (n, 2) of a side-view stroke (n, 2) metres: the inverse of
    :func:`stroke_to_side_view` (see the module; ``body`` as there)."""
    pts = np.asarray(uv, dtype=np.float64).reshape(-1, 2)
    planar = _without_depth(pts, kind, registration, head, to_side_view=False)
    if planar is not None:
        return planar
    mesh = getattr(head, "mesh", head)
    reach = 2.0 * float(np.max(np.abs(np.asarray(mesh.bounds)))) + 0.1
    side = -1.0 if not registration.mirror else 1.0
    if kind == "strand":
        x0 = _side_depths(mesh, pts[:1], side, reach)[0]
        if not np.isfinite(x0):
            origin = np.array([0.0, pts[0, 1], pts[0, 0]])
            x0 = _nearest_on_ray(mesh, origin, np.array([1.0, 0.0, 0.0]), reach)[0]
        x = np.full(len(pts), x0)
        if body is not None and len(pts) > 1:
            bm = body.mesh()
            on = _seen_on_body(pts[1:], x0, side, reach, registration, mesh, bm)
            # read on the body only a point that cannot lie in its root's plane: there, the
            # camera's ray through it meets the body first (tracing would have put it on the
            # body); one beside the body stays in the plane, as tracing put it
            f = np.asarray(registration.view_direction, dtype=np.float64)
            in_plane = np.column_stack([np.full(len(pts) - 1, x0), pts[1:, 1], pts[1:, 0]])
            on[~np.isfinite(_body_hits(mesh, bm, in_plane - reach * f, f)[:, 0])] = np.nan
            x = _by_index(np.r_[x0, on])
    else:
        x = _filled_along(pts, _side_depths(mesh, pts, side, reach))
        if x is None:
            x = np.zeros(len(pts))
    return np.asarray(registration.project(np.column_stack([x, pts[:, 1], pts[:, 0]])), np.float64)


def _seen_on_body(uv, x0: float, side: float, reach: float, registration, mesh, body_mesh) -> np.ndarray:
    """x (n,) of the body's surface the camera sees on each side-view point's line along X
    (the nearest to the previous point's depth where two are seen); NaN where none is."""
    origins = np.column_stack([np.full(len(uv), side * reach), uv[:, 1], uv[:, 0]])
    loc, ray, _ = body_mesh.ray.intersects_location(origins, np.tile([-side, 0.0, 0.0], (len(uv), 1)),
                                                    multiple_hits=True)
    out = np.full(len(uv), np.nan)
    if len(loc) == 0:
        return out
    f = np.asarray(registration.view_direction, dtype=np.float64)
    seen = _body_hits(mesh, body_mesh, loc - reach * f, f)
    ok = np.linalg.norm(seen - loc, axis=1) < 1e-6  # the camera's ray meets the body first there
    prev = x0
    for i in range(len(uv)):
        cand = loc[(ray == i) & ok, 0]
        if len(cand):
            out[i] = prev = cand[np.argmin(np.abs(cand - prev))]
    return out
