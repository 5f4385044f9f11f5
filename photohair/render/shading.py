"""Hair shading on the CPU, baked into vertex colours (issue 5, item 3).

The paper renders its results with Marschner et al.'s local illumination (Acknowledgments); this
module gives a fast approximation of it evaluated per strand node with numpy and drawn FLAT:

* Kajiya-Kay diffuse: ``sin(T, L)``, the diffuse reflection of a thin cylinder;
* two specular lobes along the tangent, in Marschner's longitudinal form: a Gaussian in the
  half angle ``theta_h = (theta_i + theta_o) / 2`` (``sin theta = T . dir``). The primary R lobe
  (white, tinted by the highlight colour) is shifted toward the root by ``alpha_r`` (the tilt of
  the cuticle scales), the secondary TRT lobe is shifted toward the tip by ``-1.5 alpha_r``,
  twice as wide and tinted with the hair colour; both carry a ``cos(phi / 2)`` azimuthal factor;
* self-shadowing, deep-opacity style: the strands' projected area is splatted into a 3D grid
  aligned with the light, accumulated toward the light (``cumsum``) and sampled back at each node
  as optical depth, ``T = exp(-k * depth)``; the head (if given) casts a shadow through a
  light-space height map of its surface;
* ambient occlusion from the local strand density (the same grid, blurred with
  ``scipy.ndimage.gaussian_filter``);
* a small per-strand brightness / hue variation (seeded, so renders are reproducible).

The light-dependent terms (shadow, occlusion) do not depend on the camera and are cached for the
last two (strands, light, parameters, head) inputs, so orbiting re-shades only the highlights.

Colours are given in sRGB 0..1, mixed in linear RGB and returned in sRGB (what a FLAT
vertex-colour render writes to the image).  The skin of the head is lit by the same directional
light (Lambert with a soft wrap), with the hair's shadow on it.
"""

from __future__ import annotations

import collections
import dataclasses
import hashlib
import math
import threading
from typing import Any

import numpy as np
from scipy import ndimage

from photohair.errors import ParameterError

from .ribbons import broadcast_widths, check_strands, strand_tangents

__all__ = [
    "HairColour",
    "HairShading",
    "shade_strands",
    "shade_head",
    "self_shadow_transmittance",
    "srgb_to_linear",
    "linear_to_srgb",
    "strand_colours_srgb",
]


def srgb_to_linear(c: Any) -> np.ndarray:
    """sRGB 0..1 to linear RGB (the IEC 61966-2-1 curve)."""
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def linear_to_srgb(c: Any) -> np.ndarray:
    """Linear RGB to sRGB 0..1 (clipped)."""
    c = np.clip(np.asarray(c, dtype=np.float64), 0.0, 1.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055)


def _check_rgb(name: str, value: Any) -> tuple[float, float, float]:
    v = np.asarray(value, dtype=np.float64).ravel()
    if v.shape != (3,) or not np.all(np.isfinite(v)) or np.any(v < 0) or np.any(v > 1):
        raise ParameterError(f"HairColour.{name} must be 3 sRGB values in 0..1, got {value!r}")
    return tuple(float(x) for x in v)


@dataclasses.dataclass(frozen=True)
class HairColour:
    """Hair colours in sRGB 0..1.

    Parameters
    ----------
    base_srgb : 3 floats
        The diffuse colour of the hair (what a photo's sampled hair colour gives).
    highlight_srgb : 3 floats
        Tint of the primary (R) specular highlight; near white for real hair.
    shadow_srgb : 3 floats
        Colour of fully shadowed, occluded hair (deep inside the volume).
    """

    base_srgb: tuple[float, float, float] = (0.36, 0.23, 0.13)
    highlight_srgb: tuple[float, float, float] = (1.0, 0.93, 0.82)
    shadow_srgb: tuple[float, float, float] = (0.035, 0.02, 0.012)

    def __post_init__(self):
        for f in ("base_srgb", "highlight_srgb", "shadow_srgb"):
            object.__setattr__(self, f, _check_rgb(f, getattr(self, f)))

    @classmethod
    def from_base(cls, base_srgb: Any) -> "HairColour":
        """A colour set derived from one base colour: a warm-white highlight, a dark shadow."""
        base = np.asarray(_check_rgb("base_srgb", base_srgb))
        lin = srgb_to_linear(base)
        shadow = linear_to_srgb(lin * 0.06)
        high = linear_to_srgb(0.75 + 0.25 * lin / max(lin.max(), 1e-6))
        return cls(tuple(base), tuple(high), tuple(shadow))


@dataclasses.dataclass(frozen=True)
class HairShading:
    """Parameters of the hair shading model (see the module docstring).

    Parameters
    ----------
    ambient : float
        Ambient light (scaled by the ambient occlusion).
    diffuse : float
        Kajiya-Kay diffuse weight.
    specular_r, specular_trt : float
        Weights of the primary and secondary highlights.
    alpha_r_rad : float
        Longitudinal shift of the R lobe (negative: toward the root); TRT uses -1.5 times it.
    beta_r_rad : float
        Width of the R lobe; TRT is twice as wide.
    shadow_extinction : float
        Optical depth per unit of accumulated strand coverage (0 disables self-shadowing).
    ao_strength : float
        Ambient-occlusion strength per unit of local strand coverage (0 disables it).
    grid_cells : int
        Cells along the largest side of the light-space density grid.
    variation : float
        Relative per-strand brightness variation (standard deviation).
    seed : int
        Seed of the per-strand variation.
    """

    ambient: float = 0.30
    diffuse: float = 0.85
    specular_r: float = 0.55
    specular_trt: float = 0.45
    alpha_r_rad: float = math.radians(-6.0)
    beta_r_rad: float = math.radians(7.0)
    shadow_extinction: float = 0.8
    ao_strength: float = 0.25
    grid_cells: int = 72
    variation: float = 0.18
    seed: int = 0

    def __post_init__(self):
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if not np.isfinite(v):
                raise ParameterError(f"HairShading.{f.name} must be finite, got {v}")
        for f in ("ambient", "diffuse", "specular_r", "specular_trt", "shadow_extinction",
                  "ao_strength", "variation"):
            if getattr(self, f) < 0:
                raise ParameterError(f"HairShading.{f} must be >= 0, got {getattr(self, f)}")
        if not self.beta_r_rad > 0:
            raise ParameterError(f"HairShading.beta_r_rad must be > 0, got {self.beta_r_rad}")
        if not 4 <= self.grid_cells <= 512:
            raise ParameterError(f"HairShading.grid_cells must be in 4..512, got {self.grid_cells}")


def _unit(v: Any, name: str) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    if not np.all(np.isfinite(v)) or np.any(n < 1e-12):
        raise ParameterError(f"{name} must be finite non-zero vectors")
    return v / n


def _light_frame(light_dir: np.ndarray) -> np.ndarray:
    """(3, 3) rows e1, e2, l: an orthonormal frame whose third axis points toward the light."""
    l = light_dir
    helper = np.array([0.0, 1.0, 0.0]) if abs(l[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
    e1 = np.cross(helper, l)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(l, e1)
    return np.stack([e1, e2, l])


@dataclasses.dataclass(frozen=True)
class _Grid:
    origin: np.ndarray  # light-frame coordinates of cell (0, 0, 0)'s centre
    cell_m: float
    frame: np.ndarray  # (3, 3) world -> light frame rows
    optical_depth: np.ndarray  # coverage accumulated from the light side, per cell
    density: np.ndarray  # blurred local coverage per cell
    head_height: np.ndarray | None  # (nx, ny) highest head surface toward the light, light coords

    def light_coords(self, points: np.ndarray) -> np.ndarray:
        """(N, 3) coordinates of points in the light frame (third: toward the light)."""
        return _to_frame(points, self.frame)

    def cells(self, q: np.ndarray) -> np.ndarray:
        """(3, N) fractional cell indices of light-frame coordinates ``q``."""
        return ((q - self.origin) * (1.0 / self.cell_m)).T


def _to_frame(points: np.ndarray, frame: np.ndarray) -> np.ndarray:
    p = points.reshape(-1, 3)
    # three fused multiply-adds beat a (N, 3) @ (3, 3) matmul for N ~ 1e6
    return np.stack([p[:, 0] * f[0] + p[:, 1] * f[1] + p[:, 2] * f[2] for f in frame], axis=1)


def _build_grid(strands, widths, params: HairShading, light_dir, head_points, q=None) -> _Grid:
    frame = _light_frame(light_dir)
    if q is None:
        q = _to_frame(strands, frame)
    lo, hi = q.min(0), q.max(0)
    if head_points is not None:
        qh = _to_frame(head_points, frame)
        lo, hi = np.minimum(lo, qh.min(0)), np.maximum(hi, qh.max(0))
    ext = float(max((hi - lo).max(), 1e-4))
    h = ext / params.grid_cells
    pad = 3
    origin = lo - pad * h
    dims = np.ceil((hi - lo) / h).astype(int) + 2 * pad + 1
    # Projected area of the fibre piece at each node (segment length x width) over a cell's face.
    seg = np.linalg.norm(np.diff(strands, axis=1), axis=-1)
    node_len = np.zeros(strands.shape[:2])
    node_len[:, :-1] += 0.5 * seg
    node_len[:, 1:] += 0.5 * seg
    coverage = (node_len * widths).ravel() / (h * h)
    idx = np.clip(np.rint((q - origin) / h).astype(np.int64), 0, dims - 1)
    flat = np.ravel_multi_index(idx.T, dims)
    dens = np.bincount(flat, weights=coverage, minlength=int(np.prod(dims))).reshape(dims)
    dens = ndimage.gaussian_filter(dens, 0.8, mode="constant")
    # Optical depth toward the light (+l is the last axis): everything at larger l, plus half
    # of the node's own cell.
    rev = np.cumsum(dens[:, :, ::-1], axis=2)[:, :, ::-1]
    od = rev - 0.5 * dens
    local = ndimage.gaussian_filter(dens, 2.0, mode="constant")
    head_height = None
    if head_points is not None:
        ih = np.clip(np.rint((qh[:, :2] - origin[:2]) / h).astype(np.int64), 0, dims[:2] - 1)
        hm = np.full(dims[:2], -np.inf)
        np.maximum.at(hm, (ih[:, 0], ih[:, 1]), qh[:, 2])
        hm = ndimage.grey_dilation(hm, size=(3, 3))
        head_height = hm
    return _Grid(origin, h, frame, od, local, head_height)


def _head_shadow(grid: _Grid, q: np.ndarray, c: np.ndarray, bias_m: float) -> np.ndarray:
    """1 where the head does not block the light from the points, 0 where it does (soft)."""
    if grid.head_height is None:
        return np.ones(len(q))
    hm = grid.head_height
    finite = np.isfinite(hm)
    top = np.where(finite, hm, -1e9)
    ix = np.clip(np.rint(c[0]).astype(int), 0, hm.shape[0] - 1)
    iy = np.clip(np.rint(c[1]).astype(int), 0, hm.shape[1] - 1)
    height = top[ix, iy]
    l_coord = q[:, 2]
    # below the head's lit surface (further from the light) by more than the bias -> shadowed
    x = (height - bias_m - l_coord) / max(bias_m, 1e-6)
    return np.clip(1.0 - x, 0.0, 1.0)


def self_shadow_transmittance(
    strands: np.ndarray, light_dir: Any, *, widths_m: Any = 8e-5, params: HairShading | None = None,
    head: Any = None,
) -> np.ndarray:
    """Fraction of the light reaching each node through the hair (and head), shape (S, n).

    Parameters
    ----------
    strands : (S, n, 3) float64
        Metres, root first.
    light_dir : (3,)
        Direction toward the light.
    widths_m : float, (S,) or (S, n)
        Strand widths (their projected area sets the optical depth).
    params : HairShading, optional
        ``shadow_extinction`` and ``grid_cells`` are used.
    head : trimesh.Trimesh, optional
        A head that casts a shadow.
    """
    strands = check_strands(strands)
    params = params or HairShading()
    l = _unit(light_dir, "light_dir").ravel()
    widths = broadcast_widths(widths_m, strands.shape[:2])
    grid = _build_grid(strands, widths, params, l, _head_samples(head))
    return _transmittance(grid, strands.reshape(-1, 3), params).reshape(strands.shape[:2])


def _transmittance(grid: _Grid, points: np.ndarray, params: HairShading, q=None, c=None) -> np.ndarray:
    if q is None:
        q = grid.light_coords(points)
        c = grid.cells(q)
    od = ndimage.map_coordinates(grid.optical_depth, c, order=1, mode="nearest")
    t = np.exp(-params.shadow_extinction * od)
    return t * _head_shadow(grid, q, c, 2.0 * grid.cell_m)


def _head_samples(head: Any) -> np.ndarray | None:
    if head is None:
        return None
    v = np.asarray(getattr(head, "vertices", None), dtype=np.float64)
    if v.ndim != 2 or v.shape[1] != 3 or len(v) == 0:
        raise ParameterError("head must be a trimesh.Trimesh with vertices")
    # Vertices plus triangle centroids: dense enough for a shadow height map of ~5 mm cells.
    faces = np.asarray(head.faces)
    return np.concatenate([v, v[faces].mean(axis=1)]) if len(faces) else v


_CACHE_LOCK = threading.Lock()
_CACHE: "collections.OrderedDict[bytes, tuple]" = collections.OrderedDict()
_CACHE_SIZE = 2


def _light_terms(strands, widths, params: HairShading, l, head):
    """Self-shadow transmittance and local density per node, with the grid they came from.

    They do not depend on the camera, so the last few results are cached (keyed by a digest of
    strands, widths, light, parameters and head): orbiting a preview re-shades only the
    view-dependent highlights.
    """
    h = hashlib.blake2b(digest_size=16)
    for a in (strands, widths, l):
        h.update(np.ascontiguousarray(a).tobytes())
    h.update(repr(dataclasses.astuple(params)).encode())
    if head is not None:
        h.update(np.ascontiguousarray(head.vertices).tobytes())
        h.update(np.ascontiguousarray(head.faces).tobytes())
    key = h.digest()
    with _CACHE_LOCK:
        hit = _CACHE.get(key)
        if hit is not None:
            _CACHE.move_to_end(key)
            return hit
    S, n = strands.shape[:2]
    pts = strands.reshape(-1, 3)
    q = _to_frame(pts, _light_frame(l))
    grid = _build_grid(strands, widths, params, l, _head_samples(head), q=q)
    c = grid.cells(q)
    shadow = _transmittance(grid, pts, params, q=q, c=c).reshape(S, n)
    # the occlusion density is blurred over ~2 cells: nearest-cell sampling is smooth enough
    ic = [np.clip(np.rint(c[k]).astype(np.intp), 0, grid.density.shape[k] - 1) for k in range(3)]
    local = grid.density[ic[0], ic[1], ic[2]].reshape(S, n)
    out = (grid, shadow, local)
    with _CACHE_LOCK:
        _CACHE[key] = out
        while len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
    return out


def _strand_variation(S: int, params: HairShading) -> np.ndarray:
    rng = np.random.default_rng(params.seed)
    bright = np.clip(1.0 + params.variation * rng.standard_normal(S), 0.5, 1.6)
    hue = 1.0 + 0.35 * params.variation * rng.standard_normal((S, 3))
    return bright[:, None] * np.clip(hue, 0.7, 1.3)


def strand_colours_srgb(n_strands: int, base_srgb: Any,
                        params: HairShading | None = None) -> np.ndarray:
    """(S, 3) sRGB 0..1: each strand's diffuse colour as the renderer shades it.

    The base colour with the same seeded per-strand brightness / hue variation that
    :func:`shade_strands` applies (in linear RGB), clipped to 0..1: what the exports carry as
    the hair's colour, so that a DCC tool shows the strands as photohair renders them.
    """
    params = params or HairShading()
    base = srgb_to_linear(np.asarray(_check_rgb("base_srgb", base_srgb)))
    return linear_to_srgb(base[None, :] * _strand_variation(int(n_strands), params))


def shade_strands(
    strands: np.ndarray,
    light_dir: Any,
    view_dirs: Any,
    colour: HairColour | None = None,
    *,
    widths_m: Any = 8e-5,
    params: HairShading | None = None,
    head: Any = None,
    tangents: np.ndarray | None = None,
    return_grid: bool = False,
):
    """Shade every strand node; returns sRGB vertex colours (S, n, 3) in 0..1.

    Parameters
    ----------
    strands : (S, n, 3) float64
        Node positions, metres, root first.
    light_dir : (3,) array_like
        Direction toward the (directional) light.
    view_dirs : (3,) or (S, n, 3) array_like
        Unit directions from the nodes toward the camera.
    colour : HairColour, optional
        Base, highlight and shadow colours (sRGB).
    widths_m : float, (S,) or (S, n)
        Strand widths in metres (for the density of the shadow / occlusion grid).
    params : HairShading, optional
        Shading weights and lobe shapes.
    head : trimesh.Trimesh, optional
        If given, the head shadows the hair.
    tangents : (S, n, 3), optional
        Unit tangents if already computed.
    return_grid : bool
        Also return the light-space grid (used by :func:`shade_head` for the hair's shadow).

    Returns
    -------
    (S, n, 3) float64
        sRGB colours.
    """
    strands = check_strands(strands)
    colour = colour or HairColour()
    params = params or HairShading()
    S, n, _ = strands.shape
    l = _unit(light_dir, "light_dir").ravel()
    v = np.asarray(view_dirs, dtype=np.float64)
    if v.shape != (3,) and v.shape != strands.shape:
        raise ParameterError(f"view_dirs must have shape (3,) or {strands.shape}, got {v.shape}")
    v = _unit(v, "view_dirs")
    widths = broadcast_widths(widths_m, (S, n))
    t = strand_tangents(strands) if tangents is None else tangents

    base = srgb_to_linear(colour.base_srgb)
    high = srgb_to_linear(colour.highlight_srgb)
    dark = srgb_to_linear(colour.shadow_srgb)
    trt_tint = high * base / max(base.max(), 1e-6)

    sin_i = np.clip(t @ l, -1.0, 1.0)
    if v.ndim == 1:
        sin_o = np.clip(t @ v, -1.0, 1.0)
        l_dot_v = float(l @ v)
    else:
        sin_o = np.clip(np.einsum("snk,snk->sn", t, v), -1.0, 1.0)
        l_dot_v = v @ l
    cos_i = np.sqrt(np.maximum(0.0, 1.0 - sin_i * sin_i))
    cos_o = np.sqrt(np.maximum(0.0, 1.0 - sin_o * sin_o))
    kk_diffuse = cos_i  # sin of the angle between tangent and light
    theta_h = 0.5 * (np.arcsin(sin_i) + np.arcsin(sin_o))
    # azimuth between light and view around the fibre: their components normal to T are
    # L - sin_i T and V - sin_o T, with norms cos_i, cos_o and dot L.V - sin_i sin_o
    cos_phi = (l_dot_v - sin_i * sin_o) / np.maximum(cos_i * cos_o, 1e-9)
    cos_half_phi = np.sqrt(np.clip(0.5 * (1.0 + cos_phi), 0.0, 1.0))
    a_r, b_r = params.alpha_r_rad, params.beta_r_rad
    m_r = np.exp(-0.5 * ((theta_h - a_r) / b_r) ** 2)
    m_trt = np.exp(-0.5 * ((theta_h + 1.5 * a_r) / (2.0 * b_r)) ** 2)
    n_r = cos_half_phi
    n_trt = 0.4 + 0.6 * cos_half_phi

    grid, shadow, local = _light_terms(strands, widths, params, l, head)
    ao = np.exp(-params.ao_strength * local)

    var = _strand_variation(S, params)[:, None, :]
    light = params.ambient * ao + params.diffuse * kk_diffuse * shadow  # (S, n)
    diffuse_col = dark + (base * var - dark) * light[..., None]
    spec = (params.specular_r * (m_r * n_r)[..., None] * high
            + params.specular_trt * (m_trt * n_trt)[..., None] * trt_tint * var)
    rgb = diffuse_col + spec * (shadow * (0.5 + 0.5 * ao))[..., None]
    # soft shoulder instead of a hard clip, so bright highlights keep their hue
    rgb = rgb / (1.0 + np.maximum(rgb - 0.8, 0.0))
    out = linear_to_srgb(rgb)
    return (out, grid) if return_grid else out


SKIN_SRGB = (0.80, 0.62, 0.52)


def shade_head(head: Any, light_dir: Any, *, skin_srgb=SKIN_SRGB, ambient: float = 0.35,
               hair_grid: _Grid | None = None, params: HairShading | None = None) -> np.ndarray:
    """Plain skin lit by the directional light: (V, 3) sRGB vertex colours of the head mesh.

    Lambert with a soft wrap, ambient ``ambient``, and the hair's shadow when ``hair_grid`` (from
    :func:`shade_strands` with ``return_grid=True``) is given.
    """
    params = params or HairShading()
    l = _unit(light_dir, "light_dir").ravel()
    normals = np.asarray(head.vertex_normals, dtype=np.float64)
    lam = np.clip((normals @ l + 0.15) / 1.15, 0.0, 1.0)
    if hair_grid is not None:
        lam = lam * _transmittance(hair_grid, np.asarray(head.vertices, dtype=np.float64), params)
    albedo = srgb_to_linear(_check_rgb("skin_srgb", skin_srgb))
    return linear_to_srgb(albedo * (ambient + (1.0 - ambient) * lam)[:, None])
