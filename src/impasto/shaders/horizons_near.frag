#version 330
// The near part of the swept horizon map (horizons.comp gives the far part; horizons_pack.frag takes the
// larger of the two): for each of the 32 azimuths, the steepest rise of u_sign * h seen from the texel's
// centre over the first HORIZON_NEAR texels of distance along its ray, read at every texel of distance
// as the march reads it (bilinear; a position off the heightfield is skipped), as a slope per object unit
// (a texel is 1 / rows), never below 0: eight RGBA16F targets, azimuth k in channel k % 4 of target k / 4.
//
// The reads are compiled in (the define HORIZON_NEAR_READS, impasto.gl.relief.horizon_near_define, for the
// heightfield's shape): each texel the rays cross is read once, through a nearest-texel, edge-clamped
// sampler (a plain texture() read, as in occlusion_horizons.frag), and each position along a ray is the
// bilinear blend of its four texels, with weights that are the same for every texel. Software
// rasterisers run that about three times faster than the 192 bilinear reads it stands for.
uniform sampler2D u_height;
uniform float u_sign;
out vec4 f_slices[8];

vec2 texel_size;  // (set in main for the generated reads)
vec2 centre;
float z;

// u_sign * h at this many texels (column, row up) from the texel
float height_at(vec2 offset)
{
    return u_sign * texture(u_height, centre + offset * texel_size).r;
}

void main()
{
    texel_size = 1.0 / vec2(textureSize(u_height, 0));
    centre = gl_FragCoord.xy * texel_size;
    z = u_sign * texture(u_height, centre).r;
    // texels of room from the texel's centre to the heightfield's edges, down and up (columns, rows)
    vec2 room_down = gl_FragCoord.xy, room_up = vec2(textureSize(u_height, 0)) - gl_FragCoord.xy;
    float rises[32];
    HORIZON_NEAR_READS
    float rows = float(textureSize(u_height, 0).y);
    for (int i = 0; i < 8; ++i) {
        f_slices[i] = max(vec4(rises[4 * i], rises[4 * i + 1], rises[4 * i + 2], rises[4 * i + 3]), 0.0) * rows;
    }
}
