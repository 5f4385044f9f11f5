"""Render-vs-photo comparison (paper Section 4, "visual validation of the resulting model";
issue 6, part 5).

:func:`render_for_photo` renders a :class:`~photohair.style.Hairstyle` from the orthographic
camera of the photo's registration at the photo's resolution, so that the render lies on the
photograph pixel for pixel.  :func:`compare_to_photo` then measures, inside the hair region, how
close the two are with the metrics of :mod:`photohair.validate.metrics`: silhouette IoU and
boundary F-score (photo hair mask vs render hair mask), orientation agreement (structure-tensor
fields of both images, same estimator, over their common mask), CIEDE2000 between the median hair
colours, the chamfer distance between the traced strand strokes and the projected strands, and
SSIM in the hair's bounding box (reference only: it rewards blur on hair).  The result, a frozen
:class:`Comparison`, carries every number and the images the report shows.

Coordinates: side-view strokes are ``(u, v) = (z, y)`` metres, photo pixels are OpenCV pixels
(x right, y down, centres at integers), mapped by a ``Registration`` (docs/conventions.md).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np
from skimage.color import deltaE_ciede2000

from photohair.errors import PhotoError, ReportError
from photohair.photo.hairmask import hair_mask
from photohair.photo.orientation import orientation_field
from photohair.validate.metrics import (BoundaryScore, _median_lab, boundary_f_score, chamfer_distance_px,
                                        orientation_agreement_deg, silhouette_iou, ssim_in_bbox)

__all__ = ["Comparison", "compare_to_photo", "render_for_photo", "coverage_widths_m", "scalp_cap_mesh",
           "REAL_HEAD_FIBRES",
           "composite_over", "project_strands_px"]

#: Orientation estimator of the comparison, and its smoothing (px): on synthetic strands of known
#: direction the structure tensor at 3 px is within 3-4 deg of the truth, the 12-filter Gabor
#: bank at 4 px within 6-8 deg (tests/validate/test_metric_checks.py).
ORIENTATION_METHOD = "structure_tensor"
ORIENTATION_SIGMA_PX = 3.0

#: Metric names, definitions and ranges, in the order the report lists them.
METRIC_DEFINITIONS = {
    "silhouette_iou": ("Silhouette IoU", "|P and R| / |P or R| of the photo hair mask P and the render hair mask R",
                       "0..1, 1 is perfect"),
    "boundary_precision": ("Boundary precision", "share of the render's outline pixels within the tolerance of "
                           "the photo hair's outline (closed silhouettes: gaps between strands and flyaways are "
                           "not outline)", "0..1, 1 is perfect"),
    "boundary_recall": ("Boundary recall", "share of the photo hair's outline pixels within the tolerance of the "
                        "render's outline", "0..1, 1 is perfect"),
    "boundary_f_score": ("Boundary F-score", "2PR / (P + R) of the two above", "0..1, 1 is perfect, >= 0.6 at 2 px "
                         "is a good outline"),
    "orientation_deg": ("Orientation agreement", "mean undirected angle between the orientation fields (structure "
                        "tensor, 3 px) of photo and render over their common hair mask (HairStep's HairSale)",
                        "0..90 degrees, 0 is perfect, < 10 is the same flow, 45 is unrelated"),
    "colour_ciede2000": ("Colour difference", "CIEDE2000 between the median CIELAB hair colours of photo and "
                         "render", "0..100, 0 is perfect, <= 3 is hard to tell apart"),
    "chamfer_px": ("Strand chamfer distance", "mean symmetric nearest distance between each traced strand "
                   "stroke and its projected example strand (averaged over strokes)", ">= 0 pixels, 0 is perfect"),
    "ssim": ("SSIM (reference only)", "grey structural similarity in the bounding box of the photo hair mask; "
             "it rewards blur on hair, so a blurry render can score higher than a crisp, plausible one",
             "-1..1, 1 is identical"),
}


@dataclass(frozen=True, eq=False)
class Comparison:
    """Every number of a render-vs-photo comparison and the images the report shows.

    Attributes
    ----------
    silhouette_iou, boundary : float, BoundaryScore
        Photo hair mask vs render hair mask (boundary tolerance in ``boundary.tolerance_px``).
    orientation_deg : float
        Mean undirected angle (degrees, 0..90) between the two orientation fields over
        the common mask; NaN when the masks do not overlap.
    colour_ciede2000 : float
        CIEDE2000 between the median hair colours (NaN when a mask is empty).
    chamfer_px : float
        Mean over traced strokes of the symmetric chamfer distance (pixels) to the matching
        projected strand (or to the closest one when they are not matched one to one);
        NaN without traced strokes.
    chamfer_per_stroke_px : tuple of float
        The per-stroke values behind ``chamfer_px``.
    ssim : float
        SSIM in the photo hair bbox (reference only: it rewards blur).
    photo_mask, render_mask : (H, W) bool
    photo_rgb : (H, W, 3) uint8
    render_rgb : (H, W, 3) uint8
        The render composited over the photo (what SSIM and orientation see).
    photo_angle_rad, render_angle_rad : (H, W) float32
        Orientation fields (NaN outside the hair bbox where they were not computed).
    photo_coherence, render_coherence : (H, W) float32
    common_mask : (H, W) bool
        Where the orientation agreement is measured.
    photo_median_srgb, render_median_srgb : (3,) float
        Median hair colours (sRGB 0..1).
    traced_px, projected_px : tuple of (n, 2) float arrays
        The traced strand strokes and the projected strands, in photo pixels.
    """

    silhouette_iou: float
    boundary: BoundaryScore
    orientation_deg: float
    colour_ciede2000: float
    chamfer_px: float
    chamfer_per_stroke_px: tuple
    ssim: float
    photo_mask: np.ndarray
    render_mask: np.ndarray
    photo_rgb: np.ndarray
    render_rgb: np.ndarray
    photo_angle_rad: np.ndarray
    render_angle_rad: np.ndarray
    photo_coherence: np.ndarray
    render_coherence: np.ndarray
    common_mask: np.ndarray
    photo_median_srgb: np.ndarray
    render_median_srgb: np.ndarray
    traced_px: tuple = field(default=())
    projected_px: tuple = field(default=())

    def metrics(self) -> dict:
        """The numbers as a flat JSON-safe dict (NaN becomes None), keys of ``METRIC_DEFINITIONS``."""
        vals = {
            "silhouette_iou": self.silhouette_iou,
            "boundary_precision": self.boundary.precision,
            "boundary_recall": self.boundary.recall,
            "boundary_f_score": self.boundary.f_score,
            "orientation_deg": self.orientation_deg,
            "colour_ciede2000": self.colour_ciede2000,
            "chamfer_px": self.chamfer_px,
            "ssim": self.ssim,
        }
        return {k: (None if v is None or not np.isfinite(v) else float(v)) for k, v in vals.items()}


def _rgb(image) -> np.ndarray:
    a = image.rgb if hasattr(image, "rgb") else np.asarray(image)
    if a.ndim == 2:
        a = np.repeat(a[:, :, None], 3, axis=2)
    if a.ndim != 3 or a.shape[2] not in (3, 4):
        raise PhotoError(f"photo must be (H, W, 3) RGB, got shape {a.shape}")
    a = a[:, :, :3]
    if a.dtype != np.uint8:
        a = np.clip(np.asarray(a, np.float64) * (255.0 if a.dtype.kind == "f" else 1.0 / 257.0), 0, 255)
        a = np.round(a).astype(np.uint8)
    return a


def composite_over(rgba, background_rgb) -> np.ndarray:
    """Composite a straight-alpha RGBA uint8 image over an RGB uint8 background (same size).

    Returns
    -------
    (H, W, 3) uint8
    """
    rgba = np.asarray(rgba)
    bg = _rgb(background_rgb)
    if rgba.ndim != 3 or rgba.shape[2] != 4 or rgba.shape[:2] != bg.shape[:2]:
        raise PhotoError(f"render RGBA {rgba.shape} does not match the photo {bg.shape}")
    a = rgba[:, :, 3:4].astype(np.float32) / 255.0
    out = rgba[:, :, :3].astype(np.float32) * a + bg.astype(np.float32) * (1.0 - a)
    return np.clip(np.round(out), 0, 255).astype(np.uint8)


def project_strands_px(strands_m, registration, width_px: int, height_px: int) -> list:
    """Project 3D strands (metres) or side-view polylines onto the photo, pixels.

    Parameters
    ----------
    strands_m : (S, n, 3) array, or a sequence of (n, 3) or (n, 2) arrays
        3D strands are projected with the registered orthographic camera (its yaw included);
        2D ones are side-view ``(u, v)`` already (sagittal points).
    registration : Registration
    width_px, height_px : int
        The photo's size.

    Returns
    -------
    list of (n, 2) float64 arrays
    """
    out = []
    for s in (list(strands_m) if not isinstance(strands_m, np.ndarray) or strands_m.ndim == 3 else [strands_m]):
        s = np.asarray(s, dtype=np.float64)
        if s.ndim != 2 or s.shape[1] not in (2, 3) or len(s) == 0:
            raise ReportError(f"a strand must be (n, 3) or (n, 2) points, got shape {s.shape}")
        if s.shape[1] == 3 and getattr(registration, "yaw_rad", 0.0) != 0.0:
            px = registration.project(s)
        else:  # a profile keeps only (z, y)
            px = registration.to_pixels(s[:, [2, 1]] if s.shape[1] == 3 else s)
        out.append(np.asarray(px, dtype=np.float64).reshape(-1, 2))
    return out


#: Fibres on a real head of hair (about 100,000 to 150,000): what a comparison render stands for.
REAL_HEAD_FIBRES = 100_000
#: Widest ribbon a comparison render draws per strand (m): above it strands read as cards.
MAX_COVERAGE_WIDTH_M = 0.004


def coverage_widths_m(fibre_width_m, n_strands: int, fibres: int = REAL_HEAD_FIBRES) -> np.ndarray:
    """Ribbon widths that give ``n_strands`` render strands the coverage of ``fibres`` fibres.

    Where strands lie at random, the share of a region they hide is ``1 - exp(-N w / L)`` (N
    strands of width w over a length L across them), so N render strands cover like F fibres of
    width w_f when ``N w = F w_f``: each render strand is drawn ``F / N`` fibres wide (never
    thinner than one fibre, at most ``MAX_COVERAGE_WIDTH_M``).  This makes the comparison
    independent of the number of render strands.
    """
    w = np.asarray(fibre_width_m, dtype=np.float64)
    if n_strands <= 0:
        return w
    return np.clip(w * max(1.0, fibres / n_strands), w, MAX_COVERAGE_WIDTH_M)


#: How far the scalp cap of a comparison render stands off the head (m): clear of its depth.
CAP_OFFSET_M = 0.001


def scalp_cap_mesh(head_mesh, scalp, offset_m: float = CAP_OFFSET_M):
    """The scalp's inner triangles, ``offset_m`` off the head along the vertex normals.

    A real head of hair hides its scalp: some 150 fibres per square centimetre leave their roots
    in every direction and lie over each other, so no skin shows between them, seen from any
    side.  A few thousand render strands, each drawn as wide as the fibres it stands for, still
    leave gaps where they diverge (the crown's whorl, the parting).  A comparison render draws
    this cap in the hair's colour under them (as real-time hair paints the scalp).  It holds
    ``T_int``, the triangles inside the hairline (not those it crosses), so it never reaches
    past the hairline.

    Returns
    -------
    trimesh.Trimesh or None
        None when the scalp has no inner triangle.
    """
    import trimesh

    faces = np.asarray(head_mesh.faces)
    inner = np.asarray(scalp.face_mask, bool).copy()
    inner[np.asarray(scalp.boundary_face_ids, np.int64)] = False
    if not inner.any():
        return None
    v = np.asarray(head_mesh.vertices, np.float64) + offset_m * np.asarray(head_mesh.vertex_normals, np.float64)
    return trimesh.Trimesh(v, faces[inner], process=False)


def render_for_photo(hairstyle, head, registration, width: int, height: int, *, colour=None,
                     fibres: int | None = REAL_HEAD_FIBRES, scalp_cap: bool = True, **render_kwargs):
    """Render a hairstyle from the registered photo camera at the photo's resolution.

    Parameters
    ----------
    hairstyle : Hairstyle
        Needs ``strands_m`` (S, n, 3) metres (falls back on ``guides_m`` when it has no render
        strands) and optionally ``strand_widths_m``.
    head : Head, trimesh.Trimesh or None
        Drawn as an occluder (hair behind it leaves the mask); with it, the hairstyle's body
        (``hairstyle.body``, photohair.head.body) too, which is not hair either.
    registration : Registration
        Head -> photo pixels: the render is seen from its camera, yaw included.
    width, height : int
        Photo size in pixels.
    colour : photohair.render.HairColour or photohair.photo.HairColour, optional
        Hair colour; a photo ``HairColour`` (shadow/base/highlight) is converted.
    fibres : int or None
        The number of fibres the render stands for (a real head: ``REAL_HEAD_FIBRES``): each
        strand is widened by :func:`coverage_widths_m`, so that the silhouette and the hair's
        opacity do not depend on how many render strands were built.  None draws the
        strands at their own width (see-through with a few thousand strands).
    scalp_cap : bool
        Draw the hairstyle's scalp under the hair, in its colour (:func:`scalp_cap_mesh`), as
        the dense roots of a real head of hair hide it (with ``fibres``; needs
        ``hairstyle.scalp`` and a head mesh).
    **render_kwargs
        Passed to :func:`photohair.render.render_hair`.

    Returns
    -------
    RenderResult
    """
    from photohair.render import HairColour as RenderColour
    from photohair.render import RegisteredCamera, render_hair

    strands = np.asarray(getattr(hairstyle, "strands_m", None) if getattr(hairstyle, "strands_m", None) is not None
                         else hairstyle.guides_m, dtype=np.float64)
    if strands.ndim != 3 or strands.shape[0] == 0:
        strands = np.asarray(hairstyle.guides_m, dtype=np.float64)
    cam = RegisteredCamera.from_registration(registration, int(width), int(height))
    if colour is not None and not isinstance(colour, RenderColour):
        colour = RenderColour(tuple(colour.base), tuple(colour.highlight), tuple(colour.shadow))
    widths = getattr(hairstyle, "strand_widths_m", None)
    kw = dict(render_kwargs)
    if widths is not None and "widths_m" not in kw and len(np.shape(widths)) and len(widths) == len(strands):
        kw["widths_m"] = widths
    if fibres:
        kw["widths_m"] = coverage_widths_m(kw.get("widths_m", 8e-5), len(strands), fibres)
    mesh = getattr(head, "mesh", head)
    scalp = getattr(hairstyle, "scalp", None)
    scalp_mesh = getattr(getattr(hairstyle, "head", None), "mesh", None) or mesh
    if (scalp_cap and fibres and scalp is not None and scalp_mesh is not None and "scalp_cap" not in kw
            and len(np.asarray(scalp.face_mask)) == len(scalp_mesh.faces)):
        kw["scalp_cap"] = scalp_cap_mesh(scalp_mesh, scalp)
    body = getattr(hairstyle, "body", None)
    if body is not None and "body" not in kw:
        kw["body"] = body.mesh()
    return render_hair(strands, cam, head=mesh, colour=colour, **kw)


def _bbox(mask: np.ndarray, pad: int):
    ys, xs = np.nonzero(mask)
    h, w = mask.shape
    return (max(int(xs.min()) - pad, 0), max(int(ys.min()) - pad, 0),
            min(int(xs.max()) + pad + 1, w), min(int(ys.max()) + pad + 1, h))


def _field_full(image, roi, shape, method, **kw):
    f = orientation_field(image, method=method, roi=roi, **kw)
    ang = np.full(shape, np.nan, np.float32)
    coh = np.zeros(shape, np.float32)
    x0, y0 = f.origin_px
    hh, ww = f.angle_rad.shape
    ang[y0:y0 + hh, x0:x0 + ww] = f.angle_rad
    coh[y0:y0 + hh, x0:x0 + ww] = f.coherence
    return ang, coh


def _lab_to_srgb64(lab) -> np.ndarray:
    """A median CIELAB colour as sRGB 0..1, float64 (the report's swatches)."""
    from photohair.photo.colour import lab_to_srgb

    return np.asarray(lab_to_srgb(np.asarray(lab)[None].astype(np.float32))[0], dtype=np.float64)


def compare_to_photo(photo, registration, render, traced_strokes_uv: Sequence, projected_strands_px: Sequence,
                     photo_mask=None, *, boundary_tolerance_px: float = 2.0,
                     boundary_closing_px: int = 3, orientation_method: str = ORIENTATION_METHOD,
                     orientation_sigma_px: float = ORIENTATION_SIGMA_PX,
                     min_coherence: float = 0.0, head=None, body=None) -> Comparison:
    """Compare a render with the photograph it was traced from.

    Parameters
    ----------
    photo : Photo or (H, W, 3) array
        The photograph.
    registration : Registration
        Side-view metres -> photo pixels (maps the traced strokes).
    render : RenderResult
        From :func:`render_for_photo` (``rgba`` (H, W, 4) uint8, ``hair_mask`` (H, W) bool),
        at the photo's size.
    traced_strokes_uv : sequence of (n, 2) arrays
        The traced strand strokes, side-view metres (the project's strand strokes).
    projected_strands_px : sequence of (n, 2) arrays
        Projected strands in photo pixels; when there are as many as traced strokes they are
        matched one to one (the example strand solved from each stroke), else each traced
        stroke is compared with the projected strand closest to it (smallest chamfer).
    photo_mask : (H, W) bool, optional
        The photo's hair mask; by default :func:`photohair.photo.hair_mask` seeded by the
        traced strokes.
    boundary_tolerance_px : float
        Tolerance of the boundary F-score.
    boundary_closing_px : int
        Gaps and flyaways narrower than twice this are not outline (``closed_silhouette``).
    orientation_method, orientation_sigma_px : str, float
        Estimator of both orientation fields (the same on both sides): the structure tensor
        smoothed over ``orientation_sigma_px``, the estimator that measured best on synthetic
        strands of known direction (docs/validate.md).
    min_coherence : float
        Orientation agreement only where both coherences reach this.
    head : Head, optional
        The registered head: over a turned head's photo the traced strokes are placed on the
        photo by :func:`photohair.photo.turned.side_view_to_photo` (without it, by the sagittal
        map ``registration.to_pixels``; the same in profile).
    body : photohair.head.body.Body, optional
        The body under the head: traced strand points drawn over it are placed on it (the same rule).

    Returns
    -------
    Comparison

    Raises
    ------
    PhotoError
        The render and the photo differ in size, or the inputs are malformed.
    """
    prgb = _rgb(photo)
    h, w = prgb.shape[:2]
    rgba = np.asarray(render.rgba)
    rmask = np.asarray(render.hair_mask).astype(bool)
    if rgba.shape[:2] != (h, w) or rmask.shape != (h, w):
        raise PhotoError(f"render is {rgba.shape[1]}x{rgba.shape[0]} but the photo is {w}x{h}; "
                         "render at the photo's resolution (render_for_photo)")
    if head is not None:
        from photohair.photo.turned import side_view_to_photo

        traced_px = [side_view_to_photo(s, "strand", registration, head, body) for s in traced_strokes_uv]
    else:
        traced_px = [np.asarray(registration.to_pixels(np.asarray(s, np.float64)), np.float64).reshape(-1, 2)
                     for s in traced_strokes_uv]
    if photo_mask is None:
        if not traced_px:
            raise PhotoError("without a photo_mask the comparison needs traced strand strokes to seed the hair mask")
        pmask = hair_mask(prgb, traced_px)
    else:
        pmask = np.asarray(photo_mask).astype(bool)
        if pmask.shape != (h, w):
            raise PhotoError(f"photo_mask is {pmask.shape} but the photo is {(h, w)}")
    comp = composite_over(rgba, prgb)

    iou = silhouette_iou(pmask, rmask)
    bscore = boundary_f_score(rmask, pmask, tolerance_px=boundary_tolerance_px, closing_px=boundary_closing_px)

    union = pmask | rmask
    nan3 = np.full(3, np.nan)
    if union.any():
        roi = _bbox(union, 2)
        okw = {"sigma_px": orientation_sigma_px} if orientation_method == "structure_tensor" else {}
        pa, pc = _field_full(prgb, roi, (h, w), orientation_method, **okw)
        ra, rc = _field_full(comp, roi, (h, w), orientation_method, **okw)
    else:
        pa = ra = np.full((h, w), np.nan, np.float32)
        pc = rc = np.zeros((h, w), np.float32)
    common = pmask & rmask & (pc >= min_coherence) & (rc >= min_coherence) & np.isfinite(pa) & np.isfinite(ra)
    orient = orientation_agreement_deg(np.nan_to_num(pa), np.nan_to_num(ra), common)

    # colour_difference_ciede2000, on the medians that the report also shows (each taken once)
    plab = _median_lab(prgb, pmask) if pmask.any() else None
    rlab = _median_lab(rgba[:, :, :3], rmask) if rmask.any() else None
    de = (float(deltaE_ciede2000(plab, rlab)) if plab is not None and rlab is not None
          else float("nan"))
    pmed = nan3 if plab is None else _lab_to_srgb64(plab)
    rmed = nan3 if rlab is None else _lab_to_srgb64(rlab)

    proj = [np.asarray(p, np.float64).reshape(-1, 2) for p in projected_strands_px]
    per = []
    if traced_px and proj:
        if len(proj) == len(traced_px):
            per = [chamfer_distance_px(t, p) for t, p in zip(traced_px, proj)]
        else:
            per = [min(chamfer_distance_px(t, p) for p in proj) for t in traced_px]
    chamfer = float(np.mean(per)) if per else float("nan")

    ssim = ssim_in_bbox(prgb, comp, pmask) if pmask.any() else float("nan")
    return Comparison(iou, bscore, orient, de, chamfer, tuple(float(c) for c in per), ssim, pmask, rmask, prgb,
                      comp, pa, ra, pc, rc, common, pmed, rmed, tuple(traced_px), tuple(proj))
