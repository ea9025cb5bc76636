"""nvparse ``!!TS1.0`` texture-shader programs: parse, validate, print, lower to the IR.

Grammar and messages follow nvparse (``bison/ts1.0_grammar.y``, ``src/ts1.0_inst_list.cpp``);
semantics follow NV_texture_shader §3.8.13 (dot products, offsets and reflections are float math in
the texture-address unit, ``unit="texaddr"``).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import ShaderValidationError
from ..ir.ops import Op, SrcMod
from ..ir.program import Dst, File, Instr, Reg, SamplerDecl, Src, attrs
from ._lex import Cursor, tokenize
from .rc import Builder

HEADER = "!!TS1.0"
#: Hardware: NV_texture_shader runs on the 4 texture units of NV2x.
NUM_UNITS = 4
COND = ("GEQUAL_TO_ZERO", "LESS_THAN_ZERO")

# name -> (family, stage index within the group, group size, argument kind)
OPS: dict[str, tuple[str, int, int, str]] = {
    "nop": ("nop", 0, 1, ""),
    "texture_1d": ("texture_1d", 0, 1, ""),
    "texture_2d": ("texture_2d", 0, 1, ""),
    "texture_rectangle": ("texture_rectangle", 0, 1, ""),
    "texture_3d": ("texture_3d", 0, 1, ""),
    "texture_cube_map": ("texture_cube_map", 0, 1, ""),
    "pass_through": ("pass_through", 0, 1, ""),
    "cull_fragment": ("cull_fragment", 0, 1, "cull"),
    "offset_2d": ("offset_2d", 0, 1, "tex4"),
    "offset_2d_scale": ("offset_2d_scale", 0, 1, "tex6"),
    "offset_rectangle": ("offset_rectangle", 0, 1, "tex4"),
    "offset_rectangle_scale": ("offset_rectangle_scale", 0, 1, "tex6"),
    "dependent_ar": ("dependent_ar", 0, 1, "tex"),
    "dependent_gb": ("dependent_gb", 0, 1, "tex"),
}
for _fam, _n in (("dot_product_2d", 2), ("dot_product_rectangle", 2), ("dot_product_depth_replace", 2),
                 ("dot_product_3d", 3), ("dot_product_cube_map", 3),
                 ("dot_product_reflect_cube_map_eye_from_qs", 3),
                 ("dot_product_reflect_cube_map_const_eye", 3),
                 ("dot_product_cube_map_and_reflect_cube_map_eye_from_qs", 3),
                 ("dot_product_cube_map_and_reflect_cube_map_const_eye", 3)):
    for _k in range(_n):
        _arg = "mtex3" if (_fam.endswith("const_eye") and _k == 0) else "mtex"
        OPS[f"{_fam}_{_k + 1}of{_n}"] = (_fam, _k, _n, _arg)

DEPENDENT_KINDS = ("tex", "tex4", "tex6", "mtex", "mtex3")


def _no_output(name: str) -> bool:
    """Ops whose RGBA result is (0,0,0,0) and may not be referenced (nvparse ``noOutput``)."""
    fam, k, n, _ = OPS[name]
    if fam in ("nop", "cull_fragment"):
        return True
    if fam.startswith("dot_product"):
        if fam == "dot_product_depth_replace":
            return True
        if "cube_map_and_reflect" in fam and k == 1:
            return False        # DOT_PRODUCT_DIFFUSE_CUBE_MAP has a result
        return k < n - 1
    return False


@dataclass(frozen=True)
class TSInstr:
    name: str
    tex: int | None = None            # referenced previous texture unit
    expand: bool = False              # expand(texN): EXPAND_NORMAL dot-product mapping
    floats: tuple[float, ...] = ()
    conds: tuple[str, ...] = ()
    line: int = 0
    col: int = 0

    def __eq__(self, other):
        return isinstance(other, TSInstr) and self._key() == other._key()

    def __hash__(self):
        return hash(self._key())

    def _key(self):
        return (self.name, self.tex, self.expand, self.floats, self.conds)

    def to_text(self) -> str:
        kind = OPS[self.name][3]
        args = []
        if kind == "cull":
            args = list(self.conds)
        elif kind:
            t = f"tex{self.tex}"
            args = [f"expand({t})" if self.expand else t] + [repr(float(f)) for f in self.floats]
        return f"{self.name}({', '.join(args)});"


@dataclass(frozen=True)
class TSSource:
    """A parsed ``!!TS1.0`` program: one instruction per texture unit (missing units are nop)."""
    instrs: tuple[TSInstr, ...]

    def to_text(self) -> str:
        return "\n".join([HEADER] + [i.to_text() for i in self.instrs]) + "\n"

    @property
    def units(self) -> tuple[TSInstr, ...]:
        return self.instrs + tuple(TSInstr("nop") for _ in range(NUM_UNITS - len(self.instrs)))


class _Parser(Cursor):
    def verr(self, msg, ins, rule="nvparse"):
        raise ShaderValidationError(msg, file=self.filename, line=ins.line, col=ins.col, rule=rule)

    def texvar(self):
        t = self.tok
        if t.kind == "name" and len(t.text) == 4 and t.text.startswith("tex") and t.text[3] in "0123":
            self.next()
            return int(t.text[3])
        found = "end of program" if t.kind == "eof" else repr(t.text)
        self.error(f"expected a texture (tex0..tex3), found {found}")

    def instr(self) -> TSInstr:
        t = self.tok
        if t.kind != "name" or t.text not in OPS:
            found = "end of program" if t.kind == "eof" else repr(t.text)
            self.error(f"unrecognized token {found}" if t.kind == "name" else f"expected an instruction, found {found}",
                       rule="token")
        self.next()
        kind = OPS[t.text][3]
        self.expect("(")
        tex, expand, floats, conds = None, False, [], []
        if kind == "cull":
            for i in range(4):
                if i:
                    self.expect(",")
                c = self.tok
                if c.kind != "name" or c.text not in COND:
                    self.error("expected GEQUAL_TO_ZERO or LESS_THAN_ZERO")
                conds.append(self.next().text)
        elif kind:
            if kind in ("mtex", "mtex3") and self.is_("expand"):
                self.next()
                self.expect("(")
                tex = self.texvar()
                self.expect(")")
                expand = True
            else:
                tex = self.texvar()
            nf = {"tex": 0, "mtex": 0, "tex4": 4, "tex6": 6, "mtex3": 3}[kind]
            for _ in range(nf):
                self.expect(",")
                floats.append(self.number())
        self.expect(")")
        self.expect(";")
        return TSInstr(t.text, tex, expand, tuple(floats), tuple(conds), t.line, t.col)

    def program(self) -> TSSource:
        instrs = []
        while self.tok.kind != "eof":
            instrs.append(self.instr())
        if not instrs:
            self.error("a texture-shader program needs at least one instruction")
        src = TSSource(tuple(instrs))
        self.validate(src)
        return src

    def validate(self, src: TSSource):
        ins = src.instrs
        if len(ins) > NUM_UNITS:
            self.verr("too many instructions", ins[NUM_UNITS])
        for i, x in enumerate(ins):
            fam, k, n, kind = OPS[x.name]
            if k > i:
                self.verr("prior stage missing", x)
            for j in range(1, k + 1):
                if OPS[ins[i - j].name][0] != fam or OPS[ins[i - j].name][1] != k - j:
                    self.verr("stage mismatch", x)
            if kind in DEPENDENT_KINDS:
                if x.tex >= i - k:
                    self.verr("invalid texture reference (it must name a unit before the group)", x)
                if _no_output(ins[x.tex].name):
                    self.verr("no output on referenced texture", x)
            if k < n - 1:
                nxt = ins[i + 1] if i + 1 < len(ins) else None
                if nxt is None or OPS[nxt.name][0] != fam or OPS[nxt.name][1] != k + 1:
                    # Hardware: NV_texture_shader §3.8.13.2: the last unit cannot be DOT_PRODUCT or
                    # DOT_PRODUCT_DIFFUSE_CUBE_MAP; a group is complete or inconsistent.
                    self.verr(f"incomplete {fam} group: {fam}_{k + 2}of{n} must follow", x)
        depth = [x for x in ins if OPS[x.name][0] == "dot_product_depth_replace" and OPS[x.name][1] == 0]
        if len(depth) > 1:
            self.verr("at most one dot_product_depth_replace per program", depth[1])


def parse_source(text: str, filename: str = "<shader>") -> TSSource:
    """Parse ``!!TS1.0`` text into a :class:`TSSource`."""
    return _Parser(tokenize(text, HEADER, filename, suffixes=()), filename).program()


def _tex(i):
    return Reg(File.TEX, i)


def _tc(i):
    return Reg(File.TEXCOORD, i)


def _dot_src(x: TSInstr) -> Src:
    return Src(_tex(x.tex), "xyzw", (SrcMod.BX2,) if x.expand else ())


def lower_ts(src: TSSource, b: Builder, filename: str = "<shader>"):
    """Lower the texture shader into ``b``; returns (samplers, depth_output)."""
    units = src.units
    samplers: list[SamplerDecl] = []
    depth_output = False
    zero = b.lit((0, 0, 0, 0))
    TA = dict(unit="texaddr")
    group_dots: Reg | None = None

    def texld(i, coord: Src, dim, project):
        # A rectangle sampler declares as 2D; the TEXLD's dim="rect" selects texel coordinates and
        # the executors check the bound texture is kind "rect" (NV_texture_rectangle).
        samplers.append(SamplerDecl(i, {"rect": "2d", "1d": "1d", "volume": "volume"}.get(dim, dim)))
        return Instr(Op.TEXLD, Dst(_tex(i)), (coord,), attrs(sampler=i, project=project, dim=dim, unit="tex"))

    for i, x in enumerate(units):
        fam, k, n, kind = OPS[x.name]
        if fam == "nop":
            b.emit([Instr(Op.MOV, Dst(_tex(i)), (Src(zero),), attrs(**TA), note=f"unit {i}: nop")])
        elif fam.startswith("texture_"):
            dim = {"texture_1d": "1d", "texture_2d": "2d", "texture_rectangle": "rect",
                   "texture_3d": "volume", "texture_cube_map": "cube"}[fam]
            # Hardware: NV_texture_shader: 1D/2D/rectangle/3D lookups are projective (s/q, t/q);
            # cube-map lookups are not.
            b.emit([texld(i, Src(_tc(i)), dim, "none" if dim == "cube" else "w")])
        elif fam == "pass_through":
            b.emit([Instr(Op.MOV, Dst(_tex(i)), (Src(_tc(i), "xyzw", (SrcMod.SAT,)),), attrs(**TA),
                          note=f"unit {i}: pass_through")])
        elif fam == "cull_fragment":
            s = b.scratch()
            ge = "".join(c for c, m in zip("xyzw", x.conds) if m == "GEQUAL_TO_ZERO")
            lt = "".join(c for c, m in zip("xyzw", x.conds) if m == "LESS_THAN_ZERO")
            ins = []
            # s = (test passes) - 1: 0 when the component passes, -1 when it fails.
            if ge:
                ins.append(Instr(Op.SGE, Dst(s, ge, bias=-1.0), (Src(_tc(i)), Src(zero)), attrs(**TA)))
            if lt:
                ins.append(Instr(Op.SLT, Dst(s, lt, bias=-1.0), (Src(_tc(i)), Src(zero)), attrs(**TA)))
            b.emit(ins)
            b.emit([Instr(Op.TEXKILL, None, (Src(s),), attrs(comps="xyzw", unit="texaddr"),
                          note=f"unit {i}: cull_fragment")])
            b.emit([Instr(Op.MOV, Dst(_tex(i)), (Src(zero),), attrs(**TA))])
        elif fam.startswith("offset_"):
            a1, a2, a3, a4 = x.floats[:4]
            m = b.lit((a1, a2, a3, a4))
            s = b.scratch()
            # Hardware: NV_texture_shader OFFSET_TEXTURE_2D: s' = s + a1*ds + a3*dt,
            # t' = t + a2*ds + a4*dt (column-major matrix, no divide by q).
            b.emit([Instr(Op.MAD, Dst(s, "xy"), (Src(_tex(x.tex), "xxxx"), Src(m, "xyxy"), Src(_tc(i))),
                          attrs(**TA))])
            b.emit([Instr(Op.MAD, Dst(s, "xy"), (Src(_tex(x.tex), "yyyy"), Src(m, "zwzw"), Src(s)),
                          attrs(**TA))])
            dim = "rect" if "rectangle" in fam else "2d"
            b.emit([texld(i, Src(s), dim, "none")])
            if fam.endswith("_scale"):
                scale, bias = x.floats[4:6]
                sb = b.lit((scale, bias, 0.0, 0.0))
                f = b.scratch()
                # rgb *= clamp01(bias + scale * MAG); MAG is the offset texture's third component.
                b.emit([Instr(Op.MAD, Dst(f, sat=True), (Src(_tex(x.tex), "zzzz"), Src(sb, "xxxx"),
                                                         Src(sb, "yyyy")), attrs(**TA))])
                b.emit([Instr(Op.MUL, Dst(_tex(i), "xyz"), (Src(_tex(i)), Src(f)), attrs(unit="tex", sampler=i),
                              note=f"unit {i}: offset scale")])
        elif fam in ("dependent_ar", "dependent_gb"):
            swz = "wxxx" if fam == "dependent_ar" else "yzzz"
            b.emit([texld(i, Src(_tex(x.tex), swz), "2d", "none")])
        else:   # dot-product families
            if k == 0:
                group_dots = b.scratch()
                group_start = i
            comp = "xyz"[k]
            b.emit([Instr(Op.DP3, Dst(group_dots, comp), (Src(_tc(i)), _dot_src(x)), attrs(**TA),
                          note=f"unit {i}: {x.name}")])
            last = k == n - 1
            if not last and not ("cube_map_and_reflect" in fam and k == 1):
                b.emit([Instr(Op.MOV, Dst(_tex(i)), (Src(zero),), attrs(**TA))])
            if not last:
                continue
            g = group_start
            N = Src(group_dots)
            if fam in ("dot_product_2d", "dot_product_rectangle"):
                b.emit([texld(i, N, "2d" if fam == "dot_product_2d" else "rect", "none")])
            elif fam == "dot_product_3d":
                b.emit([texld(i, N, "volume", "none")])
            elif fam == "dot_product_cube_map":
                b.emit([texld(i, N, "cube", "none")])
            elif fam == "dot_product_depth_replace":
                q = b.scratch()
                b.emit([Instr(Op.DIVZ, Dst(q, "x"), (Src(group_dots, "xxxx"), Src(group_dots, "yyyy")),
                              attrs(**TA), note="depth = dot1 / dot2")])
                # Hardware: NV_texture_shader: the fragment is rejected outside the depth range.
                b.emit([Instr(Op.TEXKILL, None, (Src(q, "xxxx"),), attrs(comps="x", unit="texaddr")),
                        Instr(Op.TEXKILL, None, (Src(q, "xxxx", (SrcMod.COMP,)),), attrs(comps="x", unit="texaddr"))])
                b.emit([Instr(Op.MOV, Dst(Reg(File.DEPTHOUT, 0), "x"), (Src(q, "xxxx"),), attrs(**TA)),
                        Instr(Op.MOV, Dst(_tex(i)), (Src(zero),), attrs(**TA))])
                depth_output = True
            else:   # reflect families (optionally with the diffuse cube map in the middle unit)
                if "cube_map_and_reflect" in fam:
                    b.emit([texld(g + 1, N, "cube", "none")])
                if fam.endswith("const_eye"):
                    ex, ey, ez = units[g].floats
                    E = Src(b.lit((ex, ey, ez, 0.0)))
                else:
                    e = b.scratch()
                    b.emit([Instr(Op.MOV, Dst(e, c), (Src(_tc(g + j), "wwww"),), attrs(**TA))
                            for j, c in enumerate("xyz")])
                    E = Src(e)
                d = b.scratch()
                b.emit([Instr(Op.DP3, Dst(d, "x"), (N, E), attrs(**TA)),
                        Instr(Op.DP3, Dst(d, "y"), (N, N), attrs(**TA))])
                # R = 2 (N.E)/(N.N) N - E  (unnormalized, NV_texture_shader §3.8.13.1.17)
                b.emit([Instr(Op.DIVZ, Dst(d, "z", shift=1), (Src(d, "xxxx"), Src(d, "yyyy")), attrs(**TA))])
                r = b.scratch()
                b.emit([Instr(Op.MAD, Dst(r, "xyz"), (N, Src(d, "zzzz"), Src(E.reg, E.swizzle, (SrcMod.NEG,))),
                              attrs(**TA), note="reflection vector")])
                b.emit([texld(i, Src(r), "cube", "none")])
    return tuple(samplers), depth_output
