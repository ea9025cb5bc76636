"""The numba executor: a tile interpreter compiled once and cached on disk.

The program is **data**: `encode` turns an assigned `Program` into integer arrays (opcode,
register slots, swizzles, modifiers, write masks, format indices) plus float parameters, and one
``@njit(parallel=True, cache=True)`` kernel interprets it. A shader never seen before therefore
costs no compile. Registers are per-tile arrays ``R[slot, channel, pixel]`` of a tile of
``TILE`` pixels (a multiple of the 2x2 quad, so LOD differences stay inside a tile); each
instruction runs as a tight loop over the tile; tiles run in parallel (``prange``).

Every value is float64 and every write rounds through `retrogpu.formats.kernels`; only the
written channels are fetched, computed and rounded; sampling goes through
`retrogpu.texture.fast.sample_tile` (one call per TEXLD and tile). The semantics are those of
`retrogpu.exec.reference` (same float64 operations in the same order), which the tests check bit
for bit.

What `encode` decides once per program, so the tiles do less (each step keeps the reference's
bits; the differential tests cover them):

- a source without modifiers is read in place, through its swizzle, unless the instruction writes
  the same register in a way that would clobber it first; only modified sources are copied;
- an instruction writes its destination directly unless another instruction of its bundle reads
  or writes that register (then it is staged and committed at the bundle's end);
- ``op X`` followed by ``mov Y, X`` (full masks, no modifiers, a rounding that cannot change the
  value, X dead afterwards) is one ``op Y``;
- an instruction whose sources are all uniform (constants, or registers only such instructions
  wrote) and whose destination it alone writes is **hoisted**: computed once per thread, not per
  tile;
- only registers read before they are written are zeroed per tile.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..errors import DeviceError, ShaderValidationError
from ..ir.ops import Op, SrcMod
from ..ir.program import CHANNELS, File, Program, Reg
from .common import RunInputs, RunResult, check_texture_dims, constant_table, sampler_for, texture_for

__all__ = ["run", "encode", "TILE"]

#: Pixels per tile (a multiple of 4: whole quads).
TILE = 512
#: Instructions per bundle the kernel stages before committing.
MAX_BUNDLE = 32
#: Runs of at most this many tiles use one thread: waking numba's worker threads cost ~7 ms per
#: call (measured on the 2-core machine, numba 0.68, a 224-pixel draw: 7.8 ms on 2 threads,
#: 0.9 ms on 1), more than 8 tiles of work.
SERIAL_TILES = 8
#: Scratch slots after the registers: three fetched sources, then the staged results.
N_SCRATCH = 3

OPS = list(Op)
OPCODE = {op: i for i, op in enumerate(OPS)}
MODCODE = {m: i + 1 for i, m in enumerate(SrcMod)}
_IDX = {c: i for i, c in enumerate(CHANNELS)}
#: Ops that compute each channel from the same channel of their sources (MOV .. DIVZ).
PER_CHANNEL = frozenset(OPS[:OPS.index(Op.DIVZ) + 1])
#: Ops whose FP32 rounding the kernel does in the op's own loop.
_FUSED = frozenset((Op.MOV, Op.ADD, Op.SUB, Op.MUL, Op.MAD))

# code[] columns
C_OP, C_DST, C_RES, C_MASK, C_SHIFT, C_SAT, C_FMT, C_END, C_BSTART, C_NSRC, C_SMP, C_PROJ, C_BIAS, C_ZMUL, \
    C_KILL, C_NOQ, C_UNI, C_HOIST, C_FUSE = range(19)
C_SRC = 19                # per source: slot, 4 swizzle, nmods, 4 mods, fetch flag
SRC_W = 11
S_FETCH = 10
N_COLS = C_SRC + 3 * SRC_W
# fparam[] columns
F_BIAS, F_ATZERO, F_SCALE = range(3)

_PROJECT = {"none": 0, "state": -1, "w": 4, "z": 3}

_kernel = None
_PROGRAMS: dict = {}
_TEXDATA: dict = {}


def _texld_channels(ins, projected) -> set:
    """Coordinate channels a TEXLD uses: s, t (2D, rectangle), r too for cube, volume and a
    texture-decided ``auto``; q for a bias or a divide by w; the divisor of a projection."""
    chans = {0, 1} if ins.attr("dim", "auto") in ("1d", "2d", "rect") else {0, 1, 2}
    k = _PROJECT[ins.attr("project", "none")]
    if k == -1:
        k = int(projected.get(ins.attr("sampler", 0), 0) or 0)
    if k > 0:
        chans |= set(range(k))
    if ins.attr("bias", False):
        chans.add(3)
    return chans


def _reads(ins, projected=None):
    """(register, channel set) pairs an instruction reads, its destination's old value included."""
    out = []
    per_channel = ins.op in PER_CHANNEL
    for s in ins.srcs:
        if ins.op is Op.TEXLD:
            chans = {_IDX[s.swizzle[c]] for c in _texld_channels(ins, projected or {})}
        elif per_channel and ins.dst is not None:
            chans = {_IDX[s.swizzle[_IDX[c]]] for c in ins.dst.mask}
        elif ins.op is Op.TEXKILL:
            chans = {_IDX[s.swizzle[_IDX[c]]] for c in ins.attr("comps", "xyz")}
        else:
            chans = {_IDX[c] for c in s.swizzle}
        out.append((s.reg, chans))
    if ins.op is Op.SINCOS:
        out.append((ins.dst.reg, {_IDX[c] for c in ins.dst.mask if c in "zw"}))
    elif ins.op is Op.CRS:
        out.append((ins.dst.reg, {_IDX[c] for c in ins.dst.mask if c == "w"}))
    return [(r, c) for r, c in out if c]


def _fuse_moves(program: Program) -> Program:
    """``op X`` then ``mov Y, X`` (each alone in its bundle, full masks, no modifiers, the mov's
    rounding idempotent, X read nowhere else and not an output) becomes ``op Y``."""
    bundles = [list(b) for b in program.bundles]
    known = _known_formats(program)
    flat_index = []
    k = 0
    for b in bundles:
        flat_index.append(k)
        k += len(b)
    readers: dict = {}
    for bi, b in enumerate(bundles):
        for ins in b:
            for reg, _ in _reads(ins):
                readers.setdefault(reg, []).append(bi)
    keep_out = set(program.outputs) | ({Reg(File.DEPTHOUT, 0)} if program.depth_output else set())
    out = []
    skip = False
    for bi, b in enumerate(bundles):
        if skip:
            skip = False
            continue
        if len(b) == 1 and bi + 1 < len(bundles) and len(bundles[bi + 1]) == 1:
            a, m = b[0], bundles[bi + 1][0]
            ok = (a.dst is not None and a.op not in (Op.SINCOS, Op.CRS) and a.dst.mask == "xyzw"
                  and m.op is Op.MOV and m.dst.mask == "xyzw" and not (m.dst.sat or m.dst.shift or m.dst.bias)
                  and m.srcs[0].reg == a.dst.reg and m.srcs[0].swizzle == "xyzw" and not m.srcs[0].mods
                  and a.dst.reg.file.writable and a.dst.reg not in keep_out
                  and readers.get(a.dst.reg) == [bi + 1] and m.dst.fmt == a.dst.fmt
                  and _idempotent(m, known[flat_index[bi + 1]]))
            if ok:
                out.append((replace(a, dst=replace(a.dst, reg=m.dst.reg)),))
                skip = True
                continue
        out.append(tuple(b))
    if len(out) == len(bundles):
        return program
    return program.with_bundles([type(program.bundles[0])(tuple(b)) for b in out])


def _encode_program(program: Program, projected: dict):
    """The program-only part of `encode` (register layout, code, parameters, format rows)."""
    program = _fuse_moves(program)
    attr_regs = sorted({s.reg for i in program.instrs for s in i.srcs
                        if s.reg.file in (File.INPUT, File.TEXCOORD)})
    uni_regs = sorted({s.reg for i in program.instrs for s in i.srcs
                       if s.reg.file in (File.CONST, File.LITERAL, File.STATE)})
    w_regs = set()
    for ins in program.instrs:
        if ins.dst is not None:
            w_regs.add(ins.dst.reg)
        for s in ins.srcs:
            if s.reg.file.writable:
                w_regs.add(s.reg)
    w_regs |= set(program.outputs)
    if program.depth_output:
        w_regs.add(Reg(File.DEPTHOUT, 0))
    w_regs = sorted(w_regs)
    slots = {}
    for r in attr_regs + uni_regs + w_regs:
        slots[r] = len(slots)
    n_slots = len(slots)
    fmts: list = []
    samplers = sorted({i.attr("sampler", 0) for i in program.instrs if i.op is Op.TEXLD})
    smp_index = {s: k for k, s in enumerate(samplers)}
    instrs = program.instrs
    code = np.zeros((max(len(instrs), 1), N_COLS), dtype=np.int64)
    fpar = np.zeros((max(len(instrs), 1), 3), dtype=np.float64)
    known = _known_formats(program)
    writers: dict = {}
    for ins in instrs:
        if ins.dst is not None:
            writers[ins.dst.reg] = writers.get(ins.dst.reg, 0) + 1

    # Per-tile zeroing: registers some instruction (or the output copy) reads in a channel that
    # no earlier bundle of the tile wrote.
    written: dict = {}
    zero: set = set()
    read_first: set = set()           # registers read before their first write
    for bundle in program.bundles:
        for ins in bundle:
            for reg, chans in _reads(ins, projected):
                if reg.file.writable:
                    if not chans <= written.get(reg, set()):
                        zero.add(reg)
                    if reg not in written:
                        read_first.add(reg)
        for ins in bundle:
            if ins.dst is not None:
                written.setdefault(ins.dst.reg, set()).update(_IDX[c] for c in ins.dst.mask)
    for reg in program.outputs:
        if written.get(reg, set()) != {0, 1, 2, 3}:
            zero.add(reg)
    if program.depth_output and 0 not in written.get(Reg(File.DEPTHOUT, 0), set()):
        zero.add(Reg(File.DEPTHOUT, 0))

    k = 0
    uniform: set = set()           # writable registers whose every channel is the same on all pixels
    hoisted: set = set()
    n_stage = 0
    for bundle in program.bundles:
        bundle = tuple(bundle)
        written_uniform = []
        if len(bundle) > MAX_BUNDLE:
            raise ShaderValidationError(f"a bundle of {len(bundle)} instructions exceeds the fast executor's "
                                        f"{MAX_BUNDLE}", file=program.filename, rule="bundle size")
        bstart = k
        staged = 0
        for j, ins in enumerate(bundle):
            row = code[k]
            row[C_OP] = OPCODE[ins.op]
            row[C_BSTART] = bstart
            d = ins.dst
            res_slot = -1
            if d is not None:
                row[C_DST] = slots[d.reg]
                row[C_MASK] = sum(1 << _IDX[c] for c in d.mask)
                row[C_SHIFT] = d.shift
                row[C_SAT] = int(d.sat)
                if d.fmt not in fmts:
                    fmts.append(d.fmt)
                row[C_FMT] = fmts.index(d.fmt)
                fpar[k, F_BIAS] = d.bias
                fpar[k, F_SCALE] = 2.0 ** d.shift
                others = [o for jj, o in enumerate(bundle) if jj != j]
                clash = any(o.dst is not None and o.dst.reg == d.reg for o in others) or \
                    any(reg == d.reg for o in bundle[j + 1:] for reg, _ in _reads(o))
                if clash:
                    res_slot = n_slots + N_SCRATCH + staged
                    staged += 1
                else:
                    res_slot = slots[d.reg]
            else:
                row[C_DST] = -1
                row[C_FMT] = -1
            row[C_RES] = res_slot
            row[C_END] = int(j == len(bundle) - 1)
            row[C_NSRC] = len(ins.srcs)
            per_channel = ins.op in PER_CHANNEL
            for si, s in enumerate(ins.srcs):
                base = C_SRC + si * SRC_W
                row[base] = slots[s.reg]
                for c in range(4):
                    row[base + 1 + c] = _IDX[s.swizzle[c]]
                row[base + 5] = len(s.mods)
                if len(s.mods) > 4:
                    raise ShaderValidationError("more than 4 source modifiers on one source",
                                                file=program.filename, rule="modifiers")
                for mi, m in enumerate(s.mods):
                    row[base + 6 + mi] = MODCODE[m]
                fetch = bool(s.mods)
                if ins.op is Op.TEXLD:
                    # the coordinates are used as a (4, tile) block, divided in place when projected
                    # (the sampler reads a pixel's coordinates before it writes that pixel, so
                    # `texld r0, r0` needs no copy)
                    fetch = fetch or s.swizzle != "xyzw" or ins.attr("project", "none") != "none"
                elif per_channel and slots[s.reg] == res_slot:
                    # channel c is written before channel c+1 is read: a swizzle must not read a
                    # channel this instruction has already overwritten
                    fetch = fetch or any(s.swizzle[_IDX[c]] != c and s.swizzle[_IDX[c]] in d.mask for c in d.mask)
                row[base + S_FETCH] = int(fetch)
            if ins.op is Op.TEXLD:
                smp = ins.attr("sampler", 0)
                row[C_SMP] = smp_index[smp]
                p = _PROJECT[ins.attr("project", "none")]
                if p == -1:
                    p = int(projected.get(smp, 0) or 0)
                    if p and row[C_SRC + S_FETCH] == 0:
                        row[C_SRC + S_FETCH] = 1
                row[C_PROJ] = p
                row[C_BIAS] = int(bool(ins.attr("bias", False)))
            row[C_ZMUL] = int(bool(ins.attr("zmul", False)))
            if ins.op is Op.TEXKILL:
                row[C_KILL] = sum(1 << _IDX[c] for c in ins.attr("comps", "xyz"))
            if ins.dst is not None:
                row[C_NOQ] = int(_idempotent(ins, known[k]))
                # FP32 destinations of per-channel ops, no destination modifiers: rounded in the op's loop
                row[C_FUSE] = int(ins.op in _FUSED and not row[C_NOQ] and not (d.bias or d.shift or d.sat)
                                  and _is_fp32(d.fmt))
                uni_src = all(s.reg.file in (File.CONST, File.LITERAL, File.STATE) or s.reg in uniform
                              for s in ins.srcs)
                is_uni = uni_src and ins.op not in (Op.TEXLD, Op.TEXKILL) and \
                    (ins.op not in (Op.SINCOS, Op.CRS) or ins.dst.reg in uniform)
                row[C_UNI] = int(is_uni)
                full = ins.dst.mask == "xyzw"
                written_uniform.append((ins.dst.reg, is_uni if full else (is_uni and ins.dst.reg in uniform)))
                # Hoisted: computed once per thread. Its register has this one writer, is never read
                # before it, and every source is a constant or another hoisted register.
                hoist = (is_uni and ins.op not in (Op.SINCOS, Op.CRS) and writers[ins.dst.reg] == 1
                         and ins.dst.reg not in read_first and res_slot == slots[ins.dst.reg]
                         and all(s.reg.file in (File.CONST, File.LITERAL, File.STATE) or s.reg in hoisted
                                 for s in ins.srcs))
                row[C_HOIST] = int(hoist)
                if hoist:
                    hoisted.add(ins.dst.reg)
            fpar[k, F_ATZERO] = float(ins.attr("at_zero", np.inf) if ins.op in (Op.RCP, Op.RSQ, Op.LOG, Op.NRM)
                                      else 0.0)
            k += 1
        n_stage = max(n_stage, staged)
        for reg, u in written_uniform:
            if u:
                uniform.add(reg)
            else:
                uniform.discard(reg)
    rows = np.zeros((max(len(fmts), 1), len(fmts[0].kernel_row()) if fmts else 1), dtype=np.float64)
    for i, f in enumerate(fmts):
        rows[i] = f.kernel_row()

    out_slots = np.array([slots[r] for r in program.outputs], dtype=np.int64)
    depth_slot = slots[Reg(File.DEPTHOUT, 0)] if program.depth_output else -1
    zslots = np.array(sorted(slots[r] for r in zero if r not in hoisted), dtype=np.int64)
    return dict(attr_regs=attr_regs, uni_regs=uni_regs, n_slots=n_slots, n_all=n_slots + N_SCRATCH + n_stage,
                samplers=samplers, code=code[:k] if k else code[:0], fpar=fpar[:k] if k else fpar[:0], rows=rows,
                out_slots=out_slots, depth_slot=depth_slot, zslots=zslots)


def encode(program: Program, inputs: RunInputs):
    """The program and its inputs as arrays for the kernel (see the module docstring).

    Returns a dict of numpy arrays; slots are laid out as [per-pixel attributes, uniforms,
    writable registers].
    """
    # The program part is cached per (program, D3DTTFF_PROJECTED state): the entry holds the
    # program, so its id is not reused while cached; Programs are immutable.
    pkey = (id(program), tuple(sorted(inputs.projected.items())))
    got = _PROGRAMS.get(pkey)
    if got is None or got[0] is not program:
        if len(_PROGRAMS) >= 64:
            _PROGRAMS.clear()
        got = (program, _encode_program(program, inputs.projected))
        _PROGRAMS[pkey] = got
    pe = got[1]
    attr_regs, uni_regs, samplers = pe["attr_regs"], pe["uni_regs"], pe["samplers"]
    n = inputs.n
    if len(attr_regs) == 1:
        # one interpolant: a view, no copy (the kernel signature wants C order)
        attrs = np.ascontiguousarray(inputs.attribute(attr_regs[0]))[None]
    else:
        attrs = np.empty((len(attr_regs), n, 4), dtype=np.float64)
        for k, r in enumerate(attr_regs):
            attrs[k] = inputs.attribute(r)
    consts = constant_table(program, inputs.constants)
    uni = np.zeros((len(uni_regs), 4), dtype=np.float64)
    for k, r in enumerate(uni_regs):
        if r.file is File.CONST:
            uni[k] = consts[r.index] if r.index < len(consts) else 0.0
        elif r.file is File.LITERAL:
            uni[k] = program.literals[r.index]
        else:
            uni[k] = inputs.state[r.index]

    # textures: concatenated packed data, per-sampler offsets
    datas, metas, srows = [], [], []
    toff = np.zeros(len(samplers) + 1, dtype=np.int64)
    moff = np.zeros(len(samplers) + 1, dtype=np.int64)
    tsize = np.zeros((max(len(samplers), 1), 3), dtype=np.float64)
    for i, s in enumerate(samplers):
        tex = texture_for(inputs, s)
        st = sampler_for(inputs, s)
        data, meta = tex.packed()
        datas.append(data)
        metas.append(meta)
        srows.append(st.row())
        toff[i + 1] = toff[i] + data.size
        moff[i + 1] = moff[i] + meta.size
        mipped = tex.num_levels > 1 and st.mip != "none"
        tsize[i] = (tex.width, tex.height, 1.0 if mipped else 0.0)
    # The concatenation is cached per tuple of packed arrays (held by the entry, so ids are not
    # reused; packed arrays are treated as read-only, see Texture.packed).
    tkey = tuple(id(d) for d in datas) + tuple(id(mt) for mt in metas)
    got = _TEXDATA.get(tkey)
    if len(datas) == 1:
        got = (datas + metas, datas[0], metas[0])       # one texture: no copy
    elif got is None or any(a is not b for a, b in zip(got[0], datas + metas)):
        if len(_TEXDATA) >= 4:
            _TEXDATA.clear()
        got = (datas + metas, np.concatenate(datas) if datas else np.zeros(1),
               np.concatenate(metas) if metas else np.zeros(1, dtype=np.int64))
        _TEXDATA[tkey] = got
    tdata, tmeta = got[1], got[2]
    srow = np.array(srows, dtype=np.float64) if srows else np.zeros((1, 11))
    return dict(code=pe["code"], fpar=pe["fpar"], rows=pe["rows"],
                attrs=attrs, uni=uni, n_slots=pe["n_slots"], n_all=pe["n_all"], n_attr=len(attr_regs),
                n_uni=len(uni_regs), zslots=pe["zslots"],
                tdata=tdata, tmeta=tmeta, toff=toff, moff=moff, srow=srow, tsize=tsize,
                out_slots=pe["out_slots"], depth_slot=pe["depth_slot"])


_SELECT = (Op.MOV, Op.MIN, Op.MAX, Op.CMP, Op.CND, Op.CNDGE, Op.ABS)


def _representable(fmt, values) -> bool:
    v = np.asarray(values, dtype=np.float64)
    q = np.asarray(fmt.quantize(v.copy()), dtype=np.float64)
    return bool(np.array_equal(q.view(np.int64), v.view(np.int64)))


def _known_formats(program: Program) -> list:
    """For each instruction (in order), the format every source register is known to hold
    (None if unknown): the format of its last writer, or of a literal it exactly fits."""
    cur: dict = {}
    out = []
    for bundle in program.bundles:
        for ins in bundle:
            fm = []
            for s in ins.srcs:
                if s.reg.file is File.LITERAL:
                    fm.append(("lit", program.literals[s.reg.index]))
                else:
                    fm.append(cur.get(s.reg))
            out.append(fm)
        for ins in bundle:
            if ins.dst is not None:
                if ins.dst.mask == "xyzw" or cur.get(ins.dst.reg) == ins.dst.fmt:
                    cur[ins.dst.reg] = ins.dst.fmt
                else:
                    cur.pop(ins.dst.reg, None)
    return out


def _idempotent(ins, src_formats) -> bool:
    """True when the destination rounding cannot change the value: a selection op whose sources
    all already hold the destination format (rounding is idempotent on representable values)."""
    d = ins.dst
    if ins.op not in _SELECT or d.bias or d.shift or d.fmt is None:
        return False
    for s, f in zip(ins.srcs, src_formats):
        if isinstance(f, tuple) and f and f[0] == "lit":
            if not _representable(d.fmt, f[1]):
                return False
        elif f != d.fmt:
            return False
        for m in s.mods:
            if m in (SrcMod.NEG, SrcMod.ABS):
                # -0 exists only in float formats: a fixed format rounds -0 to +0
                from ..formats import FloatFormat
                if not isinstance(d.fmt, FloatFormat):
                    return False
            else:
                return False
    if ins.op in (Op.MIN, Op.MAX, Op.CMP, Op.CND, Op.CNDGE) and not ins.srcs:
        return False
    if d.sat and not _representable(d.fmt, [0.0, 1.0]):
        return False
    return True


def _is_fp32(fmt) -> bool:
    from ..formats import kernels
    return fmt is not None and bool(kernels.is_fp32_row(np.asarray(fmt.kernel_row(), dtype=np.float64)))


def _get_kernel():
    global _kernel
    if _kernel is None:
        from ._fast_kernel import interpret
        _kernel = interpret
    return _kernel


def _threads() -> int:
    import numba
    return int(numba.get_num_threads())


def run(program: Program, inputs: RunInputs, exact: bool = False) -> RunResult:
    """Run an assigned program (same arguments and bits as `retrogpu.exec.reference.run`)."""
    n = inputs.n
    if n % 4:
        raise DeviceError("pixel count must be a multiple of 4 (quad order)")
    check_texture_dims(program, inputs)
    e = encode(program, inputs)
    kern = _get_kernel()
    nout = len(e["out_slots"])
    # the kernel writes every pixel of these
    out = np.empty((max(nout, 1), n, 4), dtype=np.float64)
    alive = np.empty(n, dtype=np.uint8)
    depth = np.empty(n if program.depth_output else 1, dtype=np.float64)
    args = (e["code"], e["fpar"], e["rows"], e["attrs"], e["uni"], e["n_slots"], e["n_all"], e["n_attr"],
            e["n_uni"], e["zslots"], e["tdata"], e["tmeta"], e["toff"], e["moff"], e["srow"], e["tsize"],
            e["out_slots"], e["depth_slot"], bool(exact), TILE)
    threads = _threads()
    if threads > 1 and n <= SERIAL_TILES * TILE:
        import numba
        numba.set_num_threads(1)          # per calling thread; restored below
        try:
            kern(*args, 1, out, alive, depth)
        finally:
            numba.set_num_threads(threads)
    else:
        kern(*args, threads, out, alive, depth)
    return RunResult([out[i] for i in range(nout)], alive.view(bool),
                     depth if program.depth_output else None, None)
