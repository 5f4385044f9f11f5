"""Example strands: a strand stroke drawn on the side view -> a rooted, physically solved strand.

Paper Sections 2 and 3.4: each example must start on the scalp; its root is the first point of
the stroke projected on the head along the view direction (the visible, -X side), clamped along
the surface normal there; its parameters are inferred from the stroke (``photohair.sketch``), and
its 3-D strand is solved with the head as an obstacle (the live preview the app shows).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from photohair.errors import StrokeError
from photohair.head import project_to_mesh
from photohair.sketch import infer_strand
from photohair.strand import SignedDistanceObstacle, StrandParams, helix_points, solve_statics
from photohair.strand.params import clip_profile

#: How far (m) a stroke's first point may project from the scalp and still count as on it:
#: about one triangle of the bundled head, so a root drawn on the hairline is accepted.
ROOT_SCALP_TOLERANCE_M = 0.008


@dataclass(frozen=True, eq=False)
class ExampleStrand:
    """One example strand drawn by the user.

    Attributes
    ----------
    stroke_id : str
        Id of the project stroke it came from.
    params : StrandParams
        Inferred parameters (Section 2).
    report : object
        The sketch inference report (``photohair.sketch.SketchReport``; ``to_dict()``).
    root_m, normal : (3,) ndarray
        Root on the scalp (metres) and the unit clamp direction there: the surface normal
        (in a full build, tilted toward the drawn flow by ``Settings.root_tilt_deg``).
    face_id : int
        Head triangle holding the root.
    points_m : (n, 3) ndarray
        The strand solved on the head (with collisions), metres, root first.
    """

    stroke_id: str
    params: StrandParams
    report: object
    root_m: np.ndarray
    normal: np.ndarray
    face_id: int
    points_m: np.ndarray

    @property
    def root_uv(self) -> np.ndarray:
        """(2,) the root in side-view coordinates (u, v) = (z, y)."""
        return np.array([self.root_m[2], self.root_m[1]])


def _face_normal_at(mesh, face_id: int, point: np.ndarray) -> np.ndarray:
    """Unit normal at a point of a face: barycentric blend of the vertex normals."""
    tri = mesh.vertices[mesh.faces[face_id]]
    import trimesh

    bary = trimesh.triangles.points_to_barycentric(tri[None], point[None])[0]
    n = bary @ mesh.vertex_normals[mesh.faces[face_id]]
    norm = np.linalg.norm(n)
    return n / norm if norm > 0 else np.asarray(mesh.face_normals[face_id])


def _placed(exc, point_uv, nearest_uv):
    """An error that says where (side-view metres): the app and the photo tools show these
    places in photo pixels (``point_uv``: the bad point, ``nearest_uv``: the nearest valid one)."""
    exc.point_uv = tuple(float(c) for c in point_uv)
    exc.nearest_uv = None if nearest_uv is None else tuple(float(c) for c in nearest_uv)
    return exc


def nearest_scalp_uv(mesh, scalp, point_uv) -> np.ndarray | None:
    """The side-view point nearest ``point_uv`` where a stroke may start: a scalp triangle seen
    from the side-view camera (on the camera's side, x <= 0)."""
    ids = np.asarray(scalp.face_ids)
    c = mesh.triangles_center[ids]
    seen = c[:, 0] <= 0.0
    if seen.any():
        c = c[seen]
    if len(c) == 0:
        return None
    uv = c[:, [2, 1]]
    return uv[int(np.argmin(np.linalg.norm(uv - np.asarray(point_uv, float), axis=1)))]


def locate_root(head, scalp, points_uv: np.ndarray, label: str = "strand stroke"):
    """Root of a stroke on the scalp: (root (3,), normal (3,), face id).

    Raises
    ------
    StrokeError
        The stroke does not start over the head, or starts outside the scalp.
    """
    uv = np.asarray(points_uv, dtype=np.float64)
    if uv.ndim != 2 or uv.shape[1] != 2 or len(uv) == 0 or not np.all(np.isfinite(uv[0])):
        raise StrokeError(f"{label}: expected (n, 2) finite side-view points, got shape "
                          f"{uv.shape}")
    pts, faces, hit = project_to_mesh(head, uv[:1], side=-1)
    mesh = head.mesh
    if not hit[0]:
        raise _placed(StrokeError(
            f"{label} starts at (u, v) = ({uv[0, 0]:.3f}, {uv[0, 1]:.3f}) m, which is not over "
            f"the head: start the stroke on the scalp"), uv[0], nearest_scalp_uv(mesh, scalp, uv[0]))
    root, face = pts[0], int(faces[0])
    if not scalp.face_mask[face]:
        # accept a root just outside (on the hairline) and move it onto the nearest scalp face
        centres = mesh.triangles_center[scalp.face_ids]
        d = np.linalg.norm(centres - root, axis=1)
        j = int(np.argmin(d))
        if d[j] > ROOT_SCALP_TOLERANCE_M + 0.5 * np.sqrt(mesh.area_faces[scalp.face_ids[j]]):
            raise _placed(StrokeError(
                f"{label} starts outside the scalp (at (u, v) = ({uv[0, 0]:.3f}, "
                f"{uv[0, 1]:.3f}) m, {100 * d[j]:.1f} cm from it): start strands inside the "
                f"hairline"), uv[0], nearest_scalp_uv(mesh, scalp, uv[0]))
        face = int(scalp.face_ids[j])
        import trimesh

        root = trimesh.triangles.closest_point(mesh.triangles[[face]], root[None])[0]
    return root, _face_normal_at(mesh, face, root), face


def apply_overrides(params: StrandParams, overrides: dict | None) -> StrandParams:
    """Parameters after the user's sliders (StrandParams fields).  With a rest-curvature
    profile (the shape model) the curl slider, ``curvature_per_m``, scales the profile's
    deviation from straight by new / inferred kappa0 (adds the new kappa0 to a straight one);
    stiffness and length act as on the paper's strand.

    Raises ParameterError (a ValueError) for a bad value or field."""
    if not overrides:
        return params
    changes = dict(overrides)
    if params.rest_curvature is not None and "curvature_per_m" in changes:
        changes["rest_curvature"] = clip_profile(
            scale_curl(params.rest_curvature, params.curvature_per_m,
                       float(changes["curvature_per_m"])))
    return params.replace(**changes)


def scale_curl(profile, kappa_old: float, kappa_new: float) -> np.ndarray:
    """A curvature profile (N, 3) with its deviation from straight scaled by the curl slider:
    times kappa_new / kappa_old, or plus (0, kappa_new, 0) when it was read straight."""
    prof = np.array(profile, dtype=np.float64)
    if kappa_old > 0:
        return prof * (kappa_new / kappa_old)
    return prof + np.array([0.0, kappa_new, 0.0])


def head_obstacle(head, offset_m=0.002) -> SignedDistanceObstacle:
    """The head's distance field as a strand obstacle with a hull offset (m, scalar or (S,))."""
    return SignedDistanceObstacle.from_field(head.distance_field, offset_m=offset_m)


def solve_example(head, scalp, points_uv, *, stroke_id: str = "", elements: int | None = None,
                  overrides: dict | None = None, offset_m: float = 0.005,
                  extra_obstacles=(), model: str = "paper") -> ExampleStrand:
    """One strand stroke -> its inferred parameters and solved 3-D strand on the head.

    Parameters
    ----------
    head : photohair.head.Head
    scalp : photohair.head.Scalp
    points_uv : (n, 2) array
        The stroke, side-view metres, root first.
    stroke_id : str
        Carried into the result.
    elements : int, optional
        Super-helix elements.
    overrides : dict, optional
        StrandParams fields set by the user after the inference (the app's sliders), e.g.
        ``{"curvature_per_m": 40.0}``.
    offset_m : float
        Hull offset of the preview (the full build uses the layer of the root's height).
    extra_obstacles : sequence
        More obstacles, e.g. the face sphere.
    model : str
        ``Settings.strand_model``: "paper" (its default) or "shape"
        (photohair.sketch.infer_strand).
    """
    root, normal, face = locate_root(head, scalp, points_uv)
    obstacles = (head_obstacle(head, offset_m), *extra_obstacles)
    inference = infer_strand(points_uv, root_direction=normal, root_m=root,
                             obstacles=obstacles, elements=elements, model=model)
    params = inference.params
    if overrides:
        # the user's sliders: solve again, in the inference's frame (same clamp, same curl side)
        params = apply_overrides(params, overrides)
        res = solve_statics(params, root[None], normal[None],
                            inference.report.curl_normal[None], elements=elements,
                            obstacles=obstacles)
        pts = helix_points(res, per_element=2)[0]
    else:  # the strand the inference matched is the one to show
        pts = inference.dense_points_m
    return ExampleStrand(stroke_id=stroke_id, params=params, report=inference.report,
                         root_m=root, normal=normal, face_id=face, points_m=pts)
