"""Partings: a line drawn on the scalp that the hair falls away from (issue 16; the paper's future work).

The paper (Section 6) leaves "hair styles with some partings" to future work.  A parting stroke,
drawn on the top or the side view, is projected onto the head along the view direction and must
lie on the scalp.  It then does three things:

1. **Clamp directions.**  A root at distance ``d`` from the parting gets its clamp direction
   turned (spherical interpolation, weight ``w(d)``) toward the parting's own direction there:
   tilted ``angle_deg`` from the scalp normal *away from the line*, across it.  ``w`` is 1 up to
   the bare strip (``gap_m``) and falls smoothly (smoothstep) to 0 at ``falloff_m``, so roots on
   either side lean apart and the parting fades into the rest of the style.
2. **No blending across it.**  A render strand is the blend of the three guides of its root
   triangle (:func:`photohair.style.strands.interpolate_strands`); a guide on the other side of
   the parting is dropped from the blend (:meth:`Partings.split_weights`), so no strand rises
   from an average of both sides to cover the line.
3. **A line of scalp.**  No render strand is rooted closer than ``gap_m`` to the line, so the
   renders show a strip of bare scalp ``2 gap_m`` wide.

Distances are Euclidean to the parting polyline (on a head of radius ~9 cm this is within 1 %
of the distance on the surface over the few centimetres a parting acts on).  Which side a point
is on: the sign of its offset along the binormal ``b = n x t`` (scalp normal ``n``, tangent
``t`` of the line) at its closest point on the line.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from photohair.errors import StrokeError
from photohair.polyline import resample_spacing
from photohair.head.views import project_to_head

__all__ = ["PartingLine", "Partings", "parting_lines", "slerp", "PARTING_SAMPLE_SPACING_M",
           "PARTING_SCALP_TOLERANCE_M"]

#: Spacing of a parting's samples along the head, metres.
PARTING_SAMPLE_SPACING_M = 0.002
#: How far (m) a parting's point may be from the scalp's triangles and still count as on it
#: (about one triangle of the bundled head, as for a strand's root).
PARTING_SCALP_TOLERANCE_M = 0.008
#: Points handled per block in the nearest-point search (memory: block x segments x 3 floats).
_BLOCK = 4096


def _smoothstep(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.where(n > 1e-12, v / np.maximum(n, 1e-12), 0.0)


def slerp(a: np.ndarray, b: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Spherical interpolation of unit vectors ``a`` -> ``b`` (n, 3) by weights ``w`` (n,)."""
    dot = np.clip(np.sum(a * b, axis=1), -1.0, 1.0)
    omega = np.arccos(dot)
    s = np.sin(omega)
    small = s < 1e-6
    wa = np.where(small, 1.0 - w, np.sin((1.0 - w) * omega) / np.where(small, 1.0, s))
    wb = np.where(small, w, np.sin(w * omega) / np.where(small, 1.0, s))
    return _unit(wa[:, None] * a + wb[:, None] * b)


@dataclass(frozen=True, eq=False)
class PartingLine:
    """One parting on the head.

    Attributes
    ----------
    stroke_id : str
    points_m : (n, 3) ndarray
        The parting on the head surface, about PARTING_SAMPLE_SPACING_M apart, metres.
    normals : (n, 3) ndarray
        Unit scalp normals there.
    angle_rad : float
        Tilt of the roots at the line away from it, from the scalp normal.
    falloff_m : float
        Distance at which the parting stops acting on clamp directions.
    gap_m : float
        Half-width of the bare strip along the line.
    """

    stroke_id: str
    points_m: np.ndarray
    normals: np.ndarray
    angle_rad: float
    falloff_m: float
    gap_m: float

    def nearest(self, points: np.ndarray) -> tuple:
        """Closest point of the line to each of ``points`` (n, 3).

        Returns
        -------
        distance : (n,) metres
        side : (n,) float, +1 or -1 (the sign along the binormal ``n x t`` there)
        across : (n, 3) unit binormal there times ``side``: the direction away from the line
        """
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        a, b = self.points_m[:-1], self.points_m[1:]
        ab = b - a
        ab2 = np.maximum(np.sum(ab * ab, axis=1), 1e-18)
        seg_t = _unit(ab)
        seg_n = _unit(self.normals[:-1] + self.normals[1:])
        seg_b = _unit(np.cross(seg_n, seg_t))
        dist = np.empty(len(p))
        side = np.empty(len(p))
        across = np.empty((len(p), 3))
        for s in range(0, len(p), _BLOCK):
            q = p[s:s + _BLOCK]
            t = np.clip(np.einsum("nsk,sk->ns", q[:, None, :] - a[None], ab) / ab2, 0.0, 1.0)
            c = a[None] + t[..., None] * ab[None]
            d2 = np.sum((q[:, None, :] - c) ** 2, axis=2)
            j = np.argmin(d2, axis=1)
            rows = np.arange(len(q))
            off = q - c[rows, j]
            dist[s:s + _BLOCK] = np.sqrt(d2[rows, j])
            sg = np.sign(np.einsum("nk,nk->n", off, seg_b[j]))
            sg[sg == 0] = 1.0
            side[s:s + _BLOCK] = sg
            across[s:s + _BLOCK] = sg[:, None] * seg_b[j]
        return dist, side, across

    def weight(self, distance: np.ndarray) -> np.ndarray:
        """How strongly the parting sets a clamp direction at ``distance`` (m): 1 up to the
        bare strip, smoothly down to 0 at ``falloff_m``."""
        span = max(self.falloff_m - self.gap_m, 1e-9)
        return 1.0 - _smoothstep((np.asarray(distance) - self.gap_m) / span)


@dataclass(frozen=True, eq=False)
class Partings:
    """The partings of a project, applied together."""

    lines: tuple = ()

    def __bool__(self) -> bool:
        return bool(self.lines)

    def tilt(self, positions_m: np.ndarray, normals: np.ndarray,
             directions: np.ndarray) -> np.ndarray:
        """Clamp directions (n, 3) turned away from the partings near each root.

        Each line turns a direction toward its own (tilted ``angle_rad`` from the normal, across
        the line, away from it) by its weight at the root's distance; lines act in drawing
        order.
        """
        d = np.array(directions, dtype=np.float64)
        n = np.asarray(normals, dtype=np.float64)
        for line in self.lines:
            dist, _, across = line.nearest(positions_m)
            w = line.weight(dist)
            near = w > 0
            if not np.any(near):
                continue
            a = across[near] - np.sum(across[near] * n[near], axis=1, keepdims=True) * n[near]
            a = _unit(a)
            target = _unit(np.cos(line.angle_rad) * n[near] + np.sin(line.angle_rad) * a)
            d[near] = slerp(d[near], target, w[near])
        return d

    def in_gap(self, points_m: np.ndarray) -> np.ndarray:
        """(n,) bool: points in a parting's bare strip (closer than its ``gap_m``)."""
        p = np.asarray(points_m, dtype=np.float64).reshape(-1, 3)
        out = np.zeros(len(p), dtype=bool)
        for line in self.lines:
            dist, _, _ = line.nearest(p)
            out |= dist < line.gap_m
        return out

    def crosses(self, p: np.ndarray, q: np.ndarray) -> np.ndarray:
        """(n,) bool: does the chord ``p`` -> ``q`` (n, 3 each) cross a parting?

        The ends are on opposite sides of a line and the point where the chord passes from one
        side to the other lies on that line (not beyond its ends).
        """
        p = np.asarray(p, dtype=np.float64).reshape(-1, 3)
        q = np.asarray(q, dtype=np.float64).reshape(-1, 3)
        out = np.zeros(len(p), dtype=bool)
        for line in self.lines:
            dp, sp, _ = line.nearest(p)
            dq, sq, _ = line.nearest(q)
            cand = sp != sq
            if not np.any(cand):
                continue
            s = dp[cand] / np.maximum(dp[cand] + dq[cand], 1e-12)
            x = p[cand] + s[:, None] * (q[cand] - p[cand])
            dx, _, _ = line.nearest(x)
            chord = np.linalg.norm(q[cand] - p[cand], axis=1)
            idx = np.flatnonzero(cand)
            out[idx] |= dx < np.maximum(0.002, 0.25 * chord)
        return out

    def split_weights(self, roots_m: np.ndarray, vertex_roots_m: np.ndarray,
                      weights: np.ndarray) -> tuple:
        """Blend weights of render strands with the guides across a parting removed.

        Parameters
        ----------
        roots_m : (N, 3) render-strand roots
        vertex_roots_m : (N, 3, 3) roots of the three guides each strand blends
        weights : (N, 3) barycentric weights

        Returns
        -------
        weights : (N, 3) ndarray
            Renormalised over the guides on the strand's side.
        keep : (N,) bool ndarray
            False for strands in a bare strip, or with no guide on their side.
        """
        w = np.array(weights, dtype=np.float64)
        roots = np.asarray(roots_m, dtype=np.float64).reshape(-1, 3)
        verts = np.asarray(vertex_roots_m, dtype=np.float64).reshape(-1, 3, 3)
        keep = np.ones(len(w), dtype=bool)
        # only a strand whose root is nearer a line than its farthest guide (plus the crossing
        # test's tolerance, see crosses) can blend across it
        reach = 1.25 * np.linalg.norm(verts - roots[:, None], axis=2).max(axis=1) + 0.002
        for line in self.lines:
            d, _, _ = line.nearest(roots)
            keep &= d >= line.gap_m
            near = np.flatnonzero(d < reach)
            if len(near):
                cut = Partings((line,)).crosses(np.repeat(roots[near], 3, axis=0),
                                                verts[near].reshape(-1, 3)).reshape(-1, 3)
                w[near] = np.where(cut, 0.0, w[near])
        total = w.sum(axis=1)
        keep &= total > 1e-9
        w[keep] /= total[keep, None]
        return w, keep


def check_length(points_m: np.ndarray, min_m: float, what: str) -> float:
    """The length (m) of a stroke lifted onto the head; StrokeError saying ``what`` (and the
    length) when it is shorter than ``min_m``."""
    length = float(np.linalg.norm(np.diff(points_m, axis=0), axis=1).sum())
    if length < min_m:
        raise StrokeError(f"{what}; it is {1000 * length:.1f} mm long on the head")
    return length


def _vertex_normals_at(mesh, faces: np.ndarray, points: np.ndarray) -> np.ndarray:
    import trimesh

    bary = trimesh.triangles.points_to_barycentric(mesh.triangles[faces], points)
    n = np.einsum("ni,nij->nj", bary, mesh.vertex_normals[mesh.faces[faces]])
    return _unit(n)


def parting_lines(head, scalp, strokes) -> Partings:
    """The partings of parting strokes, on the head.

    Parameters
    ----------
    head : Head
    scalp : Scalp
    strokes : sequence of Stroke
        Kind ``"parting"``, drawn on the side or top view.

    Raises
    ------
    StrokeError
        A parting that leaves the head or the scalp (the message names the stroke and where,
        in its view's metres), or one shorter than 1 cm on the head.
    """
    mesh = head.mesh
    lines = []
    scalp_centres = mesh.triangles_center[scalp.face_ids]
    for i, st in enumerate(strokes):
        label = f"parting stroke {i + 1} (id {st.id}, {st.view} view)"
        uv = resample_spacing(np.asarray(st.points, dtype=np.float64), PARTING_SAMPLE_SPACING_M / 2)
        pts, faces, hit = project_to_head(head, uv, st.view)
        off = np.zeros(len(uv), dtype=bool)  # on the head but away from the scalp
        far_m = np.zeros(len(uv))
        out = hit & ~scalp.face_mask[np.where(hit, faces, 0)]
        if np.any(out):
            from scipy.spatial import cKDTree

            far_m[out], _ = cKDTree(scalp_centres).query(pts[out])
            off[out] = far_m[out] > PARTING_SCALP_TOLERANCE_M
        bad = ~hit | off
        if np.any(bad):  # the first place along the stroke where it goes wrong
            k = int(np.argmax(bad))
            where = f"(u, v) = ({uv[k, 0]:.3f}, {uv[k, 1]:.3f}) m"
            if not hit[k]:
                raise StrokeError(f"{label} leaves the head at {where}: draw the parting on "
                                  f"the scalp")
            raise StrokeError(f"{label} leaves the scalp at {where}, {100 * far_m[k]:.1f} cm "
                              f"from it: draw partings inside the hairline")
        check_length(pts, 0.01, f"{label}: a parting needs at least 1 cm")
        normals = _vertex_normals_at(mesh, faces, pts)
        line_pts = resample_spacing(pts, PARTING_SAMPLE_SPACING_M)
        # normals at the resampled points: those of the nearest projected sample
        near = np.argmin(np.linalg.norm(line_pts[:, None] - pts[None], axis=2), axis=1)
        p = st.params
        lines.append(PartingLine(stroke_id=st.id, points_m=line_pts, normals=normals[near],
                                 angle_rad=float(np.deg2rad(p["angle_deg"])),
                                 falloff_m=float(p["falloff_m"]), gap_m=float(p["gap_m"])))
    return Partings(tuple(lines))

