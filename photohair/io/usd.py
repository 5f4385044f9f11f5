"""USD export: hair as ``UsdGeom.BasisCurves`` that DCC tools read (issue 13).

Render strands are ``/hair/strands``, guides ``/hair/guides`` (their own prim, purpose
``guide``: hidden in renders, shown in viewports with guides on), both ``type = linear``,
``wrap = nonperiodic``.  What Blender's, Houdini's and usdview's readers need:

* ``widths`` are diameters in stage units with **vertex** or **constant** interpolation only:
  Blender 5's curve reader misreads "uniform" (one width per curve) and crashes on per-curve
  widths that vary, so per-strand widths are written once per vertex;
* ``primvars:displayColor`` in **linear** RGB (USD's convention), per curve ("uniform"),
  constant or per vertex as given;
* stage metadata ``metersPerUnit`` (1 for metres, 0.01 for centimetres) and ``upAxis``;
  default prim ``/hair`` (kind ``component``); an ``extent`` that bounds the points plus half the
  widest width.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from photohair.errors import ExportError
from photohair.io.curves import (DEFAULT_WIDTH_M, AtomicTarget, CurveSet, FileFrame, expand, frame_of,
                                 groom_sets, srgb_to_linear)

__all__ = ["write_usd", "USD_EXTENSIONS"]

USD_EXTENSIONS = (".usda", ".usdc", ".usd")


def _vertex_or_constant(interp: str, arr: np.ndarray, curves) -> tuple:
    if interp == "uniform":
        return "vertex", expand(interp, arr, curves)
    return interp, arr


def _define_curves(stage, prim_path, cs: CurveSet, frame: FileFrame, purpose=None):
    from pxr import UsdGeom, Vt

    curves = cs.curves
    pts = frame.points(curves.points).astype(np.float32)
    c = UsdGeom.BasisCurves.Define(stage, prim_path)
    c.CreateTypeAttr(UsdGeom.Tokens.linear)
    c.CreateWrapAttr(UsdGeom.Tokens.nonperiodic)
    c.CreateCurveVertexCountsAttr(Vt.IntArray.FromNumpy(curves.counts.astype(np.int32)))
    c.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(pts)))
    winterp, w = _vertex_or_constant(*cs.widths, curves)
    w = frame.lengths(w).astype(np.float32)
    c.CreateWidthsAttr(Vt.FloatArray.FromNumpy(np.ascontiguousarray(w)))
    c.SetWidthsInterpolation(getattr(UsdGeom.Tokens, winterp))
    half = float(w.max()) / 2.0
    lo, hi = pts.min(axis=0) - half, pts.max(axis=0) + half
    c.CreateExtentAttr(Vt.Vec3fArray.FromNumpy(np.stack([lo, hi]).astype(np.float32)))
    if cs.colours is not None:
        cinterp, col = cs.colours
        pv = c.CreateDisplayColorPrimvar(getattr(UsdGeom.Tokens, cinterp))
        lin = np.ascontiguousarray(srgb_to_linear(col), dtype=np.float32)
        pv.Set(Vt.Vec3fArray.FromNumpy(lin))
    if purpose is not None:
        c.CreatePurposeAttr(purpose)
    return c


def write_usd(path, strands, *, guides=None, widths_m=DEFAULT_WIDTH_M, colours=None,
              guide_widths_m=DEFAULT_WIDTH_M, guide_colours=None,
              frame: FileFrame | None = None) -> Path:
    """Write strands (and guides) as USD BasisCurves; see the module docstring.

    Parameters
    ----------
    path : path
        ``.usda`` (text), ``.usdc`` or ``.usd`` (binary crate).
    strands, guides : (S, n, 3) array or sequence of (n_i, 3) arrays
        Metres, photohair's frame, root first.
    widths_m, guide_widths_m : float or array
        Diameters, metres: constant, per strand or per vertex.
    colours, guide_colours : array or None
        sRGB 0..1 (constant, per strand or per vertex); stored linear.
    frame : FileFrame or None
        Offset, up axis and units of the file (default: photohair's frame, metres, +Y up).

    Returns
    -------
    pathlib.Path
    """
    from pxr import Usd, UsdGeom

    path = Path(path)
    if path.suffix.lower() not in USD_EXTENSIONS:
        raise ExportError(f"{path}: a USD file must end in .usda, .usdc or .usd")
    frame = frame_of(frame)
    strand_set, guide_set = groom_sets(strands, guides, widths_m=widths_m, colours=colours,
                                       guide_widths_m=guide_widths_m, guide_colours=guide_colours)

    stage = Usd.Stage.CreateInMemory()
    UsdGeom.SetStageMetersPerUnit(stage, frame.meters_per_unit)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y if frame.up_axis == "Y" else UsdGeom.Tokens.z)
    root = UsdGeom.Xform.Define(stage, "/hair")
    Usd.ModelAPI(root.GetPrim()).SetKind("component")
    stage.SetDefaultPrim(root.GetPrim())
    stage.GetRootLayer().documentation = (
        "photohair hair: render strands /hair/strands, guides /hair/guides (purpose guide); "
        + frame.describe())
    _define_curves(stage, "/hair/strands", strand_set, frame)
    if guide_set is not None:
        _define_curves(stage, "/hair/guides", guide_set, frame, purpose=UsdGeom.Tokens.guide)
    with AtomicTarget(path) as tmp:
        fmt = {".usda": "usda", ".usdc": "usdc", ".usd": "usdc"}[path.suffix.lower()]
        if not stage.GetRootLayer().Export(tmp, args={"format": fmt}):
            raise ExportError(f"USD could not write {path}")
    return path
