#version 330
// Four azimuths of the horizon map swept by horizons.comp (the far part, layers of u_slices) into the
// channels of one of the map's RGBA16F textures, the layout horizon_visibility.frag reads, each the larger
// of it and the near part of the same azimuth (u_near, from horizons_near.frag).
uniform sampler2DArray u_slices;
uniform sampler2D u_near;
out vec4 f_slices;

void main()
{
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec4 far = vec4(texelFetch(u_slices, ivec3(p, 0), 0).r, texelFetch(u_slices, ivec3(p, 1), 0).r,
                    texelFetch(u_slices, ivec3(p, 2), 0).r, texelFetch(u_slices, ivec3(p, 3), 0).r);
    f_slices = max(far, texelFetch(u_near, p, 0));
}
