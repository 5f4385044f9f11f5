"""Hostile inputs, one seed each, and the judge of what came out (issue 14 fuzz suite).

Each ``*_case(rng)`` builds one random hostile input; each ``check_*(...)`` runs it through
photohair and returns ``None`` when the outcome is acceptable (a result that is right, or one of
photohair's own errors) or a short text describing the escape (any other exception, a NaN, a
``converged`` flag that is wrong).  The hypothesis tests (``test_fuzz.py``) draw the seeds;
``benchmarks/fuzz_escapes.py`` runs many seeds per category and counts escapes, against any
checkout (so the counts before and after a fix come from the same cases).  Only
``photohair.errors.PhotohairError`` is imported from the package, so old checkouts run it too.
"""

from __future__ import annotations

import copy
import io
import json
import math
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
SAMPLES = ROOT / "samples"

_WEIRD = [None, True, False, 0, -1, 1, 2, 3, 2 ** 63, 2 ** 64, 10 ** 30, -10 ** 30, 0.5, -0.0,
          1e-300, 1e300, -1e300, 1e308, "", "x", "1", [], {}, [0], [0, 1], [0, 1, 2],
          [[0, 0]], [[0, 0], [0, 0]], [["a", 1], [0, 1]], {"a": 1}, [1e300, 1e300],
          [[1e300, -1e300], [0, 1]], "é" * 3, 7 ** 200]


def _escape(exc: BaseException) -> str | None:
    from photohair.errors import PhotohairError
    if isinstance(exc, PhotohairError):
        return None
    return f"{type(exc).__name__}: {str(exc)[:160]}"


# --------------------------------------------------------------------------------------------
# project JSON


def _paths(node, prefix=()):
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node[:6]):
            yield from _paths(v, prefix + (i,))


def project_case(rng: np.random.Generator) -> dict:
    """A sample project dict with 1-3 random mutations (replace, delete, add, shuffle)."""
    names = sorted(p.name for p in SAMPLES.glob("*.project.json"))
    data = json.loads((SAMPLES / names[rng.integers(len(names))]).read_text())
    for _ in range(int(rng.integers(1, 4))):
        paths = list(_paths(data))[1:]
        path = paths[int(rng.integers(len(paths)))]
        parent = data
        for k in path[:-1]:
            parent = parent[k]
        key = path[-1]
        op = int(rng.integers(4))
        weird = copy.deepcopy(_WEIRD[int(rng.integers(len(_WEIRD)))])
        if op == 0 or not isinstance(parent, (dict, list)):
            parent[key] = weird
        elif op == 1:
            del parent[key]
        elif op == 2 and isinstance(parent, dict):
            parent["x_" + str(rng.integers(100))] = weird
        elif isinstance(parent[key], (int, float)) and not isinstance(parent[key], bool):
            parent[key] = parent[key] * float(10 ** rng.uniform(-12, 12)) * rng.choice([-1, 1])
        else:
            parent[key] = weird
    return data


def check_project(data: dict) -> str | None:
    """Loading a mutated project: a Project whose settings the build can use, or an error."""
    from photohair.io import project_from_dict
    try:
        p = project_from_dict(data, base_dir=str(SAMPLES))
    except Exception as exc:  # noqa: BLE001 - judging what escapes
        return _escape(exc)
    s = p.settings
    if s.guides < 3:
        return f"accepted guides={s.guides}, which the build refuses (n_roots >= 3)"
    if s.strands < 1:
        return f"accepted strands={s.strands}, which fails after the whole solve"
    if s.elements < 2:
        return f"accepted elements={s.elements}, which solve_statics refuses"
    if s.seed * 100003 + 1000 >= 2 ** 63 and not _seed_safe():
        return f"accepted seed={s.seed}, which overflows the build's per-strand seeds"
    fs = p.face_sphere
    if fs is not None and not (fs.radius_m <= 100.0 and max(map(abs, fs.center_m)) <= 1e3):
        return f"accepted face sphere radius {fs.radius_m:g} m, centre {fs.center_m}"
    for st in p.strokes:
        if np.abs(st.points).max() > 1e3:
            return f"accepted stroke points of {np.abs(st.points).max():.3g} m"
    return None


def _seed_safe() -> bool:
    import inspect

    from photohair.style import hairstyle
    return "% 2 ** 63" in inspect.getsource(hairstyle)


# --------------------------------------------------------------------------------------------
# strokes


def stroke_case(rng: np.random.Generator):
    """A random stroke: scribbles, spirals, duplicates, huge/tiny scales, NaN, odd shapes."""
    kind = int(rng.integers(9))
    n = int(rng.integers(0, 400))
    t = np.linspace(0.0, 1.0, max(n, 1))
    scale = float(10 ** rng.uniform(-7, 1))
    if kind == 0:  # random walk
        pts = np.cumsum(rng.normal(0, scale / max(n, 1) ** 0.5, (n, 2)), axis=0)
    elif kind == 1:  # spiral / curl
        turns = rng.uniform(0.2, 12)
        r = scale * (0.1 + rng.uniform(0, 0.3))
        pts = np.stack([r * np.cos(2 * np.pi * turns * t), -scale * t
                        + r * np.sin(2 * np.pi * turns * t)], 1)
    elif kind == 2:  # constant with duplicates
        pts = np.repeat(rng.normal(0, scale, (max(n // 20, 1), 2)), 20, axis=0)
    elif kind == 3:  # straight line, possibly tiny steps
        pts = np.stack([0 * t, -scale * t], 1)
    elif kind == 4:  # with NaN or inf
        pts = rng.normal(0, scale, (max(n, 3), 2))
        pts[int(rng.integers(len(pts)))] = rng.choice([np.nan, np.inf, -np.inf])
    elif kind == 5:  # closed loop
        pts = scale * np.stack([np.cos(2 * np.pi * t), np.sin(2 * np.pi * t)], 1)
    elif kind == 6:  # wrong shape
        return rng.normal(0, 1, tuple(int(x) for x in rng.integers(0, 4, int(rng.integers(1, 4)))))
    elif kind == 7:  # zig-zag
        pts = np.stack([scale * 0.05 * ((np.arange(len(t)) % 2) - 0.5), -scale * t], 1)
    else:  # densely sampled (a tablet at full rate): steps under the 1 um duplicate tolerance
        m = int(rng.integers(100_000, 400_000))
        t = np.linspace(0.0, 1.0, m)
        length = rng.uniform(0.03, 0.3)
        pts = np.stack([0.1 * length * np.sin(rng.uniform(1, 12) * t), -length * t], 1)
    return pts


def _spread_m(points) -> float:
    """Largest extent of a finite (n, 2) stroke, metres (0 for anything else)."""
    try:
        a = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError):
        return 0.0
    if a.ndim != 2 or a.shape[1] != 2 or len(a) == 0 or not np.all(np.isfinite(a)):
        return 0.0
    return float(np.max(a.max(axis=0) - a.min(axis=0)))


def check_stroke(points) -> str | None:
    """infer_strand: finite parameters, a finite strand, or a photohair error."""
    from photohair.sketch import infer_strand
    try:
        inf = infer_strand(points)
    except Exception as exc:  # noqa: BLE001
        why = _escape(exc)
        if (why is None and "distinct point" in str(exc) and _spread_m(points) > 0.01
                and len(np.unique(np.asarray(points), axis=0)) >= 3):
            return f"a {_spread_m(points) * 1e3:.0f} mm stroke refused: {str(exc)[:80]}"
        return why
    p = inf.params
    vals = [p.length_m, p.curvature_per_m, p.ellipticity, p.young_modulus_pa, p.density_kg_m3]
    if not all(math.isfinite(v) for v in vals):
        return f"non-finite inferred parameters {vals}"
    pts = getattr(inf, "points_m", None)
    if pts is not None and not np.all(np.isfinite(pts)):
        return "NaN in the inferred strand"
    return None


# --------------------------------------------------------------------------------------------
# solver parameters


def solver_case(rng: np.random.Generator) -> dict:
    """Random solve_statics arguments: extreme physics and odd option types."""
    def num(lo, hi):
        return float(10 ** rng.uniform(lo, hi))

    params = dict(length_m=num(-5, 1.5), curvature_per_m=float(rng.choice([0.0, num(-1, 4)])),
                  ellipticity=float(rng.uniform(0, 0.59)), young_modulus_pa=num(0, 13),
                  density_kg_m3=num(-2, 5), radius_m=num(-7, -2))
    if rng.random() < 0.15:  # absurd values
        params[str(rng.choice(list(params)))] = float(rng.choice([1e300, 1e-300, -1.0, np.nan]))
    kw = {}
    if rng.random() < 0.3:
        kw["seed"] = [-1, 2 ** 70, "x", 1.5, 7, int(rng.integers(2 ** 62))][rng.integers(6)]
    if rng.random() < 0.2:
        kw["elements"] = [None, "x", 2.5, 1, 2, 5, 1001, True][rng.integers(8)]
    if rng.random() < 0.2:
        kw["gravity"] = [(0, -1e200, 0), (0, 0, 0), (np.nan, 0, 0), (0, -9.81), "down",
                         (0, -50.0, 3.0)][rng.integers(6)]
    if rng.random() < 0.15:
        kw["perturbation"] = [np.nan, -1.0, 0.0, 1e-3, 10.0][rng.integers(5)]
    theta, phi = rng.uniform(-np.pi, np.pi), rng.uniform(0, np.pi)
    direction = [np.sin(phi) * np.cos(theta), np.cos(phi), np.sin(phi) * np.sin(theta)]
    sphere = rng.random() < 0.3
    return {"params": params, "kw": kw, "direction": direction, "sphere": sphere,
            "seed": int(rng.integers(2 ** 31))}


def check_solver(case: dict) -> str | None:
    """solve_statics: a photohair error, or finite shapes whose converged flags are true."""
    from photohair.strand import SphereObstacle, StrandParams, solve_statics, strand_energies
    try:
        p = StrandParams(**case["params"])
        obstacles = (SphereObstacle((0.0, -0.1, 0.0), 0.09),) if case["sphere"] else ()
        r = solve_statics(p, [[0.0, 0.0, 0.0]], [case["direction"]], obstacles=obstacles,
                          **case["kw"])
    except Exception as exc:  # noqa: BLE001
        return _escape(exc)
    if not (np.all(np.isfinite(r.points)) and np.isfinite(r.energy[0])):
        return "NaN or inf in a solved strand"
    if not r.converged[0]:
        return None
    if r.iterations[0] == 0:
        return "converged after 0 iterations (the start shape)"
    # converged must mean a local minimum: no descent along small random changes
    rng = np.random.default_rng(case["seed"])
    kscale = max(p.curvature_per_m, 1.0 / p.length_m)
    unit = p.stiffness_nm2[0] * kscale ** 2 * p.length_m
    g = case["kw"].get("gravity", (0.0, -9.81, 0.0))
    for _ in range(3):
        v = rng.standard_normal(r.curvatures.shape)
        for sign in (1.0, -1.0):
            e, _ = strand_energies(p, [[0.0, 0.0, 0.0]], [case["direction"]],
                                   r.curvatures + sign * 1e-3 * kscale * v, gravity=g,
                                   obstacles=obstacles)
            if e[0] < r.energy[0] - 1e-7 * unit - 1e-10 * abs(r.energy[0]):
                return (f"converged but not a minimum: energy drops by "
                        f"{(r.energy[0] - e[0]) / unit:.3g} x EI k^2 L (gamma "
                        f"{p.gravity_parameter:.3g})")
    return None


# --------------------------------------------------------------------------------------------
# photos


def photo_case(rng: np.random.Generator) -> bytes:
    """Bytes of a hostile image file: odd modes, 16 bit, corrupt, truncated, bombs, not images."""
    from PIL import Image
    kind = int(rng.integers(7))
    w, h = (int(x) for x in rng.integers(1, 300, 2))
    buf = io.BytesIO()
    if kind == 0:  # odd modes
        mode = ["1", "L", "P", "LA", "PA", "I;16", "I", "F", "CMYK", "RGBA", "YCbCr"][
            rng.integers(11)]
        im = Image.new(mode if mode != "PA" else "P", (w, h))
        fmt = "TIFF" if mode in ("I", "F", "CMYK", "YCbCr", "I;16") else "PNG"
        if mode in ("CMYK", "YCbCr"):
            fmt = "JPEG"
        im.save(buf, format=fmt)
        return buf.getvalue()
    if kind == 1:  # a valid PNG, then truncated or bit-flipped
        Image.fromarray(rng.integers(0, 255, (h, w, 3), dtype=np.uint8)).save(buf, format="PNG")
        data = bytearray(buf.getvalue())
        if rng.random() < 0.5:
            return bytes(data[:int(rng.integers(1, len(data)))])
        for _ in range(int(rng.integers(1, 20))):
            data[int(rng.integers(len(data)))] = int(rng.integers(256))
        return bytes(data)
    if kind == 2:  # a header claiming a huge image (decompression bomb)
        import struct
        import zlib
        wh = (int(rng.choice([60000, 100000, 2 ** 31 - 1])), int(rng.choice([60000, 100000])))
        ihdr = struct.pack(">IIBBBBB", wh[0], wh[1], 8, 2, 0, 0, 0)
        chunk = lambda t, d: (struct.pack(">I", len(d)) + t + d  # noqa: E731
                              + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF))
        return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr)
                + chunk(b"IDAT", zlib.compress(b"\0" * 100)) + chunk(b"IEND", b""))
    if kind == 3:  # random bytes
        return rng.integers(0, 256, int(rng.integers(0, 2000)), dtype=np.uint8).tobytes()
    if kind == 4:  # formats we do not take
        im = Image.new("RGB", (min(w, 256), min(h, 256)))
        im.save(buf, format=["GIF", "BMP", "ICO", "PPM"][rng.integers(4)])
        return buf.getvalue()
    if kind == 5:  # 16-bit colour PNG
        arr = rng.integers(0, 65535, (h, w, 3), dtype=np.uint16)
        import cv2
        ok, enc = cv2.imencode(".png", arr)
        return enc.tobytes()
    # EXIF orientation JPEG
    im = Image.fromarray(rng.integers(0, 255, (h, w, 3), dtype=np.uint8))
    exif = Image.Exif()
    exif[0x0112] = int(rng.integers(0, 10))
    im.save(buf, format="JPEG", exif=exif.tobytes())
    return buf.getvalue()


def check_photo(data: bytes) -> str | None:
    """load_photo: (H, W, 3) uint8 pixels, or a photohair error."""
    from photohair.photo import load_photo
    with tempfile.TemporaryDirectory() as d:
        f = Path(d) / "photo.img"
        f.write_bytes(data)
        try:
            ph = load_photo(f)
        except Exception as exc:  # noqa: BLE001
            return _escape(exc)
    rgb = ph.rgb
    if rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] != 3 or 0 in rgb.shape:
        return f"photo pixels of dtype {rgb.dtype} shape {rgb.shape}"
    return None


CATEGORIES = {
    "project JSON mutations": (project_case, check_project),
    "random strokes": (stroke_case, check_stroke),
    "solver parameters": (solver_case, check_solver),
    "photos (corrupt, huge, odd modes)": (photo_case, check_photo),
}
