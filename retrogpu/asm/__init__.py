"""D3D8/D3D9 pixel shaders (ps_1_1 ... ps_2_0): assembly and bytecode into the IR.

``tables`` (the opcode table with version ranges and the per-version limits) drives
``parse`` (text -> ``source.ShaderSource``), ``bytecode`` (tokens <-> ``ShaderSource``),
``validate`` (the runtime's rules), ``disasm`` (canonical text) and ``lower`` (-> IR ``Program``).
The public entry point is ``retrogpu.shader``; the commands are ``retrogpu asm`` and
``retrogpu disasm``.
"""
