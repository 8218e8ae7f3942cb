#version 330
// Four azimuths of the horizon map swept by horizons.comp (the far part, layers of u_slices) into the
// channels of one of the map's RGBA16F textures, the layout horizon_visibility.frag reads, each the larger
// of it and the near part of the same azimuth (u_near, from horizons_near.frag). Both are read through
// nearest-texel samplers at texel centres (a plain texture() read: on llvmpipe a third cheaper than texelFetch).
uniform sampler2DArray u_slices;
uniform sampler2D u_near;
out vec4 f_slices;

void main()
{
    vec2 uv = gl_FragCoord.xy / vec2(textureSize(u_near, 0));
    vec4 far = vec4(texture(u_slices, vec3(uv, 0.0)).r, texture(u_slices, vec3(uv, 1.0)).r,
                    texture(u_slices, vec3(uv, 2.0)).r, texture(u_slices, vec3(uv, 3.0)).r);
    f_slices = max(far, texture(u_near, uv));
}
