"""Named views of a built hairstyle, rendered to PNG: what ``photohair render`` writes (issue 5).

:func:`parse_camera` reads the ``--camera`` text (``side``, ``orbit:AZ,EL``, ``photo``; the four
default views without it), :func:`camera_for` frames the hairstyle in each view and
:func:`render_views` writes ``NAME.png`` (RGBA) with, beside it, the hair mask and the depth.
The docs' pictures (docs/scripts) use the same views.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from photohair.errors import OutputError
from photohair.render.camera import OrbitCamera, RegisteredCamera, SideViewCamera
from photohair.render.render import render_hair
from photohair.render.shading import HairColour

__all__ = ["DEFAULT_VIEWS", "parse_camera", "camera_for", "render_views"]

#: The four views ``render`` makes without --camera: name -> (azimuth, elevation) in degrees.
_EL_DEG = 6.875493541569878  # 0.12 rad, a little from above
DEFAULT_VIEWS = {"front": (0.0, _EL_DEG), "side": (-90.0, _EL_DEG), "back": (180.0, _EL_DEG),
                 "three_quarter": (-45.0, _EL_DEG)}


def parse_camera(text: str | None) -> list:
    """``--camera`` -> a list of (name, spec) views, checked before any work.

    ``side`` (the sketch canvas's orthographic side view), ``orbit:AZ,EL`` (degrees: azimuth
    from the front toward +X, elevation above the horizon; repeatable with ``;``) or ``photo``
    (the project's registered photo camera, at the photo's size).  None: the four default
    orbit views.
    """
    if text is None:
        return [(name, ("orbit", az, el)) for name, (az, el) in DEFAULT_VIEWS.items()]
    views = []
    for item in str(text).split(";"):
        item = item.strip()
        if item in ("side", "photo"):
            views.append((item, (item,)))
            continue
        if item.startswith("orbit:"):
            try:
                az, el = (float(v) for v in item[len("orbit:"):].split(","))
            except ValueError:
                az = el = None
            if az is not None and abs(el) < 89.9 and all(map(lambda v: v == v, (az, el))):
                views.append((f"orbit_{az:g}_{el:g}", ("orbit", az, el)))
                continue
        raise OutputError(f"--camera {item!r}: use side, photo or orbit:AZ,EL (degrees, "
                          f"|EL| < 89.9), e.g. orbit:-45,10")
    return views


def camera_for(spec, hs, size: int, project=None):
    """The camera of one view ``spec`` (an item of :func:`parse_camera`) framing ``hs`` (its
    strands and head), ``size`` pixels square; ``photo``: the project's registered photo camera
    at the photo's own size."""
    pts = hs.strands_m.reshape(-1, 3) if len(hs.strands_m) else hs.guides_m.reshape(-1, 3)
    head_lo, head_hi = hs.head.bounds_m
    lo, hi = np.minimum(pts.min(0), head_lo), np.maximum(pts.max(0), head_hi)
    target = 0.5 * (lo + hi)
    extent = float(np.max(hi - lo))
    if spec[0] == "orbit":
        return OrbitCamera(azimuth_rad=np.radians(spec[1]), elevation_rad=np.radians(spec[2]),
                           distance_m=2.6 * extent, width_px=size, height_px=size,
                           target_m=tuple(target), yfov_rad=0.45)
    if spec[0] == "side":
        half = 0.55 * max(hi[2] - lo[2], hi[1] - lo[1])
        return SideViewCamera(u_min_m=target[2] - half, u_max_m=target[2] + half,
                              v_min_m=target[1] - half, v_max_m=target[1] + half,
                              width_px=size, height_px=size, distance_m=1.0 + extent,
                              zfar_m=2.0 + 2 * extent)
    # the registered photo camera, at the photo's own size
    from photohair.photo import Registration, load_photo

    blk = project.photo
    if blk is None or blk.registration is None:
        raise OutputError("--camera photo: the project has no registered photo (register it in "
                          "the app, or use side / orbit:AZ,EL)")
    photo = load_photo(blk.image)
    h, w = photo.rgb.shape[:2]
    return RegisteredCamera.from_registration(Registration.from_dict(blk.registration), w, h)


def render_views(hs, out: Path, size: int, views: list, *, project=None, mask: bool = True,
                 prefix: str = "render") -> list[Path]:
    """Render a hairstyle from each view: ``NAME.png`` (RGBA) and, with ``mask``, beside it
    ``NAME_mask.png`` (8-bit, 255 = visible hair) and ``NAME_depth.png`` (16-bit, distance from
    the camera plane in units of 0.1 mm, 0 where empty)."""
    from PIL import Image

    colour = HairColour.from_base(hs.colour)
    paths = []
    for name, spec in views:
        cam = camera_for(spec, hs, size, project)
        res = render_hair(hs.strands_m, cam, head=hs.head.mesh, widths_m=hs.strand_widths_m,
                          colour=colour, light_dir="key", with_mask=mask)
        p = out / f"{prefix}_{name}.png"
        Image.fromarray(res.rgba).save(p)
        paths.append(p)
        if mask:
            Image.fromarray(np.where(res.hair_mask, 255, 0).astype(np.uint8)).save(
                out / f"{prefix}_{name}_mask.png")
            d = np.asarray(res.depth_m, dtype=np.float64)
            d01 = np.where(np.isfinite(d), np.clip(np.round(d * 1e4), 1, 65535), 0)
            Image.fromarray(d01.astype(np.uint16)).save(out / f"{prefix}_{name}_depth.png")
            paths += [out / f"{prefix}_{name}_mask.png", out / f"{prefix}_{name}_depth.png"]
    return paths
