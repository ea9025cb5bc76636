"""Cube maps: face selection (ARB_texture_cube_map table), solid angles, lat-long conversion."""

import math

import numpy as np
import pytest
from hypothesis import given, strategies as st

import retrogpu
from retrogpu.texture import SamplerState, Texture, cube, fast, sample

# The ARB_texture_cube_map table, transcribed: face -> (sc, tc, ma) as functions of (rx, ry, rz).
ARB = {
    0: lambda x, y, z: (-z, -y, x),
    1: lambda x, y, z: (z, -y, x),
    2: lambda x, y, z: (x, z, y),
    3: lambda x, y, z: (x, -z, y),
    4: lambda x, y, z: (x, -y, z),
    5: lambda x, y, z: (-x, -y, z),
}


def expected(x, y, z, face):
    sc, tc, ma = ARB[face](x, y, z)
    return face, (sc / abs(ma) + 1) / 2, (tc / abs(ma) + 1) / 2


FACE_CASES = [
    # clear majors on each face
    ((1.0, 0.5, -0.25), 0), ((-2.0, 0.5, 1.0), 1), ((0.25, 3.0, -1.0), 2),
    ((0.25, -3.0, -1.0), 3), ((0.5, -0.5, 1.0), 4), ((0.5, -0.5, -1.0), 5),
    # edges: two equal largest components (ties go X, then Y, then Z)
    ((1.0, 1.0, 0.2), 0), ((-1.0, 1.0, 0.2), 1), ((1.0, -1.0, 0.0), 0), ((0.3, 1.0, 1.0), 2),
    ((0.3, -1.0, -1.0), 3), ((1.0, 0.0, -1.0), 0), ((-1.0, 0.0, 1.0), 1), ((0.0, 2.0, -2.0), 2),
    # corners: all three equal
    ((1.0, 1.0, 1.0), 0), ((-1.0, -1.0, -1.0), 1), ((-1.0, 1.0, 1.0), 1), ((1.0, -1.0, -1.0), 0),
]


@pytest.mark.parametrize("d,face", FACE_CASES)
def test_face_selection_table_edges_and_corners(d, face):
    f, s, t = cube.face_coords(*[np.array([c]) for c in d])
    ef, es, et = expected(*d, face)
    assert (int(f[0]), float(s[0]), float(t[0])) == (ef, es, et)


def test_face_centres_and_corners_land_where_the_table_says():
    # Each face centre, and the corner texels of each face, read back through sampling.
    n = 4
    faces = np.zeros((6, n, n, 1))
    for f in range(6):
        faces[f] = (np.arange(n * n).reshape(n, n, 1) + 16 * f)
    tex = Texture.from_array(faces / 255.0, format="L8", kind="cube")
    smp = SamplerState(filter="point", address_u="clamp", address_v="clamp")
    d = cube.face_directions(n).reshape(-1, 3)
    got = sample(tex, smp, d)[:, 0] * 255
    np.testing.assert_array_equal(np.round(got), faces.reshape(-1))
    # numba agrees on the same directions
    data, meta = tex.packed()
    out = np.empty((d.shape[0], 4))
    fast.sample_packed(data, meta, smp.row(), np.ascontiguousarray(d), np.zeros(d.shape[0]), out)
    np.testing.assert_array_equal(out, sample(tex, smp, d))


@given(st.tuples(*[st.floats(-10, 10) | st.sampled_from([0.0, 1.0, -1.0, 2.0, -2.0])] * 3))
def test_face_selection_property(d):
    if max(abs(c) for c in d) == 0:
        return
    f, s, t = cube.face_coords(*[np.array([c]) for c in d])
    ax = [abs(c) for c in d]
    major = 0 if ax[0] >= ax[1] and ax[0] >= ax[2] else (1 if ax[1] >= ax[2] else 2)
    face = 2 * major + (0 if d[major] >= 0 else 1)
    assert (int(f[0]), float(s[0]), float(t[0])) == expected(*d, face)


def test_zero_direction_reads_face_centre():
    f, s, t = cube.face_coords(np.array([0.0]), np.array([0.0]), np.array([0.0]))
    assert (int(f[0]), float(s[0]), float(t[0])) == (0, 0.5, 0.5)


def test_solid_angles_sum_to_4pi_for_n32():
    w = cube.texel_solid_angles(32)
    assert abs(6 * math.fsum(w.ravel()) - 4 * math.pi) < 1e-12
    assert np.allclose(w, w.T) and np.allclose(w, w[::-1]) and np.all(w > 0)


def test_corner_centre_ratio_tends_to_3_to_minus_3_halves():
    target = 3 ** -1.5
    errs = []
    for n in (8, 32, 128, 512):
        w = cube.texel_solid_angles(n)
        errs.append(abs(w[0, 0] / w[n // 2, n // 2] - target))
    assert all(a > b for a, b in zip(errs, errs[1:]))
    assert errs[-1] < 5e-3


def test_solid_angle_matches_quadrature_of_the_differential_form():
    # dω = (1 + u² + v²)^(-3/2) du dv, integrated over one texel with Gauss-Legendre (independent).
    n = 8
    w = cube.texel_solid_angles(n)
    xg, wg = np.polynomial.legendre.leggauss(12)
    for j, i in [(0, 0), (3, 5), (7, 2)]:
        u0, v0 = -1 + 2 * i / n, -1 + 2 * j / n
        h = 2 / n
        uu = u0 + (xg + 1) * h / 2
        vv = v0 + (xg + 1) * h / 2
        f = (1 + uu[None, :] ** 2 + vv[:, None] ** 2) ** -1.5
        quad = (wg[:, None] * wg[None, :] * f).sum() * (h / 2) ** 2
        assert abs(w[j, i] - quad) < 1e-13


def test_latlong_convention_directions():
    # image centre looks along -Z, u = 3/4 is +X, top row is +Y
    u, v = cube.direction_to_latlong(np.array([[0, 0, -1.0], [1.0, 0, 0], [0, 1.0, 0], [-1.0, 0, 0]]))
    np.testing.assert_allclose(u[:2], [0.5, 0.75])
    assert v[2] == 0.0 and u[3] == 0.25
    d = cube.latlong_to_direction(np.array([0.5, 0.75]), np.array([0.5, 0.5]))
    np.testing.assert_allclose(d, [[0, 0, -1], [1, 0, 0]], atol=1e-15)


def smooth(d):
    d = d / np.linalg.norm(d, axis=-1, keepdims=True)
    return np.stack([0.5 + 0.3 * d[..., 0], 0.5 + 0.3 * d[..., 1], 0.5 + 0.3 * d[..., 2]], axis=-1)


def test_cube_from_latlong_and_back():
    h, w = 64, 128
    j, i = np.meshgrid(np.arange(h), np.arange(w), indexing="ij")
    ll = smooth(cube.latlong_to_direction((i + 0.5) / w, (j + 0.5) / h))
    tex = Texture.cube_from_latlong(np.concatenate([ll, np.ones((h, w, 1))], axis=-1), 16,
                                    format="A32B32G32R32F")
    assert tex.kind == "cube" and tex.width == 16
    want = smooth(cube.face_directions(16))
    np.testing.assert_allclose(tex.levels[0][..., :3], want, atol=2e-3)
    back = tex.to_latlong(w, h)
    # clamp-to-edge per face (no seamless filtering in D3D9) costs up to half a texel at face edges
    err = np.abs(back[..., :3] - ll)
    assert err.max() < 1e-2 and err.mean() < 1e-3
    with pytest.raises(retrogpu.FormatError):
        Texture.from_array(np.zeros((4, 4, 4)), format="A8R8G8B8").to_latlong(8, 4)
