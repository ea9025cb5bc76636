"""``combiner_product``: None keeps the AB/CD products exact until the sum; a format rounds each.

Inputs col0 = (21, 9, 255)/255, col1 = (17, 17, 255)/255 (exact in UNORM8 and S9_NV). In codes
of 1/255 the products are 21*17/255 = 1.4 and 9*17/255 = 0.6: each lands 0.4 code from its
rounding, so AB + CD of the same products is 2.8 -> 3 and 1.2 -> 1 when they stay exact, but
round(1.4) + round(1.4) = 2 and round(0.6) + round(0.6) = 2 when they are rounded first.
"""

from fractions import Fraction

import numpy as np
import pytest

from retrogpu import formats
from retrogpu.combiners import parse
from retrogpu.exec import fast, reference
from retrogpu.exec.common import RunInputs
from retrogpu.formats.profiles import resolve
from retrogpu.ir import File, Reg
from retrogpu.ir.assign import assign_formats

RC = ("!!RC1.0\n{ rgb { discard = col0 * col1; discard = col0 * col1; spare0 = sum(); } }\n"
      "out.rgb = spare0;\n")
A = (21, 9, 255)
B = (17, 17, 255)


def _expected(rounded: bool):
    out = []
    for a, b in zip(A, B):
        p = Fraction(a * b, 255)                      # the product in codes
        if rounded:
            p = Fraction(round(p))                    # nearest (no ties here)
        out.append(Fraction(min(round(2 * p), 255), 255))
    return np.array([float(v) for v in out])


def _run(profile, run):
    n = 4
    attrs = {Reg(File.INPUT, 0): np.tile([a / 255 for a in A] + [1.0], (n, 1)),
             Reg(File.INPUT, 1): np.tile([b / 255 for b in B] + [1.0], (n, 1))}
    prog = assign_formats(parse(RC), profile, {})
    return run(prog, RunInputs(n, attributes=attrs)).outputs[0][:, :3]


@pytest.mark.parametrize("run", [reference.run, fast.run], ids=["reference", "fast"])
@pytest.mark.parametrize("product", [None, "S9_NV", formats.S9_NV], ids=["None", "name", "format"])
def test_products_rounded_only_when_the_profile_says(product, run):
    prof = resolve("nv20").derive(combiner_product=product)
    assert prof.combiner_product == (None if product is None else "S9_NV")
    got = _run(prof, run)
    want = _expected(rounded=product is not None)
    assert np.array_equal(got, np.tile(want, (4, 1))), (got[0] * 255, want * 255)


def test_the_two_models_differ_on_this_sum():
    assert not np.array_equal(_expected(True), _expected(False))
    assert np.array_equal(np.round(_expected(False) * 255), [3, 1, 255])
    assert np.array_equal(np.round(_expected(True) * 255), [2, 2, 255])
