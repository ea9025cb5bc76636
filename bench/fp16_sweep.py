"""Exhaustive check: FP16 quantize of every one of the 2**32 float32 bit patterns against numpy.

Compares, chunk by chunk, numpy's ``x.astype(float16).astype(float32)`` (the ground truth) with

- ``retrogpu.formats.FP16.quantize(x)`` (the public API; the numba ``q16_array`` fast path), and
- the generic data-driven float kernel that ``quantize_inplace`` uses for non-FP16 rows
  (``--generic``, slower; run on the same chunks),

bit for bit (NaN payloads included), and prints the mismatch counts and the time.

Usage::

    python bench/fp16_sweep.py            # all 2**32 patterns (a few minutes on 2 cores)
    python bench/fp16_sweep.py --generic  # also the generic kernel
    python bench/fp16_sweep.py --chunks 4 # a quick partial run (4 chunks of 2**24)
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from numba import njit, prange

from retrogpu.formats import FP16
from retrogpu.formats import kernels
from retrogpu.formats.base import (ROW_DENORMALS, ROW_EMAX, ROW_EMIN, ROW_MAN_BITS, ROW_MAX_VALUE, ROW_MIN_NORMAL,
                                   ROW_OVERFLOW, ROW_ROUNDING)

CHUNK = 2**24


@njit(cache=True, parallel=True)
def _count_mismatch(a, b):
    n = 0
    for i in prange(a.shape[0]):
        if a[i] != b[i]:
            n += 1
    return n


@njit(cache=True)
def _generic_fp16(buf, row):
    # The generic float loop of quantize_inplace, bypassing its q16 dispatch.
    kernels._loop_float(buf, np.int64(row[ROW_MAN_BITS]), np.int64(row[ROW_EMIN]), np.int64(row[ROW_EMAX]),
                        np.int64(row[ROW_ROUNDING]), row[ROW_DENORMALS] != 0.0, row[ROW_OVERFLOW] != 0.0,
                        row[ROW_MAX_VALUE], row[ROW_MIN_NORMAL])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--chunks", type=int, default=2**32 // CHUNK, help="number of 2**24 chunks (default: all 256)")
    ap.add_argument("--generic", action="store_true", help="also check the generic float kernel")
    args = ap.parse_args(argv)
    row = FP16.kernel_row()
    bad_api = bad_gen = 0
    t_api = t_np = t_gen = 0.0
    t0 = time.perf_counter()
    for k in range(args.chunks):
        bits = np.arange(k * CHUNK, (k + 1) * CHUNK, dtype=np.uint64).astype(np.uint32)
        x = bits.view(np.float32)
        t = time.perf_counter()
        with np.errstate(all="ignore"):
            ref = x.astype(np.float16).astype(np.float32)
        t_np += time.perf_counter() - t
        t = time.perf_counter()
        got = FP16.quantize(x)
        t_api += time.perf_counter() - t
        bad_api += _count_mismatch(got.view(np.uint32), ref.view(np.uint32))
        if args.generic:
            buf = x.copy()
            t = time.perf_counter()
            _generic_fp16(buf, row)
            t_gen += time.perf_counter() - t
            bad_gen += _count_mismatch(buf.view(np.uint32), ref.view(np.uint32))
    n = args.chunks * CHUNK
    total = time.perf_counter() - t0
    print(f"float32 patterns checked: {n} ({'all 2**32' if n == 2**32 else 'partial'})")
    print(f"FP16.quantize vs numpy cast: {bad_api} mismatching ({n / t_api / 1e6:.0f} Mval/s; numpy {n / t_np / 1e6:.0f} Mval/s)")
    if args.generic:
        print(f"generic float kernel vs numpy cast: {bad_gen} mismatching ({n / t_gen / 1e6:.0f} Mval/s, 1 thread)")
    print(f"total time: {total:.1f} s")
    return 0 if bad_api == 0 and bad_gen == 0 else 1


if __name__ == "__main__":
    raise SystemExit(main())
