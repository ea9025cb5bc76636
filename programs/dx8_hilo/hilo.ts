!!TS1.0
// The OpenGL twin of slide13.psh (NV_texture_shader): the same three texture-unit programs.
texture_cube_map();            // unit 0: HILO cube map -> (HI, LO, 1)
dot_product_2d_1of2(tex0);     // unit 1: u = (s1, t1, r1) . (HI, LO, 1)
dot_product_2d_2of2(tex0);     // unit 2: v = (s2, t2, r2) . (HI, LO, 1), fetch LUT(u, v)
nop();
