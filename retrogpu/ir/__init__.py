"""The intermediate representation every front end produces and every executor consumes."""

from .ops import COMBINER_MAPPINGS, Op, OpInfo, SrcMod
from .program import (STATE_BUMPENV, STATE_BUMPLUM, STATE_COUNT, STATE_STAGECONST,
                      STATE_TFACTOR, CHANNELS, Bundle, Dst, File, Instr, Program, Reg, SamplerDecl, Src, attrs)

__all__ = ["COMBINER_MAPPINGS", "Op", "OpInfo", "SrcMod", "CHANNELS", "Bundle", "Dst", "File",
           "Instr", "Program", "Reg", "SamplerDecl", "Src", "attrs",
           "STATE_BUMPENV", "STATE_BUMPLUM", "STATE_COUNT", "STATE_STAGECONST", "STATE_TFACTOR"]
