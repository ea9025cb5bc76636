"""Texture sampling benchmark: M samples/s of `retrogpu.texture.fast` against a hand-written numba
kernel of the same float64 math, measured side by side in one run (single thread).

    python bench/sampling.py            # 1M samples per case
    python bench/sampling.py --n 200000 # quick

Cases: a 256x256 A8R8G8B8 and a 256x256 G16R16 2D texture and a 64x64 A8R8G8B8 cube map; point and
bilinear; clamp and wrap; no mips. Variants:

- ``packed``: ``sample_packed(data, meta, row, coords, lod, out)``;
- ``one``: ``sample_one`` called per pixel from an njit loop, as the executor's TEXLD did before
  ``sample_tile`` (per-sampler slices of the concatenated texture arrays, a row of the 2-D
  sampler table, a reused ``o4`` scratch, results copied into ``res[c, t]``);
- ``one4``: ``sample4`` (returns a 4-tuple) in the same loop, if present;
- ``tile``: ``sample_tile`` (the whole per-TEXLD loop in one call, state decoded once), if present;
- ``generic``: the generic per-pixel loop ``_run_generic`` that ``sample_tile`` used for every
  case before the specialised loops (the "before" figure; same call pattern as ``tile``);
- ``hand``: a hand-written loop of the reference's float64 formulas for exactly this case (2D or
  cube, point or bilinear, clamp or wrap, no mips, no border, no weight quantization).

A second table is the executor's pattern for a 7-tap horizontal blur on a 1024x1024
A32B32G32R32F texture: per tile of ``TILE`` pixels of one row and per tap, the coordinates
(x + 0.5 + d)/W, (y + 0.5)/H are written into a (4, TILE) block and sampled into another, as
``retrogpu/exec/_fast_kernel.py`` does (coordinate writing is included in every variant's time;
the ``coords`` column is that part alone). It reports ns per sample, generic (before) against
tile (after), per filter / address mode / weight quantization.

Every variant is checked bit for bit against the others before it is timed.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from numba import njit  # noqa: E402

from retrogpu.formats.texel import COORD_LIMIT  # noqa: E402
from retrogpu import _jitcache  # noqa: E402
from retrogpu.formats import texel as _texel  # noqa: E402
from retrogpu.texture import SamplerState, Texture, fast, sample  # noqa: E402
from retrogpu.texture import sampler as _sampler  # noqa: E402
from retrogpu.texture.fast import _face_coords, sample_one, sample_packed  # noqa: E402

HASGEN = hasattr(fast, "_run_generic")
if HASGEN:
    from retrogpu.texture.fast import _run_generic, _state  # noqa: E402

    @njit(cache=True)
    def run_generic(tdata, tmeta, toff, moff, srow, s, PC, lod, res, o4):
        # sample_tile's body before the specialised loops: the generic per-pixel loop
        data = tdata[toff[s]:toff[s + 1]]
        meta = tmeta[moff[s]:moff[s + 1]]
        _run_generic(data, meta, _state(meta, srow[s]), PC, lod, res, PC.shape[1], 3)

@njit(cache=True)
def run_one(tdata, tmeta, toff, moff, srow, s, PC, lod, res, o4):
    # the per-pixel call pattern the executor used before sample_tile
    data = tdata[toff[s]:toff[s + 1]]
    meta = tmeta[moff[s]:moff[s + 1]]
    row = srow[s]
    for t in range(PC.shape[1]):
        sample_one(data, meta, row, PC[0, t], PC[1, t], PC[2, t], lod[t], o4)
        for c in range(4):
            res[c, t] = o4[c]


HAS4 = hasattr(fast, "sample4")
if HAS4:
    from retrogpu.texture.fast import sample4  # noqa: E402

    @njit(cache=True)
    def run_one4(tdata, tmeta, toff, moff, srow, s, PC, lod, res, o4):
        # the per-pixel pattern with a 4-tuple result
        data = tdata[toff[s]:toff[s + 1]]
        meta = tmeta[moff[s]:moff[s + 1]]
        row = srow[s]
        for t in range(PC.shape[1]):
            r, g, b, a = sample4(data, meta, row, PC[0, t], PC[1, t], PC[2, t], lod[t])
            res[0, t] = r
            res[1, t] = g
            res[2, t] = b
            res[3, t] = a
else:
    run_one4 = run_one

HASTILE = hasattr(fast, "sample_tile")
if HASTILE:
    from retrogpu.texture.fast import sample_tile  # noqa: E402

    @njit(cache=True)
    def run_tile(tdata, tmeta, toff, moff, srow, s, PC, lod, res, o4):
        data = tdata[toff[s]:toff[s + 1]]
        meta = tmeta[moff[s]:moff[s + 1]]
        row = srow[s]
        sample_tile(data, meta, row, PC, lod, res, PC.shape[1])
else:
    run_tile = run_one
if not HASGEN:
    run_generic = run_tile


@njit(cache=True)
def _hand_index(i, n, wrap):
    if wrap:
        return i % n
    return min(max(i, 0), n - 1)


@njit(cache=True)
def _hand_san(u, lim):
    if np.isnan(u):
        return 0.0
    return min(max(u, -lim), lim)


@njit(cache=True)
def hand(data, w, h, cube, bilinear, wrap, PC, res, lim):
    """The reference formulas (float64) for one case, written out by hand."""
    for t in range(PC.shape[1]):
        if cube:
            face, s, tt = _face_coords(PC[0, t], PC[1, t], PC[2, t])
        else:
            face, s, tt = 0, PC[0, t], PC[1, t]
        off = face * w * h
        u = _hand_san(s * w, lim)
        v = _hand_san(tt * h, lim)
        if not bilinear:
            i = _hand_index(int(np.floor(u)), w, wrap)
            j = _hand_index(int(np.floor(v)), h, wrap)
            p = (off + j * w + i) * 4
            for c in range(4):
                res[c, t] = data[p + c]
            continue
        x = u - 0.5
        y = v - 0.5
        fx = np.floor(x)
        fy = np.floor(y)
        a = x - fx
        b = y - fy
        i0 = _hand_index(int(fx), w, wrap)
        i1 = _hand_index(int(fx) + 1, w, wrap)
        j0 = _hand_index(int(fy), h, wrap)
        j1 = _hand_index(int(fy) + 1, h, wrap)
        p00 = (off + j0 * w + i0) * 4
        p10 = (off + j0 * w + i1) * 4
        p01 = (off + j1 * w + i0) * 4
        p11 = (off + j1 * w + i1) * 4
        for c in range(4):
            t00 = data[p00 + c]
            t10 = data[p10 + c]
            t01 = data[p01 + c]
            t11 = data[p11 + c]
            top = t00 if a == 0.0 else t00 + a * (t10 - t00)
            bot = t01 if a == 0.0 else t01 + a * (t11 - t01)
            res[c, t] = top if b == 0.0 else top + b * (bot - top)


@njit(cache=True)
def blur_pass(variant, data, meta, row, PC, lod, res, out, W, H, taps, tile, bilinear, wrap, lim, frac):
    """The executor's 7-tap row pattern; variant 0 tile, 1 generic, 2 hand, 3 coordinates only.
    Writes tap ``taps - 1``'s samples of every pixel into out (4, W*H) when out is that big."""
    st = _state(meta, row)
    w = meta[5]
    h = meta[6]
    keep = out.shape[1] == W * H
    acc = 0.0
    for y in range(H):
        for x0 in range(0, W, tile):
            m = min(tile, W - x0)
            for d in range(taps):
                for k in range(m):
                    PC[0, k] = (x0 + k + 0.5 + frac + (d - taps // 2)) / W
                    PC[1, k] = (y + 0.5 + frac) / H
                if variant == 0:
                    sample_tile(data, meta, row, PC, lod, res, m)
                elif variant == 1:
                    _run_generic(data, meta, st, PC, lod, res, m, 3)
                elif variant == 2:
                    hand(data, w, h, False, bilinear, wrap, PC[:, :m], res, lim)
                acc += res[0, 0]
            if keep:
                for c in range(4):
                    for k in range(m):
                        out[c, y * W + x0 + k] = res[c, k]
    return acc


def blur_table(args):
    rng = np.random.default_rng(2)
    W = H = args.size
    img = rng.uniform(0, 1, (H, W, 4)).astype(np.float32)
    img[::97, ::89] = np.inf  # Quirk: exercises _lerp's "weight 0 returns p" on inf texels
    tex = Texture.from_array(img, format="A32B32G32R32F")
    data, meta = tex.packed()
    T = args.tile
    PC = np.zeros((4, T))
    lod = np.zeros(T)
    res = np.zeros((4, T))
    none = np.zeros((4, 1))
    full = [np.zeros((4, W * H)) for _ in range(3)]
    taps = 7
    ns = W * H * taps
    lim = float(COORD_LIMIT)
    print(f"\n7-tap row pattern, {W}x{H} A32B32G32R32F, tile {T}, {taps} samples per pixel "
          f"({ns / 1e6:.1f} M samples), 1 thread, best of {args.reps}; ns per sample (M samples/s)")
    print(f"{'filter':6s} {'addr':6s} {'wbits':>5s} {'frac':>4s} {'coords':>8s} {'generic':>15s} {'tile':>15s} {'hand':>15s}"
          f" {'tile/gen':>8s} {'tile/hand':>9s}")
    # frac: the taps' offset from the texel centres in texels (0: bilinear weights are 0)
    cases = [("point", "clamp", None, 0.0), ("point", "wrap", None, 0.0), ("point", "mirror", None, 0.0),
             ("linear", "clamp", None, 0.0), ("linear", "wrap", None, 0.0),
             ("linear", "clamp", None, 0.3), ("linear", "wrap", None, 0.3), ("linear", "clamp", 6, 0.3),
             ("linear", "wrap", 6, 0.3), ("linear", "border", None, 0.3)]
    for filt, addr, wb, frac in cases:
        smp = SamplerState(filter=filt, address_u=addr, address_v=addr, weight_bits=wb)
        row = smp.row()
        bil, wrap = filt == "linear", addr == "wrap"
        has_hand = wb is None and addr in ("clamp", "wrap")
        variants = [0, 1, 2] if has_hand else [0, 1]
        for v in variants:
            blur_pass(v, data, meta, row, PC, lod, res, full[v], W, H, taps, T, bil, wrap, lim, frac)
        for v in variants[1:]:
            if not np.array_equal(full[0].view(np.uint64), full[v].view(np.uint64)):
                raise SystemExit(f"MISMATCH blur variant {v} vs tile: {filt} {addr} {wb}")
        want = fast_ref(tex, smp, W, H, taps, frac)
        if not np.array_equal(full[0].view(np.uint64), want.view(np.uint64)):
            raise SystemExit(f"MISMATCH blur tile vs numpy reference: {filt} {addr} {wb}")
        # interleaved rounds (the machine drifts; anchors.md): best of each variant over the rounds
        t = {v: np.inf for v in variants + [3]}
        for _ in range(args.reps):
            for v in t:
                t0 = time.perf_counter()
                blur_pass(v, data, meta, row, PC, lod, res, none, W, H, taps, T, bil, wrap, lim, frac)
                t[v] = min(t[v], (time.perf_counter() - t0) / ns * 1e9)
        cell = lambda x: f"{x:6.2f} ({1e3 / x:6.1f})"  # noqa: E731
        hand_s = cell(t[2]) if has_hand else f"{'-':>15s}"
        ratio_h = f"{t[2] / t[0]:9.2f}" if has_hand else f"{'-':>9s}"
        print(f"{filt:6s} {addr:6s} {str(wb):>5s} {frac:4.1f} {t[3]:8.2f} {cell(t[1])} {cell(t[0])} {hand_s}"
              f" {t[1] / t[0]:8.2f} {ratio_h}")
    print("tile, generic and hand bit-identical to each other and to the numpy reference (last tap)")


def fast_ref(tex, smp, W, H, taps, frac):
    # numpy reference for the last tap of every pixel (same float64 coordinate formula)
    ys, xs = np.mgrid[0:H, 0:W]
    d = taps - 1 - taps // 2
    c = np.stack([((xs + 0.5 + frac + d) / W).ravel(), ((ys + 0.5 + frac) / H).ravel()], axis=1)
    with np.errstate(invalid="ignore"):  # inf texels: the dropped p + 0 * (inf - p) is NaN
        return sample(tex, smp, c).T


def make_cases(rng):
    img = rng.uniform(0, 1, (256, 256, 4)).astype(np.float32)
    cube = rng.uniform(0, 1, (6, 64, 64, 4)).astype(np.float32)
    a8 = Texture.from_array(img, format="A8R8G8B8")
    g16 = Texture.from_array(img[..., :2], format="G16R16")
    cb = Texture.from_array(cube, format="A8R8G8B8", kind="cube")
    return [("A8R8G8B8 256^2", a8), ("G16R16 256^2", g16), ("A8R8G8B8 cube 64^2", cb)]


def best(fn, reps):
    fn()  # warm (compile / cache load)
    ts = []
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return min(ts)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=1_000_000)
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--size", type=int, default=1024, help="blur pattern: texture and image size")
    ap.add_argument("--tile", type=int, default=512, help="blur pattern: pixels per tile "
                    "(retrogpu.exec.fast.TILE when this was written)")
    ap.add_argument("--only-blur", action="store_true")
    args = ap.parse_args()
    if args.only_blur:
        blur_table(args)
        return
    n = args.n
    rng = np.random.default_rng(1)
    cases = make_cases(rng)
    print(f"{n} samples per case, 1 thread, best of {args.reps}; M samples/s"
          f" (sample4 {'present' if HAS4 else 'absent: one4 = one'}, sample_tile {'present' if HASTILE else 'absent: tile = one'})")
    hdr = f"{'texture':20s} {'filter':6s} {'addr':5s} {'packed':>7s} {'one':>7s} {'one4':>7s} {'generic':>7s}" \
          f" {'tile':>7s} {'hand':>7s}  {'one/hand':>8s} {'one4/hand':>9s} {'tile/hand':>9s} {'packed/hand':>11s}" \
          f" {'tile/gen':>9s}"
    print(hdr)
    ratios = []
    for name, tex in cases:
        is_cube = tex.kind == "cube"
        if is_cube:
            coords = rng.normal(0, 1, (n, 3))
        else:
            coords = np.concatenate([rng.uniform(-1.0, 2.0, (n, 2)), np.zeros((n, 1))], axis=1)
        PC = np.ascontiguousarray(np.concatenate([coords.T, np.ones((1, n))], axis=0))
        lod = np.zeros(n)
        data, meta = tex.packed()
        # the executor's concatenated layout: a dummy sampler 0, then this texture as sampler 1
        tdata = np.concatenate([np.zeros(16), data])
        tmeta = np.concatenate([np.array([0, 1, 1, 0, 0, 2, 2], dtype=np.int64), meta])
        toff = np.array([0, 16, tdata.size], dtype=np.int64)
        moff = np.array([0, 7, tmeta.size], dtype=np.int64)
        for filt in ("point", "linear"):
            for addr in ("clamp", "wrap"):
                smp = SamplerState(filter=filt, address_u=addr, address_v=addr)
                row = smp.row()
                srow = np.ascontiguousarray(np.stack([row, row]))
                out = np.empty((n, 4))
                res = np.empty((4, n))
                rest = np.empty((4, n))
                res4 = np.empty((4, n))
                resg = np.empty((4, n))
                resh = np.empty((4, n))
                o4 = np.empty(4)
                f_packed = lambda: sample_packed(data, meta, row, coords, lod, out)  # noqa: E731
                f_one = lambda: run_one(tdata, tmeta, toff, moff, srow, 1, PC, lod, res, o4)  # noqa: E731
                f_one4 = lambda: run_one4(tdata, tmeta, toff, moff, srow, 1, PC, lod, res4, o4)  # noqa: E731
                f_tile = lambda: run_tile(tdata, tmeta, toff, moff, srow, 1, PC, lod, rest, o4)  # noqa: E731
                f_gen = lambda: run_generic(tdata, tmeta, toff, moff, srow, 1, PC, lod, resg, o4)  # noqa: E731
                w, h = int(meta[5]), int(meta[6])
                f_hand = lambda: hand(data, w, h, is_cube, filt == "linear", addr == "wrap",  # noqa: E731
                                      PC, resh, float(COORD_LIMIT))
                tp = best(f_packed, args.reps)
                to = best(f_one, args.reps)
                t4 = best(f_one4, args.reps)
                tt = best(f_tile, args.reps)
                tg = best(f_gen, args.reps)
                th = best(f_hand, args.reps)
                for label, r in (("one", res), ("one4", res4), ("tile", rest), ("generic", resg), ("hand", resh)):
                    if not np.array_equal(out.T.view(np.uint64), r.view(np.uint64)):
                        raise SystemExit(f"MISMATCH {label} vs packed: {name} {filt} {addr}")
                m = [n / x / 1e6 for x in (tp, to, t4, tt, th, tg)]
                ratios.append((m[1] / m[4], m[2] / m[4], m[3] / m[4], m[0] / m[4]))
                print(f"{name:20s} {filt:6s} {addr:5s} {m[0]:7.1f} {m[1]:7.1f} {m[2]:7.1f} {m[5]:7.1f} {m[3]:7.1f}"
                      f" {m[4]:7.1f}  {m[1] / m[4]:8.2f} {m[2] / m[4]:9.2f} {m[3] / m[4]:9.2f} {m[0] / m[4]:11.2f}"
                      f" {m[3] / m[5]:9.2f}")
    g = np.exp(np.mean(np.log(np.array(ratios)), axis=0))
    print(f"geometric mean of speed vs hand: one {g[0]:.2f}  one4 {g[1]:.2f}  tile {g[2]:.2f}  packed {g[3]:.2f}")
    print("all variants bit-identical to sample_packed")
    blur_table(args)


# the cached kernels above embed retrogpu.texture.fast: recompile them when it changes
_jitcache.guard(__file__, [fast.__file__, _sampler.__file__, _texel.__file__], globals())

if __name__ == "__main__":
    main()
