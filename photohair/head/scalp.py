"""The scalp from a hairline stroke drawn on the side view (paper Section 3.2; issue 4, part 2).

The paper's steps, in order:

1. The stroke is projected on the head mesh along the view direction (rays along +X, from the
   camera's side), and duplicated by the symmetry x -> -x; the stroke followed by its mirror image
   traversed backwards is the closed, oriented 3D contour Gamma^3D = {P_k}.  (Before projecting,
   the stroke is resampled every ``sample_spacing_m`` of arc length.)  Where the stroke's ends are
   not on the sagittal plane, the contour is closed through the midline point of the head found
   by a ray along the surface normal there (projected on the sagittal plane).
2. T_Gamma: the triangles T_k holding the P_k, plus those crossed between consecutive samples,
   found by walking the mesh from T_k along the segment P_k -> P_k+1 projected on each triangle
   (re-aimed at P_k+1 in every triangle) to the neighbour across the edge it leaves through.
3. T_int: from every T_k, step along b_k = n_k x t_k (n_k the normal of T_k, t_k the oriented
   tangent) to the first triangle outside T_Gamma and propagate from there to all neighbours,
   stopping at T_Gamma.  The propagation is done at once as connected components
   (``scipy.sparse.csgraph``) of the face-adjacency graph with T_Gamma removed; a component is on
   the gesture's inside when more b_k steps than -b_k steps land in it.
4. T_scalp = T_int U T_Gamma.

Which side is inside (``inside="auto"``, the default): the gesture's orientation only decides if
both sides are plausible; the rule is *the region that contains the top of the head* (the
highest vertex of the mesh), and if the contour passes over the top itself, the smaller region.
So a hairline drawn from the forehead to the nape, or from the nape to the forehead, gives the
same scalp.  ``inside="gesture"`` applies the paper's rule literally (the side b_k points to:
counter-clockwise seen from outside the head).  The returned contour is always oriented so that
n x t points into the scalp.

The ears (issue 12): no hair grows on the pinna nor on the skin it covers, and a real hairline runs
around the ear's root; tracing it straight across the ear is normal.  Where the resampled stroke
enters an ear's side-view outline (:func:`photohair.head.ears.ear_region`) grown by
``EAR_CLEARANCE_M``, that part is replaced by the outline's boundary the shorter way round, and
where that leaves the ear outside the contour (a line across the ear's upper part goes over its
top) the ear's faces never enter T_int or T_Gamma.  A line under the ear (a bob's, traced where
the hair ends) keeps the paper's scalp as drawn, the ear in it: taking the ear out there left it
bare under the bob's hair (the hair around does not yet cover it); not done.  ``ears=False`` is the paper's literal scalp.

Errors (:class:`ScalpError`): a stroke that is too short or misses the head, a contour that
does not separate the surface into two regions (the propagation leaks over the whole head), an
empty interior, or a scalp covering more than 90 % of the head.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from photohair.errors import ScalpError
from photohair.polyline import resample_spacing
from photohair.head.ears import ear_region, grow_convex, inside_convex
from photohair.head.sideview import project_to_mesh

__all__ = ["Scalp", "scalp_from_hairline", "MIN_HAIRLINE_LENGTH_M"]

#: Shortest accepted hairline stroke (side-view arc length), metres.
MIN_HAIRLINE_LENGTH_M = 0.03
#: Largest fraction of the head's area a scalp may cover.
MAX_SCALP_FRACTION = 0.9
#: A hairline traced over the ear goes around its side-view outline this far out, metres.
EAR_CLEARANCE_M = 0.003


@dataclass(frozen=True, eq=False)
class Scalp:
    """The scalp region of a head mesh (paper Section 3.2).

    Attributes
    ----------
    contour_m : (m, 3) ndarray
        Closed contour on the surface (last point connects to the first), metres: the projected
        stroke samples, their mirror images and every point where the contour crosses a mesh
        edge; oriented so that ``normal x tangent`` points into the scalp.
    contour_face_ids : (m,) int64 ndarray
        Triangle holding each contour point (for a crossing point: the triangle entered).
    face_ids : (k,) int64 ndarray
        T_scalp = T_int U T_Gamma, sorted.
    face_mask : (n_faces,) bool ndarray
        ``True`` on scalp triangles.
    boundary_face_ids : (b,) int64 ndarray
        T_Gamma, the triangles crossed by the contour, sorted.
    area_m2 : float
        Total area of the scalp triangles, square metres.
    interior_area_m2 : float
        Area inside the contour: T_int plus half of T_Gamma (the contour splits the boundary
        band roughly in half), square metres.
    stroke_uv : (n, 2) ndarray
        The hairline stroke as drawn (side view, metres).
    gesture_inside : bool
        Whether the chosen inside is the side the gesture's orientation points to.
    """

    contour_m: np.ndarray
    contour_face_ids: np.ndarray
    face_ids: np.ndarray
    face_mask: np.ndarray
    boundary_face_ids: np.ndarray
    area_m2: float
    interior_area_m2: float
    stroke_uv: np.ndarray
    gesture_inside: bool

    @property
    def n_faces(self) -> int:
        """Number of scalp triangles."""
        return int(len(self.face_ids))


# --------------------------------------------------------------------------- mesh walking


def _face_neighbours(mesh: trimesh.Trimesh) -> np.ndarray:
    """(F, 3) neighbour across edge j = (v_j, v_j+1) of each face, -1 on a border."""
    fue = mesh.faces_unique_edges  # (F, 3) edge ids, edge j = (v_j, v_{j+1})
    n_faces = len(mesh.faces)
    edge_ids = fue.reshape(-1)
    face_of = np.repeat(np.arange(n_faces), 3)
    order = np.argsort(edge_ids, kind="stable")
    e_sorted = edge_ids[order]
    f_sorted = face_of[order]
    same_next = np.zeros(len(order), dtype=bool)
    same_next[:-1] = e_sorted[:-1] == e_sorted[1:]
    other = np.full(len(order), -1, dtype=np.int64)
    i = np.flatnonzero(same_next)
    other[i] = f_sorted[i + 1]
    other[i + 1] = f_sorted[i]
    neighbours = np.full(n_faces * 3, -1, dtype=np.int64)
    neighbours[order] = other
    return neighbours.reshape(n_faces, 3)


class _Walker:
    """Walks a straight line over a triangle mesh, triangle to triangle."""

    def __init__(self, mesh: trimesh.Trimesh):
        self.tri = np.asarray(mesh.triangles)
        self.normals = np.asarray(mesh.face_normals)
        self.neighbours = _face_neighbours(mesh)

    def _exit(self, face, point, direction, came_from):
        """Parameter t and local edge index where point + t*direction leaves ``face``."""
        a = self.tri[face]
        n = self.normals[face]
        best_t, best_j = np.inf, -1
        for j in range(3):
            if came_from == self.neighbours[face, j] and came_from >= 0:
                continue
            p0, p1 = a[j], a[(j + 1) % 3]
            e = p1 - p0
            den = np.dot(np.cross(direction, e), n)
            if abs(den) < 1e-20:
                continue
            w = p0 - point
            t = np.dot(np.cross(w, e), n) / den
            s = np.dot(np.cross(w, direction), n) / den
            if t > 1e-12 and -1e-9 <= s <= 1 + 1e-9 and t < best_t:
                best_t, best_j = t, j
        return best_t, best_j

    def walk_to(self, p0, f0, p1, f1, max_steps=200):
        """Walk from p0 (on f0) to p1 (on f1).

        Returns the crossing points, the faces entered (same length), and whether f1 was reached.
        """
        points, faces = [], []
        cur, face, came_from = np.asarray(p0, float), int(f0), -1
        for _ in range(max_steps):
            if face == f1:
                return points, faces, True
            n = self.normals[face]
            d = p1 - cur
            d = d - n * np.dot(d, n)
            if np.dot(d, d) < 1e-24:
                return points, faces, False
            t, j = self._exit(face, cur, d, came_from)
            if j < 0 or t >= 1.0:  # the target lies in this triangle's plane region
                return points, faces, False
            nxt = self.neighbours[face, j]
            if nxt < 0:
                return points, faces, False
            cur = cur + t * d
            came_from, face = face, int(nxt)
            points.append(cur)
            faces.append(face)
        return points, faces, False

    def step_out(self, p0, f0, direction, blocked, max_steps=12):
        """March from p0 along ``direction`` (re-projected in each face) to the first face not blocked."""
        cur, face, came_from = np.asarray(p0, float), int(f0), -1
        for _ in range(max_steps):
            if not blocked[face]:
                return face
            n = self.normals[face]
            d = direction - n * np.dot(direction, n)
            norm = np.linalg.norm(d)
            if norm < 1e-12:
                return -1
            d = d / norm * 1.0  # unit direction, t in metres
            t, j = self._exit(face, cur, d, came_from)
            if j < 0 or self.neighbours[face, j] < 0:
                return -1
            cur = cur + t * d
            came_from, face = face, int(self.neighbours[face, j])
        return -1 if blocked[face] else face


# --------------------------------------------------------------------------- stroke handling


def _placed(exc, point_uv, nearest_uv):
    """Attach the bad side-view point and the nearest valid one (the app and the photo tools
    show them in photo pixels)."""
    exc.point_uv = tuple(float(c) for c in point_uv)
    exc.nearest_uv = None if nearest_uv is None else tuple(float(c) for c in nearest_uv)
    return exc


def _nearest_on_head_uv(mesh, point_uv):
    """The side-view point of the head nearest ``point_uv`` (a vertex, 2 mm inside its outline
    toward the head centre so that it is over the head)."""
    uv = np.asarray(mesh.vertices)[:, [2, 1]]
    p = uv[int(np.argmin(np.linalg.norm(uv - np.asarray(point_uv, float), axis=1)))]
    c = uv.mean(axis=0)
    d = c - p
    n = np.linalg.norm(d)
    return p + 0.002 * d / n if n > 0 else p


def _check_stroke(stroke) -> np.ndarray:
    stroke = np.asarray(stroke, dtype=np.float64)
    if stroke.ndim != 2 or stroke.shape[1] != 2:
        raise ScalpError(f"the hairline must be an (n, 2) array of side-view points, got shape {stroke.shape}")
    if len(stroke) < 2:
        raise ScalpError(f"the hairline needs at least 2 points, got {len(stroke)}")
    if not np.isfinite(stroke).all():
        raise ScalpError("the hairline contains NaN or infinite coordinates")
    keep = np.concatenate([[True], np.linalg.norm(np.diff(stroke, axis=0), axis=1) > 0])
    stroke = stroke[keep]
    length = float(np.linalg.norm(np.diff(stroke, axis=0), axis=1).sum()) if len(stroke) > 1 else 0.0
    if length < MIN_HAIRLINE_LENGTH_M:
        raise ScalpError(
            f"the hairline is too short ({length * 100:.1f} cm; at least {MIN_HAIRLINE_LENGTH_M * 100:.0f} cm): "
            "draw it from the forehead around the side of the head to the nape"
        )
    return stroke


def _midline_waypoint(mesh, point, face):
    """Point of the surface on x = 0 reached from ``point`` along its normal projected on x = 0."""
    n = mesh.face_normals[face].copy()
    n[0] = 0.0
    norm = np.linalg.norm(n)
    if norm < 1e-9:
        return None
    n /= norm
    far = float(np.linalg.norm(mesh.extents)) * 2.0
    origin = np.array([0.0, point[1], point[2]]) + n * far
    loc, _, tri = mesh.ray.intersects_location(origin[None], -n[None], multiple_hits=False)
    if len(loc) == 0:
        return None
    return loc[0], int(tri[0])


def scalp_from_hairline(
    head,
    stroke_uv: np.ndarray,
    *,
    inside: str = "auto",
    sample_spacing_m: float = 0.003,
    ears: bool = True,
) -> Scalp:
    """Build the scalp from a hairline stroke drawn on the side view (paper Section 3.2).

    Parameters
    ----------
    head : Head or trimesh.Trimesh
        The head (centred, symmetric about x = 0).
    stroke_uv : (n, 2) array_like
        Hairline in side-view coordinates (u, v) = (z, y), metres, as drawn.  Ends that overshoot
        the head's outline are trimmed; it should start and end near the outline.
    inside : {"auto", "gesture"}
        How to choose the inside of the contour (see the module docstring).
    sample_spacing_m : float
        Arc-length spacing the stroke is resampled to before projection, metres.
    ears : bool
        Keep the ears out of the scalp (:mod:`photohair.head.ears`; see the module docstring).

    Returns
    -------
    Scalp

    Raises
    ------
    ScalpError
        The stroke is too short, misses the head (or has a gap over it), or does not enclose a
        region of the head.
    """
    if inside not in ("auto", "gesture"):
        raise ScalpError(f"inside must be 'auto' or 'gesture', got {inside!r}")
    mesh = head if isinstance(head, trimesh.Trimesh) else head.mesh
    drawn = _check_stroke(stroke_uv)
    spacing = float(sample_spacing_m)
    uv = resample_spacing(drawn, spacing)
    ear = ear_region(head) if ears else None
    outline = None if ear is None else ear.outline(-1)
    if outline is None:
        found = _scalp(mesh, uv, inside)
    else:  # the hairline runs around the ear's root, the shorter way
        path = grow_convex(outline, EAR_CLEARANCE_M, spacing)
        found = _scalp(mesh, _around_ear(uv, path, spacing), inside)
        if (found.interior & ear.face_mask).any():
            # a line under the ear (a bob's, traced where the hair ends): the paper's scalp as
            # drawn, the ear in it (not done: keeping the ear out left it bare under the hair)
            found, ear = _scalp(mesh, uv, inside), None
    return found.scalp(drawn, None if ear is None else ear.face_mask, mesh.area_faces)


@dataclass(frozen=True, eq=False)
class _Found:
    """The contour, T_Gamma and T_int of one hairline, before the ears are taken out."""

    contour: np.ndarray
    contour_f: np.ndarray
    gamma: np.ndarray
    interior: np.ndarray
    choose_in: bool

    def scalp(self, drawn, ear_mask, face_area) -> Scalp:
        gamma, interior = self.gamma, self.interior
        if ear_mask is not None:  # no hair grows on the ears
            gamma, interior = gamma & ~ear_mask, interior & ~ear_mask
        mask = interior | gamma
        return Scalp(
            contour_m=self.contour,
            contour_face_ids=self.contour_f,
            face_ids=np.flatnonzero(mask).astype(np.int64),
            face_mask=mask,
            boundary_face_ids=np.flatnonzero(gamma).astype(np.int64),
            area_m2=float(face_area[mask].sum()),
            interior_area_m2=float(face_area[interior].sum() + 0.5 * face_area[gamma].sum()),
            stroke_uv=drawn.copy(),
            gesture_inside=bool(self.choose_in),
        )


def _around_ear(uv: np.ndarray, path: np.ndarray, spacing: float) -> np.ndarray:
    """The side-view stroke ``uv`` with each run of points inside the convex CCW polygon ``path``
    replaced by the polygon's boundary between where it enters and leaves, the shorter way round
    (over the ear's top where the stroke crosses its upper part, under its lobe where it clips
    that).  A run at an end of the stroke is cut at the boundary."""
    inside = inside_convex(path, uv)
    n, k = len(uv), len(path)

    def crossing(a, b):  # the boundary point on segment a (outside) -> b (inside)
        lo, hi = 0.0, 1.0
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            if inside_convex(path, a + mid * (b - a))[0]:
                hi = mid
            else:
                lo = mid
        return a + hi * (b - a)

    def edge_of(p):  # index j of the polygon edge (path[j], path[j+1]) holding boundary point p
        e = np.roll(path, -1, axis=0) - path
        w = p - path
        t = np.clip(np.einsum("ij,ij->i", w, e) / np.maximum(np.einsum("ij,ij->i", e, e), 1e-30), 0.0, 1.0)
        return int(np.argmin(np.linalg.norm(w - t[:, None] * e, axis=1)))

    out, i = [], 0
    while i < n:
        if not inside[i]:
            out.append(uv[i])
            i += 1
            continue
        j = i
        while j + 1 < n and inside[j + 1]:
            j += 1
        if i == 0 and j == n - 1:  # all of it over the ear: nothing to go around
            return uv
        if i == 0:
            out.append(crossing(uv[j + 1], uv[j]))
        elif j == n - 1:
            out.append(crossing(uv[i - 1], uv[i]))
        else:
            a, b = crossing(uv[i - 1], uv[i]), crossing(uv[j + 1], uv[j])
            ja, jb = edge_of(a), edge_of(b)
            # clockwise: a, path[ja], path[ja - 1], ..., path[jb + 1], b;
            # counter-clockwise: a, path[ja + 1], ..., path[jb], b
            cw = np.vstack([a, *[path[(ja - m) % k] for m in range((ja - jb) % k)], b])
            ccw = np.vstack([a, *[path[(ja + 1 + m) % k] for m in range((jb - ja) % k)], b])
            arc = min(cw, ccw, key=lambda c: float(np.linalg.norm(np.diff(c, axis=0), axis=1).sum()))
            out.extend(resample_spacing(arc, spacing))
        i = j + 1
    return np.asarray(out)


def _scalp(mesh, uv: np.ndarray, inside: str) -> _Found:
    """Steps 1-4 of the module docstring on the resampled stroke ``uv``."""

    # 1. projection along the view direction, trimming overshooting ends
    pts, fids, hit = project_to_mesh(mesh, uv, side=-1)
    if not hit.any():
        raise _placed(ScalpError("the hairline misses the head: no point of it lies over the head in the "
                                 "side view"), uv[0], _nearest_on_head_uv(mesh, uv[0]))
    first, last = np.flatnonzero(hit)[[0, -1]]
    inner = hit[first : last + 1]
    if not inner.all():
        gap = np.flatnonzero(~inner) + first
        raise _placed(ScalpError(
            f"the hairline leaves the head between its ends ({len(gap)} of {len(uv)} resampled points "
            f"miss it, first at u = {uv[gap[0], 0]:.3f} m, v = {uv[gap[0], 1]:.3f} m): "
            "draw it over the head"
        ), uv[gap[0]], _nearest_on_head_uv(mesh, uv[gap[0]]))
    left, left_f = pts[first : last + 1], fids[first : last + 1]
    if len(left) < 2 or np.linalg.norm(np.diff(left, axis=0), axis=1).sum() < MIN_HAIRLINE_LENGTH_M:
        raise ScalpError("the part of the hairline over the head is too short (under 3 cm)")
    # mirror image, snapped to the surface
    right, _, right_f = trimesh.proximity.closest_point(mesh, left * np.array([-1.0, 1.0, 1.0]))
    right_f = np.asarray(right_f, dtype=np.int64)

    # closed sample sequence: stroke, (midline point), mirror backwards, (midline point)
    samples = [left]
    sample_f = [left_f]
    way = _midline_waypoint(mesh, left[-1], left_f[-1]) if abs(left[-1, 0]) > 0.002 else None
    if way is not None:
        samples.append(way[0][None])
        sample_f.append(np.array([way[1]]))
    samples.append(right[::-1])
    sample_f.append(right_f[::-1])
    way = _midline_waypoint(mesh, left[0], left_f[0]) if abs(left[0, 0]) > 0.002 else None
    if way is not None:
        samples.append(way[0][None])
        sample_f.append(np.array([way[1]]))
    P = np.vstack(samples)
    PF = np.concatenate(sample_f).astype(np.int64)

    # 2. T_Gamma: walk between consecutive samples
    walker = _Walker(mesh)
    contour, contour_f, is_sample = [], [], []
    n_p = len(P)
    for k in range(n_p):
        k1 = (k + 1) % n_p
        contour.append(P[k])
        contour_f.append(PF[k])
        is_sample.append(True)
        cps, cfs, ok = walker.walk_to(P[k], PF[k], P[k1], PF[k1])
        if not ok:  # fall back: triangles under points along the chord
            chord = P[k] + np.linspace(0, 1, 12)[1:-1, None] * (P[k1] - P[k])
            cps, _, cfs = trimesh.proximity.closest_point(mesh, chord)
            cps, cfs = list(cps), list(np.asarray(cfs, dtype=np.int64))
        contour.extend(cps)
        contour_f.extend(cfs)
        is_sample.extend([False] * len(cps))
    contour = np.asarray(contour)
    contour_f = np.asarray(contour_f, dtype=np.int64)
    n_faces = len(mesh.faces)
    gamma = np.zeros(n_faces, dtype=bool)
    gamma[contour_f] = True
    gamma[PF] = True

    # 3. T_int by propagation: connected components of the faces outside T_Gamma
    adj = mesh.face_adjacency
    keep = ~(gamma[adj[:, 0]] | gamma[adj[:, 1]])
    a, b = adj[keep, 0], adj[keep, 1]
    graph = coo_matrix((np.ones(len(a)), (a, b)), shape=(n_faces, n_faces))
    n_comp, labels = connected_components(graph, directed=False)
    labels = np.where(gamma, -1, labels)
    # b_k = n_k x t_k at the samples: step to the first face outside T_Gamma on each side
    t = np.roll(P, -1, axis=0) - P
    t /= np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-15)
    bk = np.cross(mesh.face_normals[PF], t)
    votes_in = np.zeros(n_comp)
    votes_out = np.zeros(n_comp)
    for k in range(n_p):
        for sign, votes in ((1.0, votes_in), (-1.0, votes_out)):
            f = walker.step_out(P[k], PF[k], sign * bk[k], gamma)
            if f >= 0:
                votes[labels[f]] += 1
    face_area = mesh.area_faces
    comp_area = np.bincount(labels[~gamma], weights=face_area[~gamma], minlength=n_comp)
    voted = (votes_in + votes_out) > 0
    if not voted.any():
        raise ScalpError("the hairline does not enclose a region: no triangle lies beside the contour")
    leaky = voted & (np.minimum(votes_in, votes_out) > 0.25 * np.maximum(votes_in, votes_out))
    big_leak = leaky & (comp_area > 0.05 * mesh.area)
    if big_leak.any():
        raise ScalpError(
            "the hairline does not enclose a region: its contour and mirror image do not cut the head "
            "in two (the inside propagation leaks over the whole head); draw it from the forehead "
            "to the nape, starting and ending on the head's outline"
        )
    side_in = votes_in > votes_out
    # components with no votes (small islands in the contour band): side of the nearest sample
    has_faces = np.bincount(labels[~gamma], minlength=n_comp) > 0
    islands = ~voted & has_faces
    if islands.any():
        faces_i = np.flatnonzero((labels >= 0) & islands[np.maximum(labels, 0)])
        centres = mesh.triangles_center[faces_i]
        _, k = cKDTree(P).query(centres)
        inner = np.einsum("ij,ij->i", centres - P[k], bk[k]) > 0
        ins = np.bincount(labels[faces_i], weights=inner.astype(float), minlength=n_comp)
        tot = np.bincount(labels[faces_i], minlength=n_comp)
        side_in[islands] = ins[islands] > 0.5 * tot[islands]
    area_in = comp_area[side_in].sum()
    area_out = comp_area[~side_in].sum()
    if area_in <= 0 or area_out <= 0:
        raise ScalpError(
            "the hairline does not enclose a region: one side of its contour is empty; "
            "draw it from the forehead around the side of the head to the nape"
        )
    choose_in = True
    if inside == "auto":
        v = mesh.vertices
        top = int(np.argmax(v[:, 1]))
        top_faces = mesh.vertex_faces[top]
        top_faces = top_faces[top_faces >= 0]
        top_labels = labels[top_faces]
        top_labels = top_labels[top_labels >= 0]
        if len(top_labels):
            choose_in = bool(side_in[np.bincount(top_labels).argmax()])
        else:
            choose_in = area_in <= area_out
    interior = np.zeros(n_faces, dtype=bool)
    chosen = side_in if choose_in else ~side_in
    interior[~gamma] = chosen[labels[~gamma]]
    mask = interior | gamma
    area = float(face_area[mask].sum())
    if area > MAX_SCALP_FRACTION * mesh.area:
        raise ScalpError(
            f"the scalp would cover {area / mesh.area:.0%} of the head: the hairline does not enclose a "
            "sensible region"
        )
    if not choose_in:  # orient so that n x t points into the scalp
        contour = contour[::-1]
        # segment i -> i+1 of the reversed contour lies in the face of original point m-2-i
        contour_f = np.roll(contour_f[::-1], -1)
    return _Found(contour, contour_f, gamma, interior, bool(choose_in))
