#version 450 core
// seg.frag: a thick segment a-b with round (or butt) caps and an optional
// outline. Coverage comes from the exact distance to the segment, so the
// edge is anti-aliased without MSAA. The distance also goes to the depth
// buffer: the ribbon's first pass keeps the nearest segment per pixel, and
// the second pass lets only that one colour the pixel, so overlapping
// capsules of a polyline never blend twice at the joins.
in vec4 v_p0;    // a.xy, b.xy (px)
in vec4 v_c0;    // colour at a
in vec4 v_c1;    // colour at b
in vec4 v_prm;   // half width (px), outline width (px), butt caps (0/1), unused
uniform vec2 u_size;
uniform vec4 u_outline;   // outline colour
out vec4 frag;
void main()
{
    vec2 q = vec2(gl_FragCoord.x - 0.5, u_size.y - gl_FragCoord.y - 0.5);
    vec2 a = v_p0.xy, ab = v_p0.zw - v_p0.xy;
    float len2 = dot(ab, ab);
    float t = len2 > 0.0 ? clamp(dot(q - a, ab) / len2, 0.0, 1.0) : 0.0;
    float hw = v_prm.x;
    float d = length(q - (a + t * ab));
    float cov = clamp(hw - d + 0.5, 0.0, 1.0);
    if (v_prm.z > 0.5 && len2 > 0.0) {
        float len = sqrt(len2);
        vec2 u = ab / len;
        float s = dot(q - a, u);
        d = abs(dot(q - a, vec2(-u.y, u.x)));
        cov = clamp(hw - d + 0.5, 0.0, 1.0) * clamp(min(s, len - s) + 0.5, 0.0, 1.0);
    }
    if (cov <= 0.0)
        discard;
    vec4 col = mix(v_c0, v_c1, t);
    if (v_prm.y > 0.0) {
        float inner = clamp(hw - v_prm.y - d + 0.5, 0.0, 1.0);
        col.rgb = mix(u_outline.rgb, col.rgb, inner);
    }
    gl_FragDepth = 0.5 * d / (hw + 2.0);
    frag = vec4(col.rgb, col.a * cov);
}
