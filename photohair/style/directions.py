"""Clamp directions over the scalp: the global root tilt, sketched direction strokes and partings.

The paper clamps every strand along the scalp normal (Section 3.3) and names as future work
"locally varying clamping directions ... specified, together with the possible parting, using an
extra sketch".  A clamp direction here is the scalp normal ``n`` tilted by an angle ``theta``
toward a tangent direction ``t``; the field is carried as the tangent vector ``v = theta t``
(radians), so that it can be interpolated and where opposite directions meet it passes through
the normal rather than jumping.

- **Default** (no direction stroke): ``theta = Settings.root_tilt_deg`` toward the examples'
  drawn flow, interpolated like their parameters (0: the paper's normal clamp).
- **Direction strokes** (drawn over the top or the side view) are projected onto the head; each
  sample (every DIRECTION_SAMPLE_SPACING_M) gives its tangent direction and the stroke's
  ``tilt_deg``, and sets the roots within 0.75 root spacings of it (and its nearest root).  Side-view strokes are
  mirrored (x -> -x) like the hairline, since the side view sees one side; top-view strokes
  are not.  The rest of the field is the harmonic interpolation of those roots over the root
  triangulation (the graph Laplacian, ``scipy.sparse``), weakly screened toward the default
  (length SCREENING_LENGTH_M, far larger than a head, so that only roots cut off from every
  stroke in the triangulation fall back to it).
- **Partings** then turn the directions near them away from the line
  (:mod:`photohair.style.partings`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix, diags
from scipy.sparse.linalg import spsolve
from scipy.spatial import cKDTree

from photohair.errors import StrokeError
from photohair.head.views import project_to_head
from photohair.polyline import resample_spacing
from photohair.style.partings import _unit
from photohair.style.partings import _vertex_normals_at as _normals_at
from photohair.style.partings import check_length

__all__ = ["DirectionSamples", "direction_samples", "direction_field", "field_at",
           "default_vectors", "tilt_toward", "clamp_directions", "DIRECTION_SAMPLE_SPACING_M",
           "SCREENING_LENGTH_M"]

#: Spacing of a direction stroke's samples on the head, metres.
DIRECTION_SAMPLE_SPACING_M = 0.004
#: Screening length of the harmonic interpolation, metres.
SCREENING_LENGTH_M = 0.5
#: A sample sets the roots closer than this many mean root spacings (and its nearest root).
CONSTRAINT_RADIUS_SPACINGS = 0.75


def _tangential(v: np.ndarray, normals: np.ndarray) -> np.ndarray:
    return v - np.sum(v * normals, axis=-1, keepdims=True) * normals


@dataclass(frozen=True, eq=False)
class DirectionSamples:
    """Samples of the direction strokes on the head.

    Attributes
    ----------
    positions_m : (K, 3) ndarray
        On the head surface, metres.
    tangents : (K, 3) ndarray
        Unit tangent of the stroke there, in the scalp's tangent plane.
    tilt_rad : (K,) ndarray
        The stroke's tilt from the normal.
    stroke_index : (K,) int ndarray
        Which stroke each sample came from.
    """

    positions_m: np.ndarray
    tangents: np.ndarray
    tilt_rad: np.ndarray
    stroke_index: np.ndarray

    @property
    def vectors(self) -> np.ndarray:
        """(K, 3) tilt vectors ``theta t``."""
        return self.tilt_rad[:, None] * self.tangents


def direction_samples(head, strokes) -> DirectionSamples:
    """Samples of direction strokes projected onto the head along their view.

    Raises
    ------
    StrokeError
        A stroke that leaves the head (named, with the point in its view's metres), or one
        shorter than 5 mm on the head.
    """
    mesh = head.mesh
    pos, tan, tilt, idx = [], [], [], []
    for i, st in enumerate(strokes):
        label = f"direction stroke {i + 1} (id {st.id}, {st.view} view)"
        uv = resample_spacing(np.asarray(st.points, dtype=np.float64), DIRECTION_SAMPLE_SPACING_M / 4)
        pts, faces, hit = project_to_head(head, uv, st.view)
        if not hit.all():
            k = int(np.argmin(hit))
            raise StrokeError(f"{label} leaves the head at (u, v) = ({uv[k, 0]:.3f}, "
                              f"{uv[k, 1]:.3f}) m: draw direction strokes over the head, in the "
                              f"direction the hair leaves the scalp")
        length = check_length(pts, 0.005, f"{label}: draw at least 5 mm to give a direction")
        normals = _normals_at(mesh, faces, pts)
        t = np.gradient(pts, axis=0)
        keep = np.linspace(0, len(pts) - 1, max(2, int(round(length /
                                                           DIRECTION_SAMPLE_SPACING_M)) + 1))
        keep = np.unique(np.round(keep).astype(int))
        p, n, t = pts[keep], normals[keep], _unit(_tangential(t[keep], normals[keep]))
        ok = np.linalg.norm(t, axis=1) > 0.5  # a stroke drawn straight down a normal: no tangent
        p, t = p[ok], t[ok]
        th = np.full(len(p), np.deg2rad(float(st.params["tilt_deg"])))
        pos.append(p), tan.append(t), tilt.append(th), idx.append(np.full(len(p), i))
        if st.view == "side":  # the side view sees one side: mirror it, like the hairline
            mirror = np.array([-1.0, 1.0, 1.0])
            pos.append(p * mirror), tan.append(t * mirror), tilt.append(th)
            idx.append(np.full(len(p), i))
    if not pos:
        return DirectionSamples(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0),
                                np.zeros(0, dtype=int))
    return DirectionSamples(np.concatenate(pos), np.concatenate(tan), np.concatenate(tilt),
                            np.concatenate(idx))


def default_vectors(normals: np.ndarray, flows: np.ndarray, tilt_rad: float) -> np.ndarray:
    """The default field: ``tilt_rad`` toward ``flows`` projected on the tangent planes (zero
    where the flow is along the normal)."""
    n = np.asarray(normals, dtype=np.float64)
    return tilt_rad * _unit(_tangential(np.asarray(flows, dtype=np.float64), n))


def tilt_toward(normals: np.ndarray, vectors: np.ndarray, min_tilt_rad: float = 0.0) -> np.ndarray:
    """Clamp directions: the normals tilted by ``|v|`` toward ``v`` (its tangential part), at
    least ``min_tilt_rad`` where ``v`` gives a direction."""
    n = np.asarray(normals, dtype=np.float64)
    v = _tangential(np.asarray(vectors, dtype=np.float64), n)
    theta = np.linalg.norm(v, axis=1)
    has = theta > 1e-9
    theta = np.where(has, np.maximum(theta, min_tilt_rad), 0.0)
    d = np.cos(theta)[:, None] * n + np.sin(theta)[:, None] * _unit(v)
    return _unit(d)


def _laplacian(n: int, triangles: np.ndarray):
    tri = np.asarray(triangles, dtype=np.int64)
    e = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    e = np.unique(np.sort(e, axis=1), axis=0)
    w = np.ones(len(e))
    A = coo_matrix((np.r_[w, w], (np.r_[e[:, 0], e[:, 1]], np.r_[e[:, 1], e[:, 0]])),
                   shape=(n, n)).tocsr()
    return diags(np.asarray(A.sum(axis=1)).ravel()) - A


def direction_field(roots, samples: DirectionSamples, defaults: np.ndarray) -> np.ndarray:
    """The tilt-vector field over the roots set by direction-stroke samples.

    Parameters
    ----------
    roots : Roots
        Positions, normals, triangulation and mean spacing.
    samples : DirectionSamples
    defaults : (G, 3) ndarray
        The default field (:func:`default_vectors`), the screening target.

    Returns
    -------
    (G, 3) ndarray
        Tangent tilt vectors: at the roots near a sample (CONSTRAINT_RADIUS_SPACINGS, and each
        sample's nearest root), the samples' mean direction at their mean tilt; elsewhere
        harmonic over the root triangulation.

    Raises
    ------
    StrokeError
        No sample is near a root (the strokes are on the head but off the scalp).
    """
    P = roots.positions_m
    G = len(P)
    if len(samples.positions_m) == 0:
        return np.array(defaults, dtype=np.float64)
    tree = cKDTree(P)
    radius = CONSTRAINT_RADIUS_SPACINGS * roots.mean_spacing_m
    d, nearest = tree.query(samples.positions_m)
    pairs = [(k, int(g)) for k, near in enumerate(tree.query_ball_point(samples.positions_m,
                                                                        radius))
             for g in near]
    pairs += [(k, int(g)) for k, (dk, g) in enumerate(zip(d, nearest))
              if dk < roots.mean_spacing_m]  # a sample between roots still sets one
    if not pairs:
        raise StrokeError("the direction strokes do not pass over the scalp (no hair root "
                          "within one root spacing of them): draw them inside the hairline")
    pairs = np.unique(np.array(pairs), axis=0)
    k, j = pairs[:, 0], pairs[:, 1]
    fixed = np.zeros(G, dtype=bool)
    fixed[j] = True
    # each set root: the mean direction of its samples, made tangent, at their mean tilt
    direction = np.zeros((G, 3))
    np.add.at(direction, j, samples.tangents[k])
    tilt = np.zeros(G)
    np.add.at(tilt, j, samples.tilt_rad[k])
    count = np.bincount(j, minlength=G)
    target = np.zeros((G, 3))
    target[fixed] = (tilt[fixed] / count[fixed])[:, None] * _unit(
        _tangential(direction[fixed], roots.normals[fixed]))
    L = _laplacian(G, roots.triangles)
    mu = (roots.mean_spacing_m / SCREENING_LENGTH_M) ** 2
    free = ~fixed
    out = np.array(defaults, dtype=np.float64)
    out[fixed] = target[fixed]
    if np.any(free):
        M = (L + mu * diags(np.ones(G))).tocsr()
        A = M[free][:, free].tocsc()
        rhs = mu * np.asarray(defaults)[free] - M[free][:, fixed] @ target[fixed]
        sol = spsolve(A, rhs)
        out[free] = np.asarray(sol).reshape(-1, 3)
    return _tangential(out, roots.normals)


def field_at(root_positions_m: np.ndarray, root_vectors: np.ndarray, points_m: np.ndarray,
             normals: np.ndarray, k: int = 4) -> np.ndarray:
    """The field at other points of the scalp (example roots): inverse-distance blend of the
    ``k`` nearest roots' vectors, made tangent at each point."""
    k = min(k, len(root_positions_m))
    d, j = cKDTree(root_positions_m).query(points_m, k=k)
    d, j = np.atleast_2d(d).reshape(len(points_m), k), np.atleast_2d(j).reshape(len(points_m), k)
    w = 1.0 / np.maximum(d, 1e-6) ** 2
    w /= w.sum(axis=1, keepdims=True)
    v = np.einsum("nk,nkd->nd", w, root_vectors[j])
    return _tangential(v, np.asarray(normals, dtype=np.float64))


def clamp_directions(head, roots, example_roots_m: np.ndarray, example_normals: np.ndarray,
                     example_flows: np.ndarray, weights: np.ndarray, *, tilt_rad: float,
                     min_tilt_rad: float = 0.0, direction_strokes=(), partings=None) -> tuple:
    """Clamp directions of the guides and the examples (unit, (G, 3) and (E, 3)).

    Parameters
    ----------
    head : Head
    roots : Roots
        The guide roots.
    example_roots_m, example_normals, example_flows : (E, 3) ndarrays
        The examples' roots, scalp normals there, and drawn directions (their strokes' first
        few millimetres, on the sagittal plane).
    weights : (G, E) ndarray
        The examples' interpolation weights at the guide roots (Section 3.4).
    tilt_rad : float
        ``Settings.root_tilt_deg``: the default tilt toward the drawn flow.
    min_tilt_rad : float
        Smallest tilt where the field gives a direction (the shape model's).
    direction_strokes : sequence of Stroke
        The project's direction strokes; when there are any they set the field.
    partings : Partings or None
        Turn the directions near them away from their lines.

    Raises
    ------
    StrokeError
        A direction stroke off the head or the scalp.
    """
    tilt_rad = max(float(tilt_rad), float(min_tilt_rad))
    g_vec = default_vectors(roots.normals, np.asarray(weights) @ np.asarray(example_flows),
                            tilt_rad)
    e_vec = default_vectors(example_normals, example_flows, tilt_rad)
    if len(direction_strokes):
        g_vec = direction_field(roots, direction_samples(head, direction_strokes), g_vec)
        e_vec = field_at(roots.positions_m, g_vec, example_roots_m, example_normals)
    g_dirs = tilt_toward(roots.normals, g_vec, min_tilt_rad)
    e_dirs = tilt_toward(example_normals, e_vec, min_tilt_rad)
    if partings:
        g_dirs = partings.tilt(roots.positions_m, roots.normals, g_dirs)
        e_dirs = partings.tilt(example_roots_m, example_normals, e_dirs)
    return g_dirs, e_dirs
