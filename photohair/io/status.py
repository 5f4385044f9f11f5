"""Per-guide solver status carried into the exports (issue 14 item 6).

A guide whose solve did not converge is not a rest shape; the build still writes it (for
inspection) but says so: in ``summary.json`` (``guide_converged``, ``guide_stable``) and, for
USD, as uniform primvars on ``/hair/guides``: ``primvars:photohair:converged`` and
``primvars:photohair:stable`` (bool, one per guide curve), which DCC tools show as attributes.
cyHair, PLY and OBJ have no place for it: the summary beside them holds it.
"""

from __future__ import annotations

import numpy as np

from photohair.errors import ExportError

__all__ = ["annotate_usd_guides"]


def annotate_usd_guides(path, converged, stable) -> None:
    """Add the per-guide status primvars to the guides of a USD file written by photohair."""
    from pxr import Sdf, Usd, UsdGeom, Vt

    stage = Usd.Stage.Open(str(path))
    if stage is None:
        raise ExportError(f"cannot reopen {path} to record the guides' solver status")
    guides = UsdGeom.BasisCurves(stage.GetPrimAtPath("/hair/guides"))
    if not guides:
        raise ExportError(f"{path}: no /hair/guides prim to record the solver status on")
    n = len(guides.GetCurveVertexCountsAttr().Get())
    api = UsdGeom.PrimvarsAPI(guides.GetPrim())
    for name, values in (("converged", converged), ("stable", stable)):
        arr = np.asarray(values, dtype=bool)
        if arr.shape != (n,):
            raise ExportError(f"{path}: {len(arr)} {name} flags for {n} guides")
        pv = api.CreatePrimvar(f"photohair:{name}", Sdf.ValueTypeNames.BoolArray,
                               UsdGeom.Tokens.uniform)
        pv.Set(Vt.BoolArray([bool(v) for v in arr]))
    stage.GetRootLayer().Save()
