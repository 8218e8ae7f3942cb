#version 330
// Four azimuths of the horizon map swept by horizons.comp (layers of u_slices) into the channels of one
// of the map's RGBA16F textures, the layout horizon_visibility.frag reads.
uniform sampler2DArray u_slices;
out vec4 f_slices;

void main()
{
    ivec2 p = ivec2(gl_FragCoord.xy);
    f_slices = vec4(texelFetch(u_slices, ivec3(p, 0), 0).r, texelFetch(u_slices, ivec3(p, 1), 0).r,
                    texelFetch(u_slices, ivec3(p, 2), 0).r, texelFetch(u_slices, ivec3(p, 3), 0).r);
}
