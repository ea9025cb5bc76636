"""The Device: quad set-up under the D3D9 / GL pixel-centre rules, state, write masks, executors,
and the slide-13 HILO listing end to end against a hand-computed float64 evaluation."""

import math
from fractions import Fraction as F
from pathlib import Path

import numpy as np
import pytest

import retrogpu as rg

ROOT = Path(__file__).resolve().parents[2]
FULL = [(-1, -1), (-1, 1), (1, -1), (1, 1)]                 # clip space, triangle-strip order
UV = [(0, 1), (0, 0), (1, 1), (1, 0)]
COPY_T0 = rg.shader("ps_2_0\ndcl t0\nmov oC0, t0\n")


def f32(x):
    return np.float32(x)


@pytest.mark.parametrize("executor", ["reference", "fast"])
def test_d3d9_and_gl_pixel_centres(executor):
    w, h = 8, 4
    for centre, off in (("d3d9", 0.0), ("gl", 0.5)):
        dev = rg.Device(w, h, format="A32B32G32R32F", executor=executor, pixel_center=centre)
        dev.set_pixel_shader(COPY_T0)
        dev.draw_quad(FULL, texcoords={0: UV})
        v = dev.target.values
        xs = np.arange(w)
        ys = np.arange(h)
        # D3D9: pixel x samples at screen x, and NDC -1 maps to screen 0 (the half-texel offset)
        assert np.array_equal(v[0, :, 0], f32((xs + off) / w))
        assert np.array_equal(v[:, 0, 1], f32((ys + off) / h))


def test_pretransformed_quad_maps_texels_to_pixels():
    # "Directly mapping texels to pixels": XYZRHW corners at -0.5 give texel centres (x + 0.5)/W
    w, h = 8, 8
    dev = rg.Device(w, h, format="A32B32G32R32F", executor="reference")
    dev.set_pixel_shader(COPY_T0)
    pos = [(-0.5, h - 0.5, 0, 1), (-0.5, -0.5, 0, 1), (w - 0.5, h - 0.5, 0, 1), (w - 0.5, -0.5, 0, 1)]
    dev.draw_quad(pos, texcoords={0: UV}, pretransformed=True)
    v = dev.target.values
    assert np.array_equal(v[3, :, 0], f32((np.arange(w) + 0.5) / w))
    assert np.array_equal(v[:, 2, 1], f32((np.arange(h) + 0.5) / h))   # v grows downwards


def test_top_left_fill_rule():
    # a quad with edges on pixel centres x = 2 and x = 5, y = 1 and y = 3: left/top edges inside,
    # right/bottom edges outside
    dev = rg.Device(8, 6, format="A32B32G32R32F", executor="reference")
    dev.set_pixel_shader(rg.shader("ps_2_0\ndcl v0\nmov oC0, v0\n"))
    dev.clear((0, 0, 0, 0))
    pos = [(2, 3, 0, 1), (2, 1, 0, 1), (5, 3, 0, 1), (5, 1, 0, 1)]
    dev.draw_quad(pos, diffuse=(1, 1, 1, 1), pretransformed=True)
    cov = dev.target.values[..., 0] == 1.0
    want = np.zeros((6, 8), dtype=bool)
    want[1:3, 2:5] = True
    assert np.array_equal(cov, want)


def test_colour_write_enable_and_executors_agree():
    outs = []
    for executor in ("fast", "reference"):
        dev = rg.Device(6, 6, executor=executor)
        dev.set_pixel_shader(rg.shader("ps_1_1\nmov r0, v0\n"))
        dev.clear((0.2, 0.4, 0.6, 0.8))
        dev.set_render_state(color_write_enable="rg")
        dev.draw_quad(FULL, diffuse=[(1, 0, 1, 0), (1, 1, 1, 0), (0, 0, 1, 1), (0, 1, 0, 1)])
        t = dev.target.texels
        # blue and alpha keep the clear colour (codes round(0.6*255) = 153, round(0.8*255) = 204)
        assert np.all(t[..., 2] == 153) and np.all(t[..., 3] == 204)
        outs.append(t.copy())
    assert np.array_equal(outs[0], outs[1])


def test_projected_texture_stage_state():
    tex = rg.Texture.from_array(np.arange(16 * 16 * 4).reshape(16, 16, 4) % 251 / 255.0, format="A8R8G8B8")
    prog = rg.shader("ps_1_1\ntex t0\nmov r0, t0\n")
    q = 2.0
    res = []
    for projected, coord in ((True, (0.25 * q, 0.75 * q, 0.0, q)), (False, (0.25, 0.75, 0.0, 1.0))):
        dev = rg.Device(4, 4, executor="reference")
        dev.set_texture(0, tex)
        dev.set_sampler(0, filter="point", address="clamp")
        dev.set_texture_stage_state(0, projected=projected)
        dev.set_pixel_shader(prog)
        dev.draw_quad(FULL, texcoords={0: coord})
        res.append(dev.target.texels.copy())
    # texel (floor(0.25*16), floor(0.75*16)) = (4, 12), both ways
    assert np.array_equal(res[0], res[1])
    want = np.round(tex.values[12, 4] * 255).astype(np.uint8)
    assert np.array_equal(res[0][0, 0], want)


def test_bump_env_matrix_texbem():
    # texbem t1, t0: u' = u + M00 du + M10 dv, v' = v + M01 du + M11 dv (D3D8 texbem page)
    du, dv = 32, -64                                     # V8U8 codes -> nv: du = 0.25, dv = -0.5
    bump = rg.Texture.from_texels(np.tile(np.array([du, dv], dtype=np.int8), (4, 4, 1)), format="V8U8")
    lut = rg.Texture.from_array(np.random.default_rng(1).random((16, 16, 4)), format="A8R8G8B8")
    m00, m01, m10, m11 = 0.5, 0.25, -0.25, 0.5
    dev = rg.Device(4, 4, precision="nv20", executor="reference")
    dev.set_texture(0, bump)
    dev.set_texture(1, lut)
    dev.set_sampler(0, filter="point")
    dev.set_sampler(1, filter="point", address="clamp")
    dev.set_bump_env(1, m00=m00, m01=m01, m10=m10, m11=m11)
    dev.set_pixel_shader(rg.shader("ps_1_1\ntex t0\ntexbem t1, t0\nmov r0, t1\n"))
    u, v = 0.40625, 0.59375
    dev.draw_quad(FULL, texcoords={0: (0.5, 0.5), 1: (u, v)})
    fu, fv = F(du, 128), F(dv, 128)
    up = F(u) + F(m00) * fu + F(m10) * fv
    vp = F(v) + F(m01) * fu + F(m11) * fv
    i, j = math.floor(up * 16), math.floor(vp * 16)
    want = np.round(lut.values[j, i].astype(np.float64) * 255)
    assert np.array_equal(dev.target.texels[1, 1], want.astype(np.uint8))


def test_signed_decode_follows_profile():
    tex = rg.Texture.from_texels(np.full((2, 2, 2), 127, dtype=np.int8), format="V8U8")
    prog = rg.shader("ps_2_0\ndcl t0\ndcl_2d s0\ntexld r0, t0, s0\nmov oC0, r0\n")
    got = {}
    for p in ("nv30", "r300"):
        dev = rg.Device(2, 2, precision=p, format="A32B32G32R32F", executor="reference")
        dev.set_texture(0, tex)
        dev.set_pixel_shader(prog)
        dev.draw_quad(FULL, texcoords={0: (0.5, 0.5)})
        got[p] = float(dev.target.values[0, 0, 0])
    assert got["nv30"] == 127 / 128          # NV fixed point n/128
    assert got["r300"] == 1.0                # D3D10-style SNORM n/127


def test_device_errors():
    with pytest.raises(rg.DeviceError):
        rg.Device(4, 4, executor="gpu")
    with pytest.raises(rg.ProfileError):
        rg.Device(4, 4, precision="nv99")
    dev = rg.Device(4, 4)
    with pytest.raises(rg.DeviceError, match="no pixel shader"):
        dev.draw_quad(FULL)
    dev.set_pixel_shader(rg.shader("ps_1_1\ntex t0\nmov r0, t0\n"))
    with pytest.raises(rg.DeviceError, match="no texture"):
        dev.draw_quad(FULL)
    with pytest.raises(rg.DeviceError):
        dev.set_pixel_shader("ps_1_1")
    with pytest.raises(rg.DeviceError):
        dev.set_render_state(color_write_enable="rgx")
    dev2 = rg.Device(4, 4, precision="nv20")
    dev2.set_pixel_shader(COPY_T0)
    with pytest.raises(rg.ProfileError, match="ps_2_0"):
        dev2.draw_quad(FULL, texcoords={0: UV})


# -- slide 13 ----------------------------------------------------------------------------------

def _unorm16(x: F) -> F:
    return F(round(x * 65535), 65535)                   # round half to even


def _lerp(p, q, w):
    return p + w * (q - p)


def _bilinear_face(codes, s, t):
    """Bilinear sample of one face (clamp addressing) of 16-bit codes, exact."""
    n = codes.shape[0]
    out = []
    for k in range(codes.shape[2]):
        u, v = s * n - F(1, 2), t * n - F(1, 2)
        i0, j0 = math.floor(u), math.floor(v)
        a, b = u - i0, v - j0

        def T(i, j):
            return F(int(codes[min(max(j, 0), n - 1), min(max(i, 0), n - 1), k]), 65535)
        top = _lerp(T(i0, j0), T(i0 + 1, j0), a)
        bot = _lerp(T(i0, j0 + 1), T(i0 + 1, j0 + 1), a)
        out.append(_lerp(top, bot, b))
    return out


def _f32(x: F) -> F:
    return F(float(np.float32(float(x))))  # FP32 of an exact value (float64 first is exact here)


def test_slide13_two_pass_hilo_equals_hand_evaluation():
    listing = (ROOT / "programs" / "dx8_hilo" / "slide13.psh").read_text()
    prog = rg.shader(listing)
    n = 8                                                  # cube face size
    w = h = 16
    rng = np.random.default_rng(13)
    rg_codes = rng.integers(0, 65536, (6, n, n, 2)).astype(np.uint16)
    b_codes = rng.integers(0, 65536, (6, n, n, 2)).astype(np.uint16)
    hilo_rg = rg.Texture.from_texels(rg_codes, format="G16R16", kind="cube")
    hilo_b = rg.Texture.from_texels(b_codes, format="G16R16", kind="cube")
    # 256x256 LUT: red follows u (column); green and blue follow v (row): pass 2 has u = 0
    ramp = np.arange(256) / 255.0
    tone = ramp ** (1 / 2.2)
    lut_v = np.zeros((256, 256, 4))
    lut_v[..., 0] = tone[None, :]
    lut_v[..., 1] = tone[:, None]
    lut_v[..., 2] = tone[:, None]
    lut_v[..., 3] = 1.0
    lut = rg.Texture.from_array(lut_v, format="A8R8G8B8")
    lut_codes = lut.texels                               # (256, 256, 4) in A8R8G8B8 channel order r,g,b,a
    r_exp, r_bias, g_exp, g_bias, b_exp, b_bias = 0.75, 0.0625, 1.5, -0.125, 2.0, -0.25

    # directions on the +Z face: x, y linear across the screen, dyadic so interpolation is exact
    corners = [(-0.75, -0.75, 1.0), (-0.75, 0.75, 1.0), (0.75, -0.75, 1.0), (0.75, 0.75, 1.0)]
    pos = [(-0.5, h - 0.5, 0, 1), (-0.5, -0.5, 0, 1), (w - 0.5, h - 0.5, 0, 1), (w - 0.5, -0.5, 0, 1)]
    dev = rg.Device(w, h, precision="nv20")
    dev.set_pixel_shader(prog)
    dev.set_texture(2, lut)
    dev.set_sampler(0, filter="linear", address="clamp")
    dev.set_sampler(2, filter="point", address="clamp")
    dev.clear((0, 0, 0, 1))
    for tex, tc1, tc2, mask in ((hilo_rg, (r_exp, 0.0, r_bias), (0.0, g_exp, g_bias), "rg"),
                                (hilo_b, (0.0, 0.0, 0.0), (b_exp, 0.0, b_bias), "b")):
        dev.set_texture(0, tex)
        dev.set_render_state(color_write_enable=mask)
        dev.draw_quad(pos, texcoords={0: corners, 1: tc1, 2: tc2}, pretransformed=True)
    got = dev.target.texels

    def lut_code(u, v, ch):
        i = min(max(math.floor(u * 256), 0), 255)
        j = min(max(math.floor(v * 256), 0), 255)
        return int(lut_codes[j, i, ch])

    blues = set()
    for y in range(h):
        for x in range(w):
            # interpolated direction at the pixel centre (D3D9: pretransformed -0.5 quad)
            fx, fy = F(2 * x + 1, 2 * w), F(2 * y + 1, 2 * h)
            dx = F(-3, 4) + fx * F(3, 2)
            dy = F(3, 4) - fy * F(3, 2)
            # ARB_texture_cube_map +Z face: sc = x, tc = -y, ma = z = 1
            s, t = (dx + 1) / 2, (-dy + 1) / 2
            face = 4
            want = []
            for codes, tc1, tc2 in ((rg_codes, (r_exp, 0, r_bias), (0, g_exp, g_bias)),
                                    (b_codes, (0, 0, 0), (b_exp, 0, b_bias))):
                hi, lo = (_unorm16(c) for c in _bilinear_face(codes[face], s, t))   # HILO at 16 bits
                # texm3x2pad/tex: (HI, LO, 1) dot texcoord in the FP32 texture-address unit
                u = _f32(F(tc1[0]) * hi + F(tc1[1]) * lo + F(tc1[2]))
                v = _f32(F(tc2[0]) * hi + F(tc2[1]) * lo + F(tc2[2]))
                want.append((u, v))
            (u1, v1), (u2, v2) = want
            assert got[y, x, 0] == lut_code(u1, v1, 0), (x, y)
            assert got[y, x, 1] == lut_code(u1, v1, 1), (x, y)
            assert got[y, x, 2] == lut_code(u2, v2, 2), (x, y)
            assert got[y, x, 3] == 255
            blues.add(int(got[y, x, 2]))
    assert len(blues) > 20          # the blue pass really varies across the image
