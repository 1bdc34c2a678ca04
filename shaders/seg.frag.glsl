#version 450 core
// seg.frag: a thick segment a-b with round (or butt) caps and an optional
// outline. Coverage comes from the exact distance to the segment, so the
// edge is anti-aliased without MSAA.
//
// In a ribbon the capsules of a polyline overlap at the joins, and a pixel
// must be coloured once, by its nearest segment. A fragment is dropped
// when another segment that can reach its pixel is nearer, ties going to
// the lower index: the segment's two neighbours along the ribbon, whose far
// ends come as flat inputs, and the list of those across (render/ribbon.c,
// ribbon_near_build: the others nearer to it than twice the reach), which
// is empty unless the ribbon comes back near itself. The neighbours along
// it are not fetched from the list: on llvmpipe the fetch and the loop cost
// more than the distances. "Nearer" is decided on the distance as the
// 24-bit depth buffer of the former two-pass ribbon held it (0.5 d / (hw +
// 2), scaled by 2^24 - 1 and rounded, as llvmpipe stores it), so the same
// segment wins as there.
flat in vec4 v_p0;    // a.xy, b.xy (px)
flat in vec4 v_c0;    // colour at a
flat in vec4 v_c1;    // colour at b
flat in vec4 v_prm;   // half width (px), outline width (px), butt caps (0/1), unused
flat in ivec4 v_near;   // first entry in u_near, entries of lower index, all entries,
                        // neighbours along the ribbon (bit 0: the one before, bit 1: after)
flat in vec4 v_adj;     // the far end of the one before (xy) and of the one after (zw), px
uniform vec2 u_size;
uniform vec4 u_outline;   // outline colour
uniform samplerBuffer u_near;   // a.xy, b.xy (px) of the segments that may be nearer
out vec4 frag;

float seg_t(vec2 q, vec2 a, vec2 ab)
{
    float len2 = dot(ab, ab);
    return len2 > 0.0 ? clamp(dot(q - a, ab) / len2, 0.0, 1.0) : 0.0;
}

// The depth the two-pass ribbon stored for distance d, as an integer.
float depth_level(float d, float hw)
{
    float z = 0.5 * d / (hw + 2.0);
    return roundEven(z * 16777215.0);
}

// Whether segment sa-sb takes the pixel q from this one (at distance d, on
// depth level `level`): it is nearer, or as near on the same level and of
// lower index.
bool yields(vec2 q, vec2 sa, vec2 sb, float d, float level, float hw, float tie, bool lower)
{
    vec2 sab = sb - sa;
    float dk = length(q - (sa + seg_t(q, sa, sab) * sab));
    if (dk < d - tie)
        return true;
    if (dk <= d + tie && hw - dk + 0.5 > 0.0) {
        float lk = depth_level(dk, hw);
        return lk < level || (lk == level && lower);
    }
    return false;
}

void main()
{
    vec2 q = vec2(gl_FragCoord.x - 0.5, u_size.y - gl_FragCoord.y - 0.5);
    vec2 a = v_p0.xy, ab = v_p0.zw - v_p0.xy;
    float len2 = dot(ab, ab);
    float t = seg_t(q, a, ab);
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
    if (v_near.w != 0 || v_near.z > 0) {
        // Depth levels are 2 (hw + 2) / (2^24 - 1) px apart: distances more
        // than 8 levels apart compare as their levels do, only nearer ones
        // need the levels themselves (a joint's two segments beyond it).
        float level = depth_level(d, hw), tie = 1e-6 * (hw + 2.0);
        if ((v_near.w & 1) != 0 && yields(q, v_adj.xy, a, d, level, hw, tie, true))
            discard;
        if ((v_near.w & 2) != 0 && yields(q, v_p0.zw, v_adj.zw, d, level, hw, tie, false))
            discard;
        int first = v_near.x, n_lower = v_near.y, n_all = v_near.z;
        for (int k = 0; k < n_all; k++) {
            vec4 s = texelFetch(u_near, first + k);
            if (yields(q, s.xy, s.zw, d, level, hw, tie, k < n_lower))
                discard;
        }
    }
    vec4 col = mix(v_c0, v_c1, t);
    if (v_prm.y > 0.0) {
        float inner = clamp(hw - v_prm.y - d + 0.5, 0.0, 1.0);
        col.rgb = mix(u_outline.rgb, col.rgb, inner);
    }
    frag = vec4(col.rgb, col.a * cov);
}
