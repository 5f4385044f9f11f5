"""Alembic groom export (``.abc``) for Unreal Engine's groom importer, through ``alembic3d``.

Optional: ``pip install 'photohair[alembic]'`` installs ``alembic3d`` (PyAlembic; import name
``alembic3d``, not the unrelated ``alembic`` database tool).  The file follows Epic's informal
"Alembic for Grooms" schema:

* ``/hair`` is an ``Xform`` whose user properties hold ``groom_version_major`` = 1 and
  ``groom_version_minor`` = 5 (int16), ``groom_tool`` and ``groom_properties`` (units and axes);
* ``/hair/strands`` and ``/hair/guides`` are ``Curves`` (linear, non-periodic, no basis):
  positions, vertex counts and ``widths`` (diameters, file units, per vertex: Unreal reads
  constant or vertex scope, Blender only vertex scope), and arbitrary geometry parameters
  ``groom_width`` (float, per vertex), ``groom_color`` (C3f linear RGB, per curve or per vertex),
  ``groom_group_id`` (int32, per curve; strands and guides share group 0, so the guides drive
  the strands), ``groom_id`` (int32, per curve) and ``groom_guide`` (int32, per curve: 1 on
  the guides, 0 on the strands).

Unreal reads ``groom_width`` as it is (centimetres are its unit) and scales only the positions
and ``widths`` by the import dialog's Conversion Scale, so export in centimetres
(``units="cm"``) and import with Scale 1; the axes are set by the dialog's Rotation (see
docs/io.md).
"""

from __future__ import annotations

import gc
from pathlib import Path

import numpy as np

from photohair.errors import ExportError
from photohair.io.curves import (DEFAULT_WIDTH_M, AtomicTarget, CurveSet, FileFrame, expand, frame_of,
                                 groom_sets, srgb_to_linear)

__all__ = ["write_alembic", "alembic_available", "GROOM_VERSION", "MISSING_EXTRA"]

#: The groom schema version written (groom_version_major, groom_version_minor).
GROOM_VERSION = (1, 5)
#: What the error says when alembic3d is not installed.
MISSING_EXTRA = ("Alembic export (.abc) needs the optional extra 'alembic': "
                 "pip install 'photohair[alembic]' (it installs alembic3d)")


def _modules():
    try:
        import imath  # noqa: F401  (bundled in the alembic3d wheel)
        from alembic3d import Abc, AbcGeom
    except ImportError as e:
        raise ExportError(f"{MISSING_EXTRA}; import failed: {e}") from None
    import imath
    return Abc, AbcGeom, imath


def alembic_available() -> bool:
    """Whether the ``alembic`` extra (alembic3d) is installed."""
    try:
        _modules()
    except ExportError:
        return False
    return True


def _c3f_array(imath, rgb: np.ndarray):
    arr = imath.C3fArray(len(rgb))
    for i, (r, g, b) in enumerate(np.asarray(rgb, dtype=np.float64).tolist()):
        arr[i] = imath.Color3f(r, g, b)
    return arr


def _write_curves(Abc, AbcGeom, imath, parent, name, cs: CurveSet, frame, guide):
    Scope = AbcGeom.GeometryScope
    curves = cs.curves
    pts = np.ascontiguousarray(frame.points(curves.points), dtype=np.float32)
    # widths once per vertex: Unreal reads constant or vertex scope, Blender only vertex scope
    w = np.ascontiguousarray(frame.lengths(expand(*cs.widths, curves)), dtype=np.float32)
    S = curves.n_strands
    # Alembic's samples point into these imath arrays without owning them: keep every array
    # referenced (``keep``) until its sample has been written by ``set``.
    keep = {"pts": imath.V3fArrayFromBuffer(pts),
            "counts": imath.IntArrayFromBuffer(np.ascontiguousarray(curves.counts, np.int32)),
            "w": imath.FloatArrayFromBuffer(w)}
    obj = AbcGeom.OCurves(parent, name)
    schema = obj.getSchema()
    wsample = AbcGeom.OFloatGeomParamSample(keep["w"], Scope.kVertexScope)
    sample = AbcGeom.OCurvesSchemaSample(keep["pts"], keep["counts"], AbcGeom.CurveType.kLinear,
                                         AbcGeom.CurvePeriodicity.kNonPeriodic, wsample)
    sample.setBasis(AbcGeom.BasisType.kNoBasis)  # polylines (the default, Bezier, makes Blender
    schema.set(sample)                           # read every third point as a control point)
    arb = schema.getArbGeomParams()
    p = AbcGeom.OFloatGeomParam(arb, "groom_width", False, Scope.kVertexScope, 1)
    p.set(AbcGeom.OFloatGeomParamSample(keep["w"], Scope.kVertexScope))
    for pname, values in (("groom_group_id", np.zeros(S, np.int32)),
                          ("groom_id", np.arange(S, dtype=np.int32)),
                          ("groom_guide", np.full(S, 1 if guide else 0, np.int32))):
        arr = keep[pname] = imath.IntArrayFromBuffer(values)
        ip = AbcGeom.OInt32GeomParam(arb, pname, False, Scope.kUniformScope, 1)
        ip.set(AbcGeom.OInt32GeomParamSample(arr, Scope.kUniformScope))
    if cs.colours is not None:
        cinterp, c = cs.colours
        lin = srgb_to_linear(c)
        if cinterp == "constant":
            cinterp, lin = "uniform", np.broadcast_to(lin, (S, 3))
        cscope = Scope.kUniformScope if cinterp == "uniform" else Scope.kVertexScope
        arr = keep["colour"] = _c3f_array(imath, lin)
        cp = AbcGeom.OC3fGeomParam(arb, "groom_color", False, cscope, 1)
        cp.set(AbcGeom.OC3fGeomParamSample(arr, cscope))
    return obj


def _write_archive(tmp, strand_set: CurveSet, guide_set: CurveSet | None, frame, tool):
    Abc, AbcGeom, imath = _modules()
    archive = Abc.OArchive(tmp)  # Ogawa
    xform = AbcGeom.OXform(archive.getTop(), "hair")
    props = xform.getSchema().getUserProperties()
    Abc.OInt16Property(props, "groom_version_major").setValue(GROOM_VERSION[0])
    Abc.OInt16Property(props, "groom_version_minor").setValue(GROOM_VERSION[1])
    Abc.OStringProperty(props, "groom_tool").setValue(tool)
    Abc.OStringProperty(props, "groom_properties").setValue(
        "photohair hair: " + frame.describe() + "; colours linear RGB")
    objs = [_write_curves(Abc, AbcGeom, imath, xform, "strands", strand_set, frame, guide=False)]
    if guide_set is not None:
        objs.append(_write_curves(Abc, AbcGeom, imath, xform, "guides", guide_set, frame,
                                  guide=True))
    # the archive is written out when its last reference goes: children first, then the archive
    del objs, props, xform, archive
    gc.collect()


def write_alembic(path, strands, *, guides=None, widths_m=DEFAULT_WIDTH_M, colours=None,
                  guide_widths_m=DEFAULT_WIDTH_M, guide_colours=None,
                  frame: FileFrame | None = None) -> Path:
    """Write strands (and guides) as an Alembic groom for Unreal; see the module docstring.

    Raises
    ------
    ExportError
        ``alembic3d`` is missing (the message names the ``photohair[alembic]`` extra), or the
        strands, widths or colours are malformed.
    """
    path = Path(path)
    if path.suffix.lower() != ".abc":
        raise ExportError(f"{path}: an Alembic file must end in .abc")
    _modules()
    frame = frame_of(frame)
    strand_set, guide_set = groom_sets(strands, guides, widths_m=widths_m, colours=colours,
                                       guide_widths_m=guide_widths_m, guide_colours=guide_colours)
    from photohair import __version__

    with AtomicTarget(path) as tmp:
        _write_archive(tmp, strand_set, guide_set, frame, f"photohair {__version__}")
    return path
