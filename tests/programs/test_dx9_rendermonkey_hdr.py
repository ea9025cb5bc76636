"""RenderMonkey HDR (slides 23-29): against its float64 ideal, and the 7-tap blur's variance."""

import numpy as np
import pytest

from retrogpu.analysis import filters, metrics
from retrogpu.analysis.host import Host
from retrogpu.errors import Error, ProfileError

NAME = "dx9_rendermonkey_hdr"


def test_matches_float64_ideal_under_r300(technique, studio):
    # Cause of the difference: FP16 storage (scene texture, scene, shrink and blur buffers: each a
    # relative rounding of at most 2^-11) and FP24 arithmetic (2^-17) — together a relative error
    # far below 1 %, i.e. under ½ code of an 8-bit value in [0, 1]. The 8-bit target then rounds,
    # so an emulated pixel can differ from the best 8-bit picture by at most 1 step.
    t = technique(NAME)
    res = t.run(studio, size=(64, 32))
    ide = t.ideal(studio, size=(64, 32))
    err = metrics.compare(res, ide)
    assert err.max <= 1.0
    assert err.mean < 0.05
    assert res.profile == "r300" and res.passes == 5
    # 1 + 4/16 + 7/16 + 7/16 + 2 fetches per output pixel
    assert res.fetches_per_pixel == pytest.approx(1 + 4 / 16 + 7 / 16 + 7 / 16 + 2)
    # the FP16 scene buffer holds the scene to FP16 precision
    rel = metrics.relative_error(res.hdr["scene"][..., :3], ide.hdr["scene"][..., :3], floor=2.0**-14)
    assert rel.max() <= 2.0**-11


def _blur_delta(t, delta_texture, passes, size=(33, 33), profile="r300"):
    host = Host(profile)
    tex = delta_texture(*size)
    for axis in passes:
        tex = t.blur_pass(host, tex, axis, format="A32B32G32R32F")
    return np.asarray(tex.values, dtype=np.float64)[:, :, 0]


def test_blur_of_a_delta_has_variance_1_5_per_pass(technique, delta_texture):
    # spec §12 item 7: (1, 6, 15, 20, 15, 6, 1)/64 has variance 3/2 texel² and sums to 1. The
    # weights k/64 and their sums are exact in FP24, so the emulated pass reproduces them exactly.
    t = technique(NAME)
    img = _blur_delta(t, delta_texture, [0])
    s, m, vx = filters.image_moments(img, axis=1)
    assert s == pytest.approx(1.0, abs=1e-6)
    assert vx == pytest.approx(1.5, abs=1e-6)
    assert filters.image_moments(img, axis=0)[2] == pytest.approx(0.0, abs=1e-9)
    # H+V+H+V: products of the weights need up to 20 significant bits, more than FP24's 17, so
    # this one runs under refrast (FP32), where they are exact: variance 3 per axis.
    img = _blur_delta(t, delta_texture, [0, 1, 0, 1], profile="refrast")
    assert filters.image_moments(img, axis=1)[2] == pytest.approx(3.0, abs=1e-5)
    assert filters.image_moments(img, axis=0)[2] == pytest.approx(3.0, abs=1e-5)


def test_ps_2_0_technique_refuses_a_ps_1_x_profile(technique, studio_64x32):
    with pytest.raises(ProfileError, match="ps_2_0"):
        technique(NAME).run(studio_64x32, size=(64, 32), precision="nv20")


def test_size_must_divide_by_the_shrink_factor(technique, studio_64x32):
    with pytest.raises(Error, match="multiple of 4"):
        technique(NAME).run(studio_64x32, size=(62, 32))
