"""A draw touches only its quad's bounding box: the windowed draw writes exactly the codes a
full-target pass writes (coverage under the pixel-centre and top-left rules, helper pixels,
LOD from 2x2 differences, blending), checked against the full-target path itself."""

import numpy as np
import pytest
from hypothesis import given, strategies as st

import retrogpu as rg
from retrogpu.pipeline import device as device_mod
from retrogpu.pipeline.blend import BlendState
from retrogpu.pipeline.raster import QuadGrid, bounding_window, rasterize_quad

W, H = 13, 9          # odd sizes: the padded column/row must be handled
# texld through a mipmapped texture: the LOD comes from the 2x2 quad's differences, so a window
# that split a quad would change the bits.
MIP_SHADER = rg.shader("ps_2_0\ndcl t0\ndcl v0\ndcl_2d s0\ntexld r0, t0, s0\nmul r0, r0, v0\nmov oC0, r0\n")

# edges on pixel centres (integers, halves: top-left ties), fractional, and off the target
COORD = st.one_of(st.sampled_from([-3.0, -0.5, 0.0, 0.5, 1.0, 2.0, 4.5, 6.0, 8.0, 8.5, 12.0, 13.0, 16.0]),
                  st.floats(-4.0, 17.0, allow_nan=False, width=32))


def _texture():
    rng = np.random.default_rng(3)
    return rg.Texture.from_array(rng.random((16, 16, 4)), format="A8R8G8B8", mips=True)


def _draw(positions, *, full, centre, blend, pretransformed):
    with pytest.MonkeyPatch.context() as mp:
        if full:       # the full-target pass (what every draw did before windowing)
            mp.setattr(device_mod, "bounding_window", lambda pos, w, h, **kw: (0, 0, w + (w & 1), h + (h & 1)))
        return _draw_on(positions, centre=centre, blend=blend, pretransformed=pretransformed)


def _draw_on(positions, *, centre, blend, pretransformed):
    dev = rg.Device(W, H, precision="r300", format="A8R8G8B8", pixel_center=centre)
    dev.clear((0.25, 0.5, 0.75, 0.5))
    dev.set_pixel_shader(MIP_SHADER)
    dev.set_texture(0, _texture())
    dev.set_sampler(0, filter="linear", mip="linear", address="wrap")
    if blend:
        dev.set_render_state(blend=BlendState(src="SRCALPHA", dst="INVSRCALPHA"))
    uv = [(0.0, 2.0), (0.0, 0.0), (3.0, 2.0), (3.0, 0.0)]
    diffuse = [(1, 0, 0, 0.25), (0, 1, 0, 0.5), (0, 0, 1, 0.75), (1, 1, 1, 1)]
    dev.draw_quad(positions, texcoords={0: uv}, diffuse=diffuse, pretransformed=pretransformed)
    return dev.target.texels


@given(xs=st.lists(COORD, min_size=4, max_size=4), ys=st.lists(COORD, min_size=4, max_size=4),
       centre=st.sampled_from(["d3d9", "gl"]), blend=st.booleans(), axis=st.booleans())
def test_windowed_draw_equals_full_target_draw(xs, ys, centre, blend, axis):
    if axis:       # an axis-aligned rectangle (edges exactly on pixel centres are the common case)
        x0, x1 = sorted(xs[:2])
        y0, y1 = sorted(ys[:2])
        pos = [(x0, y1, 0, 1), (x0, y0, 0, 1), (x1, y1, 0, 1), (x1, y0, 0, 1)]
    else:
        pos = [(x, y, 0, 1) for x, y in zip(xs, ys)]
    full = _draw(pos, full=True, centre=centre, blend=blend, pretransformed=True)
    win = _draw(pos, full=False, centre=centre, blend=blend, pretransformed=True)
    assert np.array_equal(full, win)


def test_clip_space_and_perspective_quad():
    pos = [(-0.7, -0.3, 0, 1.0), (-0.5, 0.6, 0, 2.0), (0.2, -0.5, 0, 1.5), (0.4, 0.3, 0, 0.5)]
    full = _draw(pos, full=True, centre="d3d9", blend=False, pretransformed=False)
    win = _draw(pos, full=False, centre="d3d9", blend=False, pretransformed=False)
    assert np.array_equal(full, win)
    assert (full != _draw([(5, 5, 0, 1)] * 4, full=True, centre="d3d9", blend=False, pretransformed=True,
)).any()      # the quad did draw something


@given(xs=st.lists(COORD, min_size=4, max_size=4), ys=st.lists(COORD, min_size=4, max_size=4),
       centre=st.sampled_from(["d3d9", "gl"]))
def test_window_holds_every_covered_pixel_in_whole_quads(xs, ys, centre):
    pos = [(x, y, 0, 1) for x, y in zip(xs, ys)]
    x0, y0, x1, y1 = bounding_window(pos, W, H, pretransformed=True, pixel_center=centre)
    assert x0 % 2 == y0 % 2 == x1 % 2 == y1 % 2 == 0
    assert 0 <= x0 < x1 <= W + 1 and 0 <= y0 < y1 <= H + 1
    grid = QuadGrid(W, H)
    ras = rasterize_quad(grid, pos, {}, pretransformed=True, pixel_center=centre)
    cx, cy = grid.xs[ras.covered], grid.ys[ras.covered]
    assert ((cx >= x0) & (cx < x1) & (cy >= y0) & (cy < y1)).all()
    # and it is the bounding box of the vertices (+ 1-pixel margin, rounded out to quads)
    off = 0.5 if centre == "gl" else 0.0
    assert x1 - x0 <= max(np.ceil(max(xs) - off) - np.floor(min(xs) - off) + 3 + 2, 2)


def test_small_quad_runs_only_its_window():
    dev = rg.Device(256, 128, format="A8R8G8B8")
    dev.set_pixel_shader(rg.shader("ps_2_0\ndcl v0\nmov oC0, v0\n"))
    dev.draw_quad([(10.5, 20.5, 0, 1), (10.5, 10.5, 0, 1), (20.5, 20.5, 0, 1), (20.5, 10.5, 0, 1)],
                  diffuse=(1, 1, 1, 1), pretransformed=True)
    grid = dev.last_draw["grid"]
    assert grid.n <= 16 * 16          # not the 256x128 target
    v = dev.target.values
    assert v[11:21, 11:21].min() == 1.0 and v.sum() == 4 * 100        # pixels 11..20 (top-left rule)
    print(rg.trace(dev, 12, 12))                                         # inside: traceable
    with pytest.raises(rg.Error, match="bounding box"):
        rg.trace(dev, 100, 100)                                          # not drawn by the last draw


def test_decoded_texture_is_converted_once():
    tex = rg.Texture.from_array(np.full((4, 4, 4), 0.5), format="Q8W8V8U8", convention="gl")
    dev = rg.Device(8, 8, precision="nv20")
    dev.set_pixel_shader(rg.shader("ps_1_1\ntex t0\nmov r0, t0\n"))
    dev.set_texture(0, tex)
    full = [(-1, -1), (-1, 1), (1, -1), (1, 1)]
    dev.draw_quad(full, texcoords={0: [(0, 1), (0, 0), (1, 1), (1, 0)]})
    first = dev.last_draw["inputs"].textures[0]
    assert first is not tex and first.convention == "nv"
    dev.draw_quad(full, texcoords={0: [(0, 1), (0, 0), (1, 1), (1, 0)]})
    assert dev.last_draw["inputs"].textures[0] is first
    other = rg.Texture.from_array(np.full((4, 4, 4), -0.5), format="Q8W8V8U8", convention="gl")
    dev.set_texture(0, other)
    dev.draw_quad(full, texcoords={0: [(0, 1), (0, 0), (1, 1), (1, 0)]})
    assert dev.last_draw["inputs"].textures[0] is not first
