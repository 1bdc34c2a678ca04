#version 450 core
// tex.frag: textured quads. Mode 0: an RGB image (camera frame, colour bar)
// with the vertex alpha as opacity. Mode 1: a glyph-atlas coverage mask
// tinting the vertex colour (text).
in vec4 v_p0;    // u, v (texture coordinates)
flat in vec4 v_c0;    // colour / opacity
uniform sampler2D u_tex;
uniform int u_mode;
out vec4 frag;
void main()
{
    vec4 t = texture(u_tex, v_p0.xy);
    if (u_mode == 1)
        frag = vec4(v_c0.rgb, v_c0.a * t.r);
    else
        frag = vec4(t.rgb, v_c0.a);
}
