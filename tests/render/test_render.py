"""render_hair: pixel-exact mask and depth on simple geometry, IoU on strands, alpha, sizes."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from photohair.errors import ParameterError
from photohair.render import OrbitCamera, RegisteredCamera, SideViewCamera, render_hair

from .conftest import quad_head

# 100 x 100 pixels over 0.2 m: 2 mm pixels, pixel i spans z = -0.1 + [i, i + 1] * 0.002
CAM = SideViewCamera(-0.1, 0.1, -0.1, 0.1, 100, 100)


def _horizontal_strand(y_m, z0_m, z1_m, x_m):
    return np.array([[[x_m, y_m, z0_m], [x_m, y_m, z1_m]]])


def test_side_view_mask_and_depth_pixel_exact():
    # a ribbon along +z at y = 0.01 m, 8 mm wide: rows covering y in [0.006, 0.014], i.e. 4 rows
    strands = _horizontal_strand(0.010, -0.050, 0.030, 0.0123)
    res = render_hair(strands, CAM, widths_m=0.008, supersample=1, min_width_px=0.0)
    expected = np.zeros((100, 100), bool)
    rows = slice(int(round((0.1 - 0.014) / 0.002)), int(round((0.1 - 0.006) / 0.002)))
    cols = slice(int(round((-0.05 + 0.1) / 0.002)), int(round((0.03 + 0.1) / 0.002)))
    expected[rows, cols] = True
    assert np.array_equal(res.hair_mask, expected)
    np.testing.assert_allclose(res.depth_m[expected], 0.0123 + CAM.distance_m, atol=1e-4)
    assert np.all(np.isinf(res.depth_m[~expected]))
    assert res.depth_m.dtype == np.float32


def test_head_occludes_hair_in_mask():
    strands = _horizontal_strand(0.010, -0.050, 0.030, 0.02)
    head = quad_head(-0.03, (0.0, 0.05), (-0.05, 0.05))  # closer to the camera (at -X)
    res = render_hair(strands, CAM, head=head, widths_m=0.008, supersample=1, min_width_px=0.0)
    cols_hidden = slice(50, 65)  # z in [0, 0.03]
    assert not res.hair_mask[:, cols_hidden].any()
    assert res.hair_mask[:, 25:50].sum() == 4 * 25
    np.testing.assert_allclose(res.depth_m[40:60, 52:70], -0.03 + CAM.distance_m, atol=1e-4)
    assert np.all(res.rgba[40:60, 52:70, 3] == 255)


def test_perspective_mask_and_depth():
    cam = OrbitCamera(-math.pi / 2, 0.0, 0.8, 120, 90, yfov_rad=math.radians(20))  # at -X
    x = 0.05
    strands = _horizontal_strand(0.004, -0.03, 0.025, x)
    w = 0.01
    res = render_hair(strands, cam, widths_m=w, supersample=1, min_width_px=0.0)
    # analytic: the ribbon is a rectangle parallel to the image plane at depth 0.85 m
    corners = cam.project(np.array([[x, 0.004 + w / 2, -0.03], [x, 0.004 - w / 2, 0.025]]))
    (x0, y0), (x1, y1) = corners
    xs, ys = np.meshgrid(np.arange(120), np.arange(90))
    expected = (xs >= x0) & (xs < x1) & (ys >= y0) & (ys < y1)
    assert np.array_equal(res.hair_mask, expected)
    np.testing.assert_allclose(res.depth_m[expected], 0.8 + x, atol=1e-4)


def _rasterise_strands(cam, strands, width_m):
    """Independent reference: pixel centres within half the width of a projected segment."""
    img = np.zeros((cam.height_px, cam.width_px), bool)
    px = cam.project(strands)
    wpx = width_m / cam.pixel_size_m(strands)
    for s in range(len(strands)):
        for i in range(strands.shape[1] - 1):
            a, b = px[s, i], px[s, i + 1]
            h = 0.5 * wpx[s, i]
            lo = np.floor(np.minimum(a, b) - h).astype(int).clip(0)
            hi = np.ceil(np.maximum(a, b) + h).astype(int) + 1
            xs, ys = np.meshgrid(np.arange(lo[0], min(hi[0], cam.width_px)),
                                 np.arange(lo[1], min(hi[1], cam.height_px)))
            q = np.stack([xs, ys], -1) - a
            d = b - a
            t = np.clip((q @ d) / max(d @ d, 1e-12), 0.0, 1.0)
            dist = np.linalg.norm(q - t[..., None] * d, axis=-1)
            img[ys, xs] |= dist <= h
    return img


@pytest.mark.parametrize("which", ["side", "orbit", "registered"])
def test_hair_mask_matches_projected_strands(wavy_strands, which):
    if which == "side":
        cam = SideViewCamera.framing(wavy_strands, 256, 256)
    elif which == "registered":
        cam = RegisteredCamera(1100.0, 0.25, (140.0, 90.0), True, 256, 240)
    else:
        cam = OrbitCamera(-1.2, 0.3, 0.7, 256, 256, target_m=tuple(wavy_strands.reshape(-1, 3).mean(0)))
    w = 0.0016
    res = render_hair(wavy_strands, cam, widths_m=w)
    ref = _rasterise_strands(cam, wavy_strands, w)
    iou = (res.hair_mask & ref).sum() / (res.hair_mask | ref).sum()
    assert iou > 0.95, iou


def test_background_transparent_and_hair_opaque(wavy_strands, head_mesh):
    cam = SideViewCamera.framing(np.concatenate([wavy_strands.reshape(-1, 3), head_mesh.vertices]),
                                 200, 200)
    res = render_hair(wavy_strands, cam, head=head_mesh, widths_m=0.002)
    drawn = res.hair_mask | np.isfinite(res.depth_m)
    # nothing drawn (no hair, no head) within a 1-pixel margin -> alpha exactly 0
    near = cv2.dilate(drawn.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    assert np.all(res.rgba[~near, 3] == 0)
    assert np.all(res.rgba[~near, :3] == 0)
    inner = cv2.erode(drawn.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    assert inner.sum() > 1000
    # opaque inside (a few pixels of thin crossings may differ between the 2x colour pass and the
    # 1x mask pass)
    assert np.mean(res.rgba[inner, 3] == 255) > 0.999
    assert res.rgba.dtype == np.uint8 and res.rgba.shape == (200, 200, 4)


def test_supersampling_gives_soft_edges(wavy_strands):
    cam = SideViewCamera.framing(wavy_strands, 128, 128)
    hard = render_hair(wavy_strands, cam, widths_m=0.0012, supersample=1)
    soft = render_hair(wavy_strands, cam, widths_m=0.0012, supersample=2)
    partial = lambda a: np.mean((a > 0) & (a < 255))  # noqa: E731
    mid = render_hair(wavy_strands, cam, widths_m=0.0012, supersample=1.5)
    assert partial(hard.rgba[..., 3]) == 0.0
    assert partial(soft.rgba[..., 3]) > 0.01
    assert partial(mid.rgba[..., 3]) > 0.01
    # the same coverage whatever the supersampling (within a few per cent)
    cov = [r.rgba[..., 3].astype(float).sum() for r in (hard, soft, mid)]
    np.testing.assert_allclose(cov[1:], cov[0], rtol=0.08)


def _resolved_by_definition(color, width, height):
    """The colour pass averaged to the output with premultiplied alpha (cv2 INTER_AREA over the
    whole pass), then un-premultiplied and rounded: what the render's output is defined as."""
    prem = color.astype(np.float32)
    prem[..., :3] *= prem[..., 3:4] / 255.0
    if prem.shape[:2] != (height, width):
        prem = cv2.resize(prem, (width, height), interpolation=cv2.INTER_AREA)
    alpha = prem[..., 3:4]
    rgb = np.where(alpha > 0, prem[..., :3] * 255.0 / np.maximum(alpha, 1e-6), 0.0)
    return np.clip(np.rint(np.concatenate([rgb, alpha], axis=-1)), 0, 255).astype(np.uint8)


def test_resolve_on_the_drawn_box_is_the_whole_pass_average():
    """The render resolves its supersampled pass only over the box of drawn pixels (and skips
    the average without supersampling): the same bytes as the definition over the whole pass."""
    from photohair.render.render import _resolve

    c, a = np.meshgrid(np.arange(256), np.arange(256))  # every colour value with every alpha
    every = np.stack([c, 255 - c, c // 2, a], -1).astype(np.uint8)
    assert np.array_equal(_resolve(every, 256, 256), _resolved_by_definition(every, 256, 256))
    assert _resolve(every, 256, 256).dtype == _resolve(every, 128, 128).dtype == np.uint8
    rng = np.random.default_rng(0)
    for h, w, k in [(8, 8, 2), (30, 20, 2), (33, 17, 3), (64, 64, 4), (50, 40, 1), (96, 128, 2)]:
        for _ in range(10):
            col = np.zeros((h * k, w * k, 4), np.uint8)
            y0, x0 = rng.integers(0, h * k), rng.integers(0, w * k)
            y1, x1 = y0 + rng.integers(1, h * k - y0 + 1), x0 + rng.integers(1, w * k - x0 + 1)
            col[y0:y1, x0:x1] = rng.integers(0, 256, (y1 - y0, x1 - x0, 4))
            col[..., :3][rng.random(col.shape[:2]) < 0.2] = rng.integers(0, 256, 3)  # colour at alpha 0
            assert np.array_equal(_resolve(col, w, h), _resolved_by_definition(col, w, h)), (h, w, k)
    for hc, wc, h, w in [(45, 31, 30, 20), (100, 100, 64, 64)]:  # not a whole number of times
        col = rng.integers(0, 256, (hc, wc, 4)).astype(np.uint8)
        col[::3, ::2, 3] = 0
        assert np.array_equal(_resolve(col, w, h), _resolved_by_definition(col, w, h))


@pytest.mark.slow
def test_largest_size(wavy_strands):
    cam = SideViewCamera.framing(wavy_strands, 4096, 4096)
    res = render_hair(wavy_strands[:5], cam, widths_m=0.001, supersample=1)
    assert res.rgba.shape == (4096, 4096, 4) and res.hair_mask.shape == (4096, 4096)
    assert res.hair_mask.sum() > 1000
    assert np.array_equal(res.hair_mask, res.rgba[..., 3] > 0)


def test_bad_input_errors(wavy_strands):
    with pytest.raises(ParameterError, match="shape"):
        render_hair(np.zeros((3, 3)), CAM)
    bad = wavy_strands.copy()
    bad[0, 3, 1] = np.nan
    with pytest.raises(ParameterError, match="NaN"):
        render_hair(bad, CAM)
    with pytest.raises(ParameterError, match="widths_m"):
        render_hair(wavy_strands, CAM, widths_m=np.ones(7))
    with pytest.raises(ParameterError, match="widths_m"):
        render_hair(wavy_strands, CAM, widths_m=-1.0)
    with pytest.raises(ParameterError, match="supersample"):
        render_hair(wavy_strands, CAM, supersample=9)
    with pytest.raises(ParameterError, match="camera"):
        render_hair(wavy_strands, object())
    with pytest.raises(ParameterError, match="light_dir"):
        render_hair(wavy_strands, CAM, light_dir=(0, 0, 0))


def test_preview_without_mask_pass(wavy_strands):
    cam = SideViewCamera.framing(wavy_strands, 64, 64)
    full = render_hair(wavy_strands, cam, widths_m=0.002)
    quick = render_hair(wavy_strands, cam, widths_m=0.002, with_mask=False)
    assert quick.hair_mask is None and quick.depth_m is None
    assert np.array_equal(quick.rgba, full.rgba)


def test_one_draw_call_for_all_strands(wavy_strands, head_mesh, monkeypatch):
    """All strands are one primitive: each pass issues one draw for the hair, one for the head."""
    import pyrender.renderer as prr

    calls = []
    real = prr.glDrawElementsInstanced

    def counting(mode, count, *args):
        calls.append(int(count))
        return real(mode, count, *args)

    monkeypatch.setattr(prr, "glDrawElementsInstanced", counting)
    cam = SideViewCamera.framing(wavy_strands, 64, 64)
    render_hair(wavy_strands, cam, head=head_mesh, widths_m=0.002)
    S, n = wavy_strands.shape[:2]
    hair_indices = 3 * 2 * S * (n - 1)
    assert sorted(calls) == sorted([hair_indices, 3 * len(head_mesh.faces)] * 2)


def test_width_height_override_keeps_the_view(wavy_strands):
    cam = OrbitCamera(-1.0, 0.2, 0.7, 64, 48, target_m=tuple(wavy_strands.reshape(-1, 3).mean(0)))
    small = render_hair(wavy_strands, cam, widths_m=0.003, supersample=1)
    big = render_hair(wavy_strands, cam, widths_m=0.003, supersample=1, width=128, height=96)
    assert big.rgba.shape == (96, 128, 4)
    # the same picture at twice the resolution: the masks agree after downsampling
    down = big.hair_mask.reshape(48, 2, 64, 2).mean(axis=(1, 3)) >= 0.5
    assert (down & small.hair_mask).sum() / (down | small.hair_mask).sum() > 0.85


@pytest.mark.parametrize("which", ["side", "orbit"])
def test_sample_project_strands_mask_matches_projection(which):
    """Real render strands (a sample project's hairstyle): mask vs own projection, IoU > 0.95."""
    import pathlib

    data = pathlib.Path(__file__).resolve().parents[1] / "data" / "strands" / "long_wavy_1000.npz"
    strands = np.load(data)["strands_m"].astype(np.float64)
    pts = strands.reshape(-1, 3)
    if which == "side":
        cam = SideViewCamera.framing(pts, 384, 384)
    else:
        cam = OrbitCamera(-0.8, 0.2, 1.4, 384, 384, target_m=tuple(0.5 * (pts.min(0) + pts.max(0))),
                          yfov_rad=0.4)
    w = 3.0 * float(np.median(cam.pixel_size_m(pts)))  # 3 pixels wide
    sub = strands[::4]  # a quarter, to keep the Python reference rasteriser fast
    ref = _rasterise_strands(cam, sub, w)
    ours = render_hair(sub, cam, widths_m=w, supersample=1).hair_mask
    iou = (ours & ref).sum() / (ours | ref).sum()
    assert iou > 0.95, iou


@pytest.mark.parametrize("reverse", [False, True])
def test_hair_on_the_head_at_equal_depth_wins_whatever_the_node_order(reverse, monkeypatch):
    # pyrender draws the nodes of a scene in the order of a set (by hash: object id, which
    # differs from process to process), and where the hair's roots meet the head at equal depth
    # the first drawn wins: both passes draw hair, head and scalp cap from one node in that
    # order, so the hair wins in either node order (the mask pass, drawn node by node, lost
    # 60 of these 160 hair pixels in one of them)
    import itertools

    import pyrender

    count = itertools.count()

    def hashed(node):  # the nodes' set order: creation order, or its reverse
        if "_order" not in node.__dict__:
            node.__dict__["_order"] = next(count)
        return 1000 - node._order if reverse else node._order

    monkeypatch.setattr(pyrender.Node, "__hash__", hashed, raising=False)
    strands = _horizontal_strand(0.010, -0.050, 0.030, 0.02)
    head = quad_head(0.02, (0.0, 0.05), (-0.05, 0.05))  # in the ribbon's plane, facing the camera
    res = render_hair(strands, CAM, head=head, widths_m=0.008, supersample=1, min_width_px=0.0)
    expected = np.zeros((100, 100), bool)
    expected[43:47, 25:65] = True  # y in [0.006, 0.014], z in [-0.05, 0.03]
    assert np.array_equal(res.hair_mask, expected)
    hair, skin = res.rgba[45, 55, :3].astype(int), res.rgba[30, 55, :3].astype(int)
    assert np.abs(hair - skin).sum() > 60  # the colour pass shows the hair there too
