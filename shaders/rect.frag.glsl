#version 450 core
// rect.frag: an axis-aligned filled rectangle with exact box-filter coverage:
// the area of the pixel square inside the rectangle. A bar 47.6 px long
// therefore puts exactly 47.6 px of ink on its row.
flat in vec4 v_p0;    // x0, y0, x1, y1: the rectangle's edges (px; pixel i spans i-0.5..i+0.5)
flat in vec4 v_c0;    // colour
uniform vec2 u_size;
out vec4 frag;
void main()
{
    vec2 q = vec2(gl_FragCoord.x - 0.5, u_size.y - gl_FragCoord.y - 0.5);
    float cx = max(0.0, min(q.x + 0.5, v_p0.z) - max(q.x - 0.5, v_p0.x));
    float cy = max(0.0, min(q.y + 0.5, v_p0.w) - max(q.y - 0.5, v_p0.y));
    float cov = cx * cy;
    if (cov <= 0.0)
        discard;
    frag = vec4(v_c0.rgb, v_c0.a * cov);
}
