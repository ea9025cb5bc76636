"""Published constants of the DX9 techniques, from their formulas (spec hdr-techniques.md §4, §5, §12).

The emulated-pass versions (a delta image or a constant image through the Device) are in
tests/programs/test_dx9_*.py; these check the float64 formulas the ideals use.
"""

import math
from fractions import Fraction

import pytest

from retrogpu.analysis import filters, tonemap
from retrogpu.errors import Error


def test_rendermonkey_binomial_kernel_is_exact_and_has_variance_1_5():
    w = filters.binomial(7)
    assert w == [Fraction(k, 64) for k in (1, 6, 15, 20, 15, 6, 1)]
    s, m, v = filters.moments(w, range(-3, 4))
    assert (s, m, v) == (1, 0, Fraction(3, 2))


def test_hdrlighting_15_tap_bloom_gain_is_1_976():
    # weight_i = 2.0 · GaussianDistribution(i, 0, 3), i = −7..7 (spec §4.1 item 8)
    gain = sum(2.0 * filters.gaussian(i, 0, 3.0) for i in range(-7, 8))
    assert abs(gain - 1.97596) < 5e-6


def test_hdrlighting_5x5_centre_weight_is_0_1839():
    taps = [(x, y) for x in range(-2, 3) for y in range(-2, 3) if abs(x) + abs(y) <= 2]
    assert len(taps) == 13
    total = sum(filters.gaussian(x, y, 1.0) for x, y in taps)
    assert abs(filters.gaussian(0, 0, 1.0) / total - 0.18386) < 5e-6


def test_adaptation_half_life_and_one_second():
    assert 1.143 <= tonemap.adaptation_half_life(0.98, 30.0) < 1.144   # printed as 1.143 s (1.14365)
    assert round(100 * tonemap.adaptation_step(0.0, 1.0, 1.0, 0.98, 30.0), 1) == 45.5   # % closed after 1 s
    with pytest.raises(Error):
        tonemap.adaptation_half_life(1.5, 30.0)


def test_reinhard_checks():
    assert tonemap.reinhard(3.0, white=3.0) == 1.0            # Ld(L_white) = 1
    assert tonemap.reinhard(1.0) == 0.5                        # L_white → ∞: Ld(1) = 1/2
    # HDRFormats: white term not squared → effective L_white = √1.5 maps to 1
    assert abs(tonemap.reinhard(math.sqrt(1.5), white=math.sqrt(1.5)) - 1.0) < 1e-15


def test_log_average_of_two_levels_is_exactly_their_geometric_mean():
    assert tonemap.log_average([0.01] * 8 + [100.0] * 8, delta=0.0) == pytest.approx(1.0, abs=1e-15)
    with pytest.raises(Error):
        tonemap.log_average([0.0, 1.0], delta=0.0)


def test_luminance_vector():
    assert tonemap.luminance([1.0, 1.0, 1.0], (0.2125, 0.7154, 0.0721)) == pytest.approx(1.0)
