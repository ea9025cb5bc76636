"""Benchmark: FP16 rounding of 16M float32 values, retrogpu vs numpy (and ml_dtypes), side by side.

Data: "pixel" = uniform [0, 1); "mixed" = log-uniform 1e-9 .. 1e6 with random signs (subnormals
and overflow). Each variant runs interleaved with the others, best of ``--repeat`` runs, and every
result is checked bit for bit against numpy's ``x.astype(float16).astype(float32)``.

Variants:
- numpy: ``x.astype(np.float16).astype(np.float32)`` (fresh output)
- ml_dtypes: ``real(x.astype(complex32))`` (ml_dtypes has no plain float16; complex32 has fp16 parts)
- FP16.quantize(x): the public API (numba ``q16_array``, fresh output)
- FP16.quantize(x, out=out): the public API into a reused output buffer
- q16_array(x, out): the kernel alone, into a reused output buffer
- also, for executors: ``quantize_inplace`` on float64 tiles for FP24 and S9_NV (1 thread).

Usage::

    python bench/formats.py            # 16M values, threads 1 and 2
    python bench/formats.py --n 4000000 --repeat 3
"""

from __future__ import annotations

import argparse
import time

import numba
import numpy as np

from retrogpu.formats import FP16, FP24, S9_NV, kernels

try:
    import ml_dtypes
except ImportError:  # pragma: no cover - optional peer
    ml_dtypes = None


def best(fn, repeat):
    times = []
    out = None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return min(times), out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=16 * 2**20)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    n = args.n
    rng = np.random.default_rng(1)
    data = {
        "pixel": rng.random(n, dtype=np.float32),
        "mixed": (np.exp(rng.uniform(np.log(1e-9), np.log(1e6), n)) * rng.choice([-1.0, 1.0], n)).astype(np.float32),
    }
    # warm up every kernel (compile or cache load) before timing
    small = data["mixed"][:4096].copy()
    FP16.quantize(small)
    kernels.q16_array(small, np.empty_like(small))
    kernels.quantize_inplace(small.astype(np.float64), FP24.kernel_row())
    kernels.quantize_inplace(small.astype(np.float64), S9_NV.kernel_row())

    print(f"FP16 rounding of {n / 2**20:.0f}M float32 values (Mval/s, best of {args.repeat}; "
          f"ratios = speed vs numpy / ml_dtypes in the same run)")
    print(f"{'data':6} {'threads':>7} {'variant':28} {'Mval/s':>8} {'vs numpy':>9} {'vs ml_dtypes':>13}  bit-exact")
    ok = True
    for dname, x in data.items():
        with np.errstate(all="ignore"):
            ref = x.astype(np.float16).astype(np.float32)
        out = np.empty_like(x)
        for threads in (1, 2):
            numba.set_num_threads(threads)
            variants = [("numpy astype round trip", lambda: x.astype(np.float16).astype(np.float32))]
            if ml_dtypes is not None:
                variants.append(("ml_dtypes complex32", lambda: ml_dtypes.real(x.astype(ml_dtypes.complex32)).astype(np.float32)))
            variants += [("FP16.quantize(x)", lambda: FP16.quantize(x)),
                         ("FP16.quantize(x, out=out)", lambda: FP16.quantize(x, out=out)),
                         ("q16_array(x, out)", lambda: (kernels.q16_array(x, out), out)[1])]
            results = {}
            for _ in range(args.repeat):  # interleave the variants
                for name, fn in variants:
                    with np.errstate(all="ignore"):
                        t, res = best(fn, 1)
                    prev = results.get(name)
                    results[name] = (min(t, prev[0]) if prev else t, res)
            t_np = results["numpy astype round trip"][0]
            t_ml = results["ml_dtypes complex32"][0] if ml_dtypes is not None else None
            for name, (t, res) in results.items():
                exact = np.array_equal(res.view(np.uint32), ref.view(np.uint32))
                ok &= exact or name.startswith("ml_dtypes")
                vs_ml = f"{t_ml / t:12.1f}x" if t_ml else f"{'-':>13}"
                print(f"{dname:6} {threads:>7} {name:28} {n / t / 1e6:8.0f} {t_np / t:8.1f}x {vs_ml}  "
                      f"{'yes' if exact else 'NO'}")
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)

    print()
    print("quantize_inplace on float64 tiles (1 thread, the executors' path) vs the numpy reference, Mval/s:")
    x64 = data["mixed"].astype(np.float64)[: 4 * 2**20]
    for fmt in (FP16, FP24, S9_NV):
        row = fmt.kernel_row()
        buf = np.empty_like(x64)

        def run():
            buf[:] = x64
            kernels.quantize_inplace(buf, row)
            return buf

        t_copy, _ = best(lambda: np.copyto(buf, x64), args.repeat)
        t, res = best(run, args.repeat)
        t_ref, ref = best(lambda: fmt._reference_quantize(x64), 1)
        exact = np.array_equal(res.view(np.uint64), ref.view(np.uint64))
        ok &= exact
        numba.set_num_threads(2)
        t_par, par = best(lambda: fmt.quantize(x64, out=buf), args.repeat)
        exact &= np.array_equal(par.view(np.uint64), ref.view(np.uint64))
        ok &= exact
        print(f"  {fmt.name:8} kernel {x64.size / (t - t_copy) / 1e6:7.0f}   numpy reference "
              f"{x64.size / t_ref / 1e6:6.0f}   ratio {t_ref / (t - t_copy):5.1f}x   "
              f"fmt.quantize(x, out) 2 threads {x64.size / t_par / 1e6:5.0f}   bit-exact {'yes' if exact else 'NO'}")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
