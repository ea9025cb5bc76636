"""Display-space error metric: 8-bit steps against the ideal rounded to the nearest code."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from retrogpu.analysis import metrics
from retrogpu.analysis.result import TechniqueResult
from retrogpu.errors import Error


@given(st.integers(0, 255), st.floats(-0.4999, 0.4999))
def test_best_8bit_picture_scores_zero_and_one_code_off_scores_one(code, jitter):
    ideal = np.full((2, 2, 3), (code + jitter) / 255.0)
    ideal = np.clip(ideal, 0.0, 1.0)
    best = np.full((2, 2, 3), code / 255.0)
    assert metrics.display_error(best, ideal).max == 0.0
    off = np.full((2, 2, 3), min(code + 1, 255) / 255.0) if code < 255 else np.full((2, 2, 3), 254 / 255.0)
    e = metrics.display_error(off, ideal)
    assert abs(e.mean - 1.0) < 1e-9 and abs(e.max - 1.0) < 1e-9


def test_percentile_and_mean():
    ideal = np.zeros((10, 10, 3))
    emu = np.zeros((10, 10, 3))
    emu[0, 0, 0] = 3 / 255.0
    e = metrics.display_error(emu, ideal)
    assert e.max == pytest.approx(3.0)
    assert e.mean == pytest.approx(3.0 / 300)
    assert e.count == 300


def test_compare_uses_common_exposures_and_rejects_mismatches():
    a = TechniqueResult(display={0.5: np.zeros((2, 2, 3)), 1.0: np.ones((2, 2, 3))})
    b = TechniqueResult(display={0.5: np.zeros((2, 2, 3))})
    assert metrics.compare(a, b).max == 0.0
    with pytest.raises(Error):
        metrics.compare(a, TechniqueResult(display={2.0: np.zeros((2, 2, 3))}))
    with pytest.raises(Error):
        metrics.display_error(np.zeros((2, 2, 3)), np.zeros((2, 3, 3)))


def test_result_rejects_bad_shapes():
    with pytest.raises(ValueError):
        TechniqueResult(display={1.0: np.zeros((2, 2))})
