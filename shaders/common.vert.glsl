#version 450 core
// common.vert: one vertex layout for every 2-D primitive. Positions are in
// image pixels (x right, y down, pixel centres at integers, as in the camera
// frames), turned into clip space here so the C side never does. Every
// output but the texture coordinates (v_p0 of tex.frag) is the same at a
// quad's four corners, so the fragment shaders take them flat: llvmpipe
// then neither sets up nor interpolates them (the same values, less work a
// pixel; GLSL 4.50 lets the fragment shader's qualifier decide).
layout(location = 0) in vec2 in_pos;   // px
layout(location = 1) in vec4 in_p0;    // primitive geometry (px) or texture coords
layout(location = 2) in vec4 in_c0;    // colour (straight alpha)
layout(location = 3) in vec4 in_c1;    // second colour
layout(location = 4) in vec4 in_prm;   // primitive parameters (px)
layout(location = 5) in ivec4 in_near; // a ribbon segment's list of nearby segments (seg.frag)
layout(location = 6) in vec4 in_adj;   // a ribbon segment's neighbours along it: the far ends (px)
uniform vec2 u_size;                   // framebuffer size, px
out vec4 v_p0;
out vec4 v_c0;
out vec4 v_c1;
out vec4 v_prm;
flat out ivec4 v_near;
flat out vec4 v_adj;
void main()
{
    vec2 ndc = vec2((in_pos.x + 0.5) / u_size.x * 2.0 - 1.0,
                    1.0 - (in_pos.y + 0.5) / u_size.y * 2.0);
    gl_Position = vec4(ndc, 0.0, 1.0);
    v_p0 = in_p0;
    v_c0 = in_c0;
    v_c1 = in_c1;
    v_prm = in_prm;
    v_near = in_near;
    v_adj = in_adj;
}
