"""A built Hairstyle to files, in the frame of the head mesh file it was built on (issue 13).

``load_head`` centres the head internally (``Head.translation_m`` is added to the file's
coordinates); :func:`export_frame` says where the exports put the hair instead (by default the head
mesh file's own frame, so the hair sits on the user's mesh in Blender or Unreal) and
:func:`export_hairstyle` writes one file with the strands, guides, widths and one colour per strand
(the base colour with the renderer's per-strand variation).  The command line (``photohair
build``) and the app's export both call these.
"""

from __future__ import annotations

import numpy as np

from photohair.errors import ExportError
from photohair.io.curves import UNITS
from photohair.io.exports import export_hair

__all__ = ["FRAMES", "export_frame", "export_hairstyle"]

#: The frames an export can be written in.
FRAMES = ("head", "centred")


def export_frame(hairstyle, frame: str = "head", up_axis: str = "Y", units: str = "m",
                 head_mesh: str | None = None) -> dict:
    """The transform from photohair's internal frame to the files, as recorded in summary.json.

    ``frame = "head"``: the head mesh file's own frame (the centring is undone);
    ``"centred"``: photohair's internal, centred frame.  Then the up axis and units apply:
    ``p_file = scale_per_m * R_up(p_internal + offset_m)``.
    """
    if frame not in FRAMES:
        raise ExportError(f"frame must be one of {', '.join(FRAMES)}, got {frame!r}")
    if units not in UNITS:
        raise ExportError(f"units must be one of {', '.join(UNITS)}, got {units!r}")
    t = [float(v) for v in np.asarray(hairstyle.head.translation_m, dtype=np.float64)]
    offset = [0.0 - v for v in t] if frame == "head" else [0.0, 0.0, 0.0]
    return {"head_mesh": head_mesh, "name": frame, "centring_translation_m": t,
            "offset_m": offset, "up_axis": up_axis, "units": units, "scale_per_m": UNITS[units],
            "formula": "p_file = scale_per_m * R_up(p_internal + offset_m); R_up for Z: "
                       "(x, y, z) -> (x, -z, y)"}


def export_hairstyle(path, hairstyle, frame: dict | None = None,
                     base_colour_srgb=None) -> tuple:
    """Write a hairstyle to ``path`` (format by extension) in ``frame`` (default: head frame).

    Render strands (the guides when there are none) with their widths and one sRGB colour per
    strand (:func:`photohair.render.shading.strand_colours_srgb` of ``base_colour_srgb``, by
    default the hairstyle's colour); guides as their own prim / object / file, in the base
    colour.  Returns the paths written.
    """
    from photohair.render.shading import strand_colours_srgb

    frame = frame or export_frame(hairstyle)
    base = hairstyle.colour if base_colour_srgb is None else base_colour_srgb
    strands = hairstyle.strands_m if len(hairstyle.strands_m) else hairstyle.guides_m
    widths = hairstyle.strand_widths_m if len(hairstyle.strands_m) else 6e-5
    colours = strand_colours_srgb(len(strands), base)
    guide_colours = np.tile(np.asarray(base, dtype=np.float64), (len(hairstyle.guides_m), 1))
    return export_hair(path, strands, guides=hairstyle.guides_m, widths_m=widths,
                       colours=colours, guide_colours=guide_colours, offset_m=frame["offset_m"],
                       up_axis=frame["up_axis"], units=frame["units"])
