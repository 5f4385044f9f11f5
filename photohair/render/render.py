"""Render a head of hair offscreen: RGBA, exact hair mask and depth (issue 5, item 5).

:func:`render_hair` shades the strands on the CPU (:mod:`photohair.render.shading`), expands them
into one camera-facing ribbon mesh (:mod:`photohair.render.ribbons`), and draws them, with the head
mesh if given, through pyrender in two passes on this thread's cached offscreen context
(:mod:`photohair.render.context`):

1. colour: everything FLAT with baked vertex colours, at ``supersample`` times the output size
   (optionally with MSAA), downsampled with ``cv2.resize(INTER_AREA)`` using premultiplied alpha,
   which gives anti-aliased edges and a transparent background (alpha 0);
2. mask / depth: flat colours (no lighting, no multisampling) at the output size, hair
   white and the head black, so hair hidden behind the head is not in the mask; both passes
   draw the parts from one node in one order (hair, head, scalp cap), so where the roots meet
   the head at equal depth the hair wins in every process.  An optional
   ``scalp_cap`` surface (the scalp under a real head's dense roots) is drawn in the hair's
   colour and counts as hair.  A pixel is hair
   when hair covers its centre (the GL rasterisation rule); its depth is the nearest visible surface
   (hair or head) along the view axis in metres, computed from the raw depth buffer with the
   camera's own projection (pyrender's perspective-only linearisation is wrong for orthographic
   cameras).
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import cv2
import numpy as np

from photohair.errors import ParameterError, RenderError

from .camera import MAX_IMAGE_SIDE_PX
from .context import get_renderer, import_pyrender, linearise_depth
from .ribbons import broadcast_widths, check_strands, ribbon_mesh, strand_tangents
from .shading import HairColour, HairShading, shade_head, shade_strands

__all__ = ["RenderResult", "render_hair", "key_light_dir", "DEFAULT_LIGHT_DIR"]

#: Toward the light: above, a little in front of the face and toward -X (the side-view camera).
DEFAULT_LIGHT_DIR = (-0.45, 0.75, 0.5)
#: Largest number of pixels drawn in one pass (output pixels x supersample^2).
MAX_RENDER_PIXELS = 8192 * 8192


def key_light_dir(camera: Any) -> np.ndarray:
    """A photographer's key light for a camera: above, to the left of and behind it.

    Returns the unit direction toward the light, ``0.55 back + 0.75 up - 0.35 right`` in the
    camera's frame, so every view of a head of hair is lit from the front-top-left.
    """
    rot = np.asarray(camera.pose, dtype=np.float64)[:3, :3]
    d = 0.55 * rot[:, 2] + 0.75 * rot[:, 1] - 0.35 * rot[:, 0]
    return d / np.linalg.norm(d)


@dataclasses.dataclass(frozen=True)
class RenderResult:
    """What :func:`render_hair` returns.

    Attributes
    ----------
    rgba : (H, W, 4) uint8
        sRGB colour with straight (not premultiplied) alpha; alpha 0 where nothing was drawn.
    hair_mask : (H, W) bool or None
        Pixels where visible hair is (hair hidden by the head excluded); None if the render
        was made with ``with_mask=False``.
    depth_m : (H, W) float32 or None
        Distance of the nearest visible surface from the camera plane along the view axis,
        metres; ``inf`` where empty; None with ``with_mask=False``.
    timings_s : dict
        Seconds spent in each stage (``shading``, ``geometry``, ``gl_colour``, ``gl_mask``,
        ``post``, ``total``).
    """

    rgba: np.ndarray
    hair_mask: np.ndarray
    depth_m: np.ndarray
    timings_s: dict

    @property
    def depth(self) -> np.ndarray:
        """Alias of :attr:`depth_m`."""
        return self.depth_m


def _check_camera(camera: Any) -> None:
    for attr in ("project", "pose", "to_pyrender", "view_dirs", "pixel_size_m", "width_px",
                 "height_px", "znear_m", "zfar_m", "orthographic"):
        if not hasattr(camera, attr):
            raise ParameterError(
                f"camera must be a SideViewCamera, OrbitCamera or RegisteredCamera; "
                f"{type(camera).__name__} has no {attr!r}"
            )


def _check_head(head: Any):
    if head is None:
        return None
    v = np.asarray(getattr(head, "vertices", np.empty((0, 3))))
    f = np.asarray(getattr(head, "faces", np.empty((0, 3))))
    if v.ndim != 2 or v.shape[1] != 3 or len(v) == 0 or f.ndim != 2 or len(f) == 0:
        raise ParameterError("head must be a trimesh.Trimesh with vertices and triangle faces")
    if not np.all(np.isfinite(v)):
        raise ParameterError("head mesh has NaN or inf vertex coordinates")
    return head


def _downsample(img: np.ndarray, width: int, height: int) -> np.ndarray:
    if img.shape[:2] == (height, width):
        return img
    return cv2.resize(img, (width, height), interpolation=cv2.INTER_AREA)


def _resolve_box(color: np.ndarray, width: int, height: int) -> np.ndarray:
    """The colour pass (``(Hc, Wc, 4)`` uint8, straight alpha) averaged down to ``(height,
    width)`` with premultiplied alpha and un-premultiplied again, as uint8."""
    if color.shape[:2] == (height, width):  # nothing to average: each pixel comes back as it was
        return color * (color[..., 3:] > 0)
    prem = color.astype(np.float32)
    prem[..., :3] *= prem[..., 3:4] / 255.0
    prem = _downsample(prem, width, height)
    alpha = prem[..., 3:4]
    rgba = np.zeros(prem.shape, np.float32)
    rgba[..., 3:] = alpha
    np.divide(prem[..., :3] * 255.0, alpha, out=rgba[..., :3], where=alpha > 0)
    np.rint(rgba, out=rgba)
    return np.clip(rgba, 0, 255, out=rgba).astype(np.uint8)


def _resolve(color: np.ndarray, width: int, height: int) -> np.ndarray:
    """:func:`_resolve_box` of the whole pass, worked out only over the box of drawn pixels
    where the pass is a whole number of times the output (each output pixel then averages its
    own block: the same numbers; a camera-sized render is mostly empty background)."""
    hc, wc = color.shape[:2]
    kx, ky = wc // width, hc // height
    drawn = color[..., 3] > 0
    rows, cols = np.flatnonzero(drawn.any(axis=1)), np.flatnonzero(drawn.any(axis=0))
    if kx * width != wc or ky * height != hc or not len(rows):
        return _resolve_box(color, width, height)
    y0, y1 = rows[0] // ky, -(-(rows[-1] + 1) // ky)  # output rows and columns the box covers
    x0, x1 = cols[0] // kx, -(-(cols[-1] + 1) // kx)
    out = np.zeros((height, width, 4), np.uint8)
    out[y0:y1, x0:x1] = _resolve_box(color[y0 * ky:y1 * ky, x0 * kx:x1 * kx], x1 - x0, y1 - y0)
    return out


def render_hair(
    strands: Any,
    camera: Any,
    *,
    head: Any = None,
    widths_m: Any = 8e-5,
    colour: HairColour | None = None,
    light_dir: Any = DEFAULT_LIGHT_DIR,
    width: int | None = None,
    height: int | None = None,
    supersample: float = 2,
    msaa_samples: int = 0,
    shading: HairShading | None = None,
    min_width_px: float = 0.8,
    skin_srgb: Any = (0.80, 0.62, 0.52),
    with_mask: bool = True,
    scalp_cap: Any = None,
    body: Any = None,
    body_srgb: Any = (0.30, 0.31, 0.33),
) -> RenderResult:
    """Render strands (and a head) offscreen from a camera.

    Parameters
    ----------
    strands : (S, n, 3) float64
        Strand nodes in metres, root first (S may be 0 to render the head alone).
    camera : SideViewCamera, OrbitCamera or RegisteredCamera
        Gives the view and the image size.
    head : trimesh.Trimesh, optional
        Drawn with a plain skin colour lit by the light; occludes the hair in the mask.
    widths_m : float, (S,) or (S, n)
        Strand ribbon width in metres.
    colour : HairColour, optional
        Hair colours (sRGB).
    light_dir : (3,) or "key"
        Direction toward the directional light, world frame; ``"key"`` uses
        :func:`key_light_dir` of the camera (lit from above-left-front whatever the view).
    width, height : int, optional
        Override the camera's image size (the camera's view is kept).
    supersample : float
        Colour pass resolution factor, 1..4 (need not be an integer: 1.5 draws 2.25x the
        pixels of the output instead of 4x); the result is area-downsampled.
    msaa_samples : int
        GL multisample count of the colour pass (0: none; pyrender's own default is 4).
    shading : HairShading, optional
        Shading parameters.
    min_width_px : float
        Ribbons are drawn at least this wide, in output pixels (thinner ribbons would fall
        between pixel centres and break up into dots, in the mask pass above all).
    skin_srgb : 3 floats
        Skin colour of the head.
    with_mask : bool
        Draw the mask / depth pass.  False (e.g. for a preview while orbiting) skips it; the
        result's ``hair_mask`` and ``depth_m`` are then None.
    scalp_cap : trimesh.Trimesh, optional
        A surface drawn with the hair's base colour, lit and shadowed as the head is, and
        counted as hair in the mask: the scalp as a real head of hair covers it (its roots are
        too dense to see skin between them), which a few thousand render strands leaving the
        crown in all directions do not (:func:`photohair.validate.compare.scalp_cap_mesh`).
    body : trimesh.Trimesh, optional
        The body under the head (:meth:`photohair.head.body.Body.mesh`): drawn in
        ``body_srgb`` (clothes), lit and shadowed as the head is; like the head it hides the
        hair behind it and is not hair in the mask.

    Returns
    -------
    RenderResult

    Raises
    ------
    ParameterError
        Bad strands, widths, camera or sizes.
    RenderError
        The OpenGL context cannot start or a framebuffer cannot be made.
    """
    t0 = time.perf_counter()
    timings: dict[str, float] = {}
    _check_camera(camera)
    if width is not None or height is not None:
        camera = dataclasses.replace(
            camera, width_px=int(width or camera.width_px), height_px=int(height or camera.height_px)
        )
    W, H = int(camera.width_px), int(camera.height_px)
    if not (isinstance(supersample, (int, float, np.integer, np.floating)) and 1 <= supersample <= 4):
        raise ParameterError(f"supersample must be a number in 1..4, got {supersample!r}")
    if not (isinstance(msaa_samples, (int, np.integer)) and 0 <= msaa_samples <= 16):
        raise ParameterError(f"msaa_samples must be an integer in 0..16, got {msaa_samples!r}")
    if max(W, H) > MAX_IMAGE_SIDE_PX:
        raise ParameterError(f"image size {W}x{H} exceeds {MAX_IMAGE_SIDE_PX} pixels per side")
    ss = float(min(supersample, np.sqrt(MAX_RENDER_PIXELS / (W * H))))
    ss = max(ss, 1.0)
    Wc, Hc = max(W, int(round(W * ss))), max(H, int(round(H * ss)))
    strands_arr = np.asarray(strands, dtype=np.float64)
    if strands_arr.size == 0:
        strands_arr = np.zeros((0, 2, 3))
    else:
        strands_arr = check_strands(strands_arr)
    head = _check_head(head)
    colour = colour or HairColour()
    shading = shading or HairShading()
    S, n, _ = strands_arr.shape
    widths = broadcast_widths(widths_m, (S, n)) if S else np.zeros((0, n))
    if isinstance(light_dir, str):
        if light_dir != "key":
            raise ParameterError(f'light_dir must be a 3-vector or "key", got {light_dir!r}')
        light_dir = key_light_dir(camera)
    light = np.asarray(light_dir, dtype=np.float64).ravel()
    if light.shape != (3,) or not np.all(np.isfinite(light)) or np.linalg.norm(light) < 1e-12:
        raise ParameterError(f"light_dir must be a finite non-zero 3-vector, got {light_dir!r}")
    light = light / np.linalg.norm(light)

    # --- CPU: shading and geometry -------------------------------------------------------
    grid = None
    if S:
        tangents = strand_tangents(strands_arr)
        view = camera.forward * -1.0 if camera.orthographic else camera.view_dirs(strands_arr)
        rgb, grid = shade_strands(strands_arr, light, view, colour, widths_m=widths, params=shading,
                                  head=head, tangents=tangents, return_grid=True)
        t1 = time.perf_counter()
        timings["shading"] = t1 - t0
        min_w = min_width_px * camera.pixel_size_m(strands_arr)
        pos, idx = ribbon_mesh(strands_arr, widths, view, min_width_m=min_w, tangents=tangents)
        col = np.ones((S * n * 2, 4), dtype=np.float32)
        col[:, :3] = np.repeat(rgb.reshape(-1, 3), 2, axis=0)
        timings["geometry"] = time.perf_counter() - t1
    else:
        timings["shading"] = timings["geometry"] = 0.0

    # --- GL -----------------------------------------------------------------------------
    t2 = time.perf_counter()
    pyrender = import_pyrender()
    mat = pyrender.MetallicRoughnessMaterial(baseColorFactor=(1.0, 1.0, 1.0, 1.0), doubleSided=True)
    parts = []  # (primitive, mask colour, positions, indices): hair, head, body, scalp cap
    if S:
        prim = pyrender.Primitive(positions=pos, indices=idx, color_0=col, mode=pyrender.constants.GLTF.TRIANGLES,
                                  material=mat)
        parts.append((prim, (255, 255, 255), pos, idx))
    surfaces = ((head, skin_srgb, (0, 0, 0)), (_check_head(body), body_srgb, (0, 0, 0)),
                (_check_head(scalp_cap), colour.base_srgb, (255, 255, 255)))  # the cap is hair
    for mesh, rgb, mask_colour in surfaces:  # lit and shadowed by the hair alike
        if mesh is None:
            continue
        mcol = np.ones((len(mesh.vertices), 4), dtype=np.float32)
        mcol[:, :3] = shade_head(mesh, light, skin_srgb=rgb, hair_grid=grid, params=shading)
        mprim = pyrender.Primitive(positions=np.asarray(mesh.vertices, dtype=np.float32),
                                   indices=np.asarray(mesh.faces, dtype=np.uint32), color_0=mcol,
                                   mode=pyrender.constants.GLTF.TRIANGLES, material=mat)
        parts.append((mprim, mask_colour, mprim.positions, mprim.indices))
    # the colour pass draws every part from one node, in this order: pyrender draws nodes of
    # equal pose in the order of a set (by object id), and where the hair's roots meet the head
    # at equal depth the first drawn wins, so the same hair rendered differently from run to run
    scene = pyrender.Scene(bg_color=(0.0, 0.0, 0.0, 0.0), ambient_light=(0.0, 0.0, 0.0))
    if parts:
        scene.add(pyrender.Mesh([p[0] for p in parts]))
    scene.add(camera.to_pyrender(), pose=camera.pose)
    # the mask pass too: one node, the parts in the same order, each drawn flat in its mask
    # colour (pyrender's SEG colours are per node, and nodes come in set order); a primitive
    # binds to one mesh, so the mask pass has its own
    seg_scene = pyrender.Scene(bg_color=(0.0, 0.0, 0.0, 0.0), ambient_light=(0.0, 0.0, 0.0))
    if with_mask and parts:
        seg_scene.add(pyrender.Mesh([pyrender.Primitive(
            positions=positions, indices=indices, mode=pyrender.constants.GLTF.TRIANGLES,
            material=pyrender.MetallicRoughnessMaterial(
                baseColorFactor=(*(np.asarray(c) / 255.0), 1.0), doubleSided=True))
            for _, c, positions, indices in parts]))
    seg_scene.add(camera.to_pyrender(), pose=camera.pose)
    flags = pyrender.RenderFlags
    r = get_renderer(Wc, Hc)
    r._renderer.samples = int(msaa_samples)
    r._renderer.read_depth = False
    try:
        color, _ = r.render(scene, flags.FLAT | flags.RGBA | flags.SKIP_CULL_FACES)
        t3 = time.perf_counter()
        timings["gl_colour"] = t3 - t2
        if with_mask:
            r = get_renderer(W, H)
            r._renderer.samples = 0
            r._renderer.read_depth = True
            seg, raw_depth = r.render(seg_scene, flags.FLAT | flags.SKIP_CULL_FACES)
        t4 = time.perf_counter()
        timings["gl_mask"] = t4 - t3
    except RenderError:
        raise
    except Exception as exc:  # GL errors from PyOpenGL
        raise RenderError(f"OpenGL render of {Wc}x{Hc} pixels failed: {exc}") from exc
    finally:
        # drop GPU buffers of this scene now, not at the next render
        r._platform.make_current()
        try:
            for m in list(r._renderer._meshes):
                for p in m.primitives:
                    p.delete()
            r._renderer._meshes = set()
        finally:
            r._platform.make_uncurrent()

    # --- post: downsample, un-premultiply, mask and depth ----------------------------------
    rgba = _resolve(color, W, H)
    hair = depth = None
    if with_mask:
        hair = seg[..., 0] > 127
        depth = np.ascontiguousarray(linearise_depth(raw_depth, camera.znear_m, camera.zfar_m,
                                                     orthographic=bool(camera.orthographic)))
    timings["post"] = time.perf_counter() - t4
    timings["total"] = time.perf_counter() - t0
    return RenderResult(rgba=rgba, hair_mask=hair, depth_m=depth, timings_s=timings)
