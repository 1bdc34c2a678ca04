#version 450 core
// disc.frag: a filled disc with an outline ring (markers), anti-aliased by
// the analytic distance to the centre.
flat in vec4 v_p0;    // centre.xy (px)
flat in vec4 v_c0;    // fill colour
flat in vec4 v_c1;    // outline colour
flat in vec4 v_prm;   // outer radius (px), outline width (px)
uniform vec2 u_size;
out vec4 frag;
void main()
{
    vec2 q = vec2(gl_FragCoord.x - 0.5, u_size.y - gl_FragCoord.y - 0.5);
    float d = length(q - v_p0.xy);
    float cov = clamp(v_prm.x - d + 0.5, 0.0, 1.0);
    if (cov <= 0.0)
        discard;
    float inner = clamp(v_prm.x - v_prm.y - d + 0.5, 0.0, 1.0);
    vec4 col = mix(v_c1, v_c0, inner);
    frag = vec4(col.rgb, col.a * cov);
}
