#version 430
// The far part of the horizon map by sweeping lines, where compute shaders exist (OpenGL 4.3; elsewhere
// horizons.frag samples each texel's rays): for one azimuth, the steepest rise of the unscaled heights
// seen from each texel towards it, max over the distances t of (h(q) - h(p)) / t, per object unit (a
// texel is 1 / rows). One invocation walks one line of the azimuth's direction across the heightfield, a
// texel of the major axis a step, from its far end back (after Timonen and Westerholm 2010): the texels
// walked so far lie ahead of the one reached, and the one of them it sees highest is a vertex of their
// upper convex hull: the nearest vertex once those it hides are popped (each popped once: the walk is
// linear in the line's length, and exact to the heightfield's edge). The lines lie a texel apart across
// the major axis, and each texel is walked by the one nearest it (a staircase within half a texel of the
// ray from its centre). That is exact enough far off but not next to a stroke's edge, so the hull gives
// the horizon from NEAR texels of distance on (the define, impasto.heightfield.HORIZON_NEAR), and
// horizons_near.frag reads the first NEAR along the ray itself, bilinear, as the march reads them. The
// hull keeps its nearest HULL vertices (the farthest drop out: a dome 360 texels across puts dozens on
// it; only a relief that bulges over hundreds of texels has more, and the horizon on it is near).
// Workgroup row k of the dispatch is azimuth u_first + k, 2 pi (u_first + k) / 32 from the plane's +x
// towards +y, written to layer k of u_out; u_sign -1 makes the map of -h (negative height scales).
layout(local_size_x = 64) in;
uniform sampler2D u_height;
layout(r16f, binding = 0) uniform writeonly image2DArray u_out;
uniform int u_first;            // the dispatch's first azimuth
uniform float u_sign;
uniform float u_cols_per_row;   // heightfield columns per row along the same object distance
const int SLICES = 32;          // impasto.heightfield.HORIZON_SLICES
const int HULL = 256;           // (a power of two: a ring)
vec2 hull[HULL];                // (distance walked, height) of the hull's vertices, the nearest last

void main()
{
    ivec2 size = textureSize(u_height, 0);
    int layer = int(gl_WorkGroupID.y);
    float a = 6.28318530718 * float(u_first + layer) / float(SLICES);
    vec2 d = vec2(cos(a) * u_cols_per_row, sin(a));  // texels per row of object distance
    bool x_major = abs(d.x) >= abs(d.y);
    int major_n = x_major ? size.x : size.y;
    int minor_n = x_major ? size.y : size.x;
    float major = x_major ? d.x : d.y;
    float slope = (x_major ? d.y : d.x) / major;      // minor texels per major texel
    float step_length = 1.0 / abs(major);              // rows of object distance per major texel
    // line j: minor = c + slope * m over the major texels m, c a texel apart, every texel on one of them
    int extra = int(ceil(abs(slope) * float(major_n)));
    int j = int(gl_GlobalInvocationID.x);
    if (j >= minor_n + extra) {
        return;
    }
    float c = (slope >= 0.0 ? -float(extra) : 0.0) + float(j);
    float lo = 0.0, hi = float(major_n - 1);           // the major texels where it crosses the heightfield
    if (abs(slope) > 1e-6) {
        float m0 = (-0.5 - c) / slope, m1 = (float(minor_n) - 0.5 - c) / slope;
        lo = max(lo, floor(min(m0, m1)) - 1.0);
        hi = min(hi, ceil(max(m0, m1)) + 1.0);
    }
    int toward = major >= 0.0 ? 1 : -1;                // the azimuth's way along the major axis
    int first = toward > 0 ? int(hi) : int(lo);        // walked from there back
    // the hull: vertices bottom .. n - 1 of the ring, the nearest two also held in top and second (while
    // they are on it); those f - bottom of them farthest off lie NEAR texels away or more, the nearest of
    // them held in far and the next one in beyond (while f < n): llvmpipe's reads of the ring cost most
    int n = 0, bottom = 0, f = 0;
    vec2 top = vec2(0.0), second = vec2(0.0), far = vec2(0.0), beyond = vec2(0.0);
    for (int i = 0; i <= int(hi - lo); ++i) {
        int m = first - toward * i;
        int r = int(floor(c + slope * float(m) + 0.5));
        if (r < 0 || r >= minor_n) {
            continue;
        }
        ivec2 p = x_major ? ivec2(m, r) : ivec2(r, m);
        float z = u_sign * texelFetch(u_height, p, 0).r;
        float t = float(i) * step_length;
        // the hull's vertices under the line from this texel to the one behind them are not the tangent
        // from it, nor from any texel walked later (they are under the hull once this one is in)
        while (n - bottom >= 2) {
            if ((top.y - z) * (t - second.x) > (second.y - z) * (t - top.x)) {
                break;
            }
            --n;
            top = second;
            if (n - bottom >= 2) {
                second = hull[(n - 2) & (HULL - 1)];
            }
        }
        // far: the tangent (the nearest vertex left), or, where that lies nearer than NEAR texels, the
        // steepest of the vertices past them, the nearest of those (the rise falls from the tangent on)
        if (f >= n) {
            f = n;
            far = top;
        }
        if (f < bottom) {
            f = bottom;
            beyond = hull[f & (HULL - 1)];
        }
        while (f < n && t - beyond.x >= float(NEAR)) {
            far = beyond;
            ++f;
            if (f < n) {
                beyond = hull[f & (HULL - 1)];
            }
        }
        float rise = f > bottom ? (far.y - z) / (t - far.x) : 0.0;
        hull[n & (HULL - 1)] = vec2(t, z);
        if (f == n) {
            beyond = vec2(t, z);
        }
        second = top;
        top = vec2(t, z);
        ++n;
        bottom = max(bottom, n - HULL);
        imageStore(u_out, ivec3(p, layer), vec4(max(rise, 0.0) * float(size.y)));
    }
}
