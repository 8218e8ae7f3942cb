#version 430
// The horizon map by sweeping lines, where compute shaders exist (OpenGL 4.3; elsewhere horizons.frag
// samples each texel's rays): for one azimuth, the steepest rise of the unscaled heights seen from each
// texel towards it, max over the distances t of (h(q) - h(p)) / t, per object unit (a texel is 1 / rows).
// One invocation walks one line of the azimuth's direction across the heightfield, a texel of the major
// axis a step, from its far end back (after Timonen and Westerholm 2010): the texels walked so far lie
// ahead of the one reached, and the one of them it sees highest is a vertex of their upper convex hull:
// the nearest vertex once those it hides are popped (each popped once: the walk is linear in the line's
// length, and exact to the heightfield's edge). The lines lie a texel apart across the major axis, and
// each texel is walked by the one nearest it (a staircase within half a texel of the ray from its centre).
// That is exact enough far off but not next to a stroke's edge, so the hull gives the horizon from NEAR
// texels of distance on, and the first NEAR are read along the ray itself, bilinear, as the march reads
// them. The hull keeps its nearest HULL vertices (the farthest drop out: a dome 360 texels across puts
// dozens on it; only a relief that bulges over hundreds of texels has more, and the horizon on it is near).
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
const int NEAR = 6;             // texels of distance read along the ray (fewer miss strokes' edges)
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
    int n = 0, bottom = 0;                             // the hull: vertices bottom .. n - 1 of the ring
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
            vec2 q1 = hull[(n - 1) & (HULL - 1)], q2 = hull[(n - 2) & (HULL - 1)];
            if ((q1.y - z) * (t - q2.x) > (q2.y - z) * (t - q1.x)) {
                break;
            }
            --n;
        }
        // far: the tangent (the nearest vertex left), or, where that lies nearer than NEAR texels, the
        // steepest of the vertices past them, the next one down (the rise falls from the tangent on)
        float rise = 0.0;
        int v = n - 1;
        while (v > bottom && t - hull[v & (HULL - 1)].x < float(NEAR)) {
            --v;
        }
        if (v >= bottom && t - hull[v & (HULL - 1)].x >= float(NEAR)) {
            vec2 q = hull[v & (HULL - 1)];
            rise = (q.y - z) / (t - q.x);
        }
        hull[n & (HULL - 1)] = vec2(t, z);
        ++n;
        bottom = max(bottom, n - HULL);
        // near: the ray itself from the texel's centre, read at every texel of distance like the march
        // (once it leaves the heightfield it stays out)
        vec2 uv = (vec2(p) + 0.5) / vec2(size);
        vec2 ray = d / vec2(size);
        for (int k = 1; k <= NEAR; ++k) {
            vec2 q = uv + ray * float(k);
            float near = (u_sign * textureLod(u_height, q, 0.0).r - z) / float(k);
            rise = all(greaterThanEqual(q, vec2(0.0))) && all(lessThanEqual(q, vec2(1.0))) ? max(rise, near) : rise;
        }
        imageStore(u_out, ivec3(p, layer), vec4(max(rise, 0.0) * float(size.y)));
    }
}
