"""SH9 irradiance (Ramamoorthi & Hanrahan 2001): constants, the delta-light failure modes, solid angles.

Expected values: spec hdr-techniques.md §8 and §12 items 10-11, and exact arithmetic (Fraction) for
the delta light, whose SH9 irradiance is E9(c) = 3/32 + c/2 + 15/32·c² (c = cos θ).
"""

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from retrogpu.analysis import sh
from retrogpu.errors import Error


def test_quadratic_form_constants_match_the_paper():
    # Published to 6 digits (Ramamoorthi & Hanrahan eq. 13; spec §8). The paper formed them from
    # 6-digit basis constants (3·(π/4)·0.315392 = 0.743125), so allow 2 units of the 6th digit.
    published = (0.429043, 0.511664, 0.743125, 0.886227, 0.247708)
    for got, want in zip((sh.C1, sh.C2, sh.C3, sh.C4, sh.C5), published):
        assert abs(got - want) < 2e-6


def _delta_coeffs(direction):
    # A unit-power delta light: L_lm = Y_lm(d) (one sample, solid angle 1).
    return sh.project(np.array([[1.0]]), np.array([direction], dtype=float), np.array([1.0]))


def _e9_exact(c: Fraction) -> Fraction:
    return Fraction(3, 32) + c / 2 + Fraction(15, 32) * c * c


def test_delta_light_peak_terminator_and_negative_lobe():
    L = _delta_coeffs((0.0, 0.0, 1.0))
    theta = np.radians(np.linspace(0.0, 180.0, 180001))
    normals = np.stack([np.sin(theta), np.zeros_like(theta), np.cos(theta)], axis=1)
    e = sh.irradiance(L, normals)[:, 0]
    assert abs(e[0] - 1.0625) < 1e-12                     # peak: +6.25 % overshoot
    assert abs(e[90000] - 0.09375) < 1e-12                 # terminator θ = 90°
    k = int(np.argmin(e))
    assert abs(math.degrees(theta[k]) - 122.2) < 0.05      # minimum at 122.2°
    assert abs(e[k] - (-0.0396)) < 5e-5                     # ... of −0.0396
    # exact minimum of 3/32 + c/2 + 15/32 c² at c = −8/15
    c_min = Fraction(-8, 15)
    assert abs(e[k] - float(_e9_exact(c_min))) < 1e-9


@given(st.floats(-1.0, 1.0))
def test_delta_light_irradiance_is_the_exact_quadratic(c):
    L = _delta_coeffs((0.0, 0.0, 1.0))
    s = math.sqrt(max(0.0, 1.0 - c * c))
    e = sh.irradiance(L, np.array([[s, 0.0, c]]))[0, 0]
    assert abs(e - float(_e9_exact(Fraction(c)))) < 1e-12


@given(st.lists(st.floats(-1, 1), min_size=3, max_size=3).filter(lambda v: sum(x * x for x in v) > 1e-3),
       st.lists(st.floats(-1, 1), min_size=3, max_size=3).filter(lambda v: sum(x * x for x in v) > 1e-3))
def test_quadratic_form_equals_band_sum(light, normal):
    L = _delta_coeffs(light)
    a = sh.irradiance(L, np.array([normal]))
    b = sh.irradiance_by_bands(L, np.array([normal]))
    assert abs(a[0, 0] - b[0, 0]) < 1e-12


def test_latlong_solid_angles_sum_to_4pi_and_constant_map_gives_pi():
    w = sh.latlong_solid_angles(64, 128)
    assert abs(w.sum() - 4 * math.pi) < 1e-12
    L = sh.project_latlong(np.ones((64, 128, 1)))
    assert abs(L[0, 0] - sh.Y00 * 4 * math.pi) < 1e-12
    n = sh.latlong_directions(8, 16).reshape(-1, 3)
    e = sh.irradiance(L, n)[:, 0]
    assert np.max(np.abs(e - math.pi)) < 1e-3     # uniform unit radiance: E = π everywhere


def test_cube_texel_solid_angles_via_retrogpu_texture():
    from retrogpu.texture import cube
    a = cube.texel_solid_angles(32)
    assert abs(6 * a.sum() - 4 * math.pi) < 1e-12
    ratios = [cube.texel_solid_angles(n)[0, 0] / cube.texel_solid_angles(n)[n // 2, n // 2] for n in (32, 256)]
    assert abs(ratios[1] - 3 ** -1.5) < abs(ratios[0] - 3 ** -1.5)    # tends to 0.19245
    assert abs(ratios[1] - 0.19245) < 0.01


def test_bad_input_is_a_clear_error():
    with pytest.raises(Error):
        sh.irradiance(np.zeros(8), np.array([[0, 0, 1.0]]))
    with pytest.raises(Error):
        sh.basis(np.zeros((1, 3)))
    with pytest.raises(Error):
        sh.project(np.ones((2, 1)), np.ones((3, 3)), np.ones(2))
