#version 330
// The painted surface's colour: the paper's Blinn-Phong on the decal, in linear RGB; the sRGB
// framebuffer encodes the output. Defines: PIXEL_NORMALS (normal from the heightfield's slope texture),
// FILTER_PAPER (the paper's normal formula instead), POINT_LIGHT, ORTHOGRAPHIC, SHADING_NORMALS,
// SHADOWS (the light's visibility past the relief, from visibility.frag), OCCLUSION (the ambient
// occlusion, from occlusion.frag): textures over the heightfield, sampled at v_uv; SHADOWS_AND_OCCLUSION
// (both from one texture, made by the visibility pass: one read instead of two); SHADOWS_TANGENT
// (curved meshes: the shadow ray marched per fragment in the tangent frame, approximately).
#include "impasto.glsl"
#include "blinn_phong.glsl"

in vec3 v_position;
in vec3 v_normal;
in vec2 v_uv;
#if defined(PIXEL_NORMALS) || defined(SHADOWS_TANGENT)
in vec3 v_grad_u;
in vec3 v_grad_v;
#endif
#ifdef PIXEL_NORMALS
uniform sampler2D u_gradient;  // (dh/du, dh/dv), from gradient.frag
#endif

uniform sampler2D u_decal;     // sRGB texture: sampling returns linear RGB
uniform float u_height_scale;
uniform vec3 u_light;          // POINT_LIGHT: position; else the unit direction towards the light
uniform vec3 u_eye;            // ORTHOGRAPHIC: unit direction towards the eye; else the eye position
#ifdef SHADOWS
uniform sampler2D u_visibility;
#endif
#ifdef SHADOWS_TANGENT
// a curved mesh: the shadow ray is marched here, per fragment, in the surface's tangent frame
in vec3 v_surface_normal;
uniform sampler2D u_height;
uniform float u_midlevel;
uniform float u_z_max;
uniform float u_light_radius;
uniform int u_max_steps;
#endif
#ifdef OCCLUSION
uniform sampler2D u_occlusion;
#endif
#ifdef SHADOWS_AND_OCCLUSION
uniform sampler2D u_shading;   // (visibility, occlusion)
#endif

out vec4 f_color;

void main()
{
    vec3 n = normalize(v_normal);
#ifdef PIXEL_NORMALS
    vec2 slope = texture(u_gradient, v_uv).rg;
#ifdef FILTER_PAPER
    mat3 tbn = mat3(normalize(v_grad_u), normalize(v_grad_v), n);
    n = normalize(tbn * vec3(slope, 1.0));
#else
    n = impasto_height_normal(n, v_grad_u, v_grad_v, slope, u_height_scale);
#endif
#endif
    if (!gl_FrontFacing) {
        n = -n;
    }
#ifdef SHADING_NORMALS
    f_color = vec4(impasto_srgb_to_linear(n * 0.5 + 0.5), 1.0);
#else
#ifdef POINT_LIGHT
    vec3 l = normalize(u_light - v_position);
#else
    vec3 l = u_light;
#endif
#ifdef ORTHOGRAPHIC
    vec3 v = u_eye;
#else
    vec3 v = normalize(u_eye - v_position);
#endif
    vec3 decal = texture(u_decal, v_uv).rgb;
    float visibility = 1.0;
    float occlusion = 1.0;
#ifdef SHADOWS
    visibility = texture(u_visibility, v_uv).r;
#endif
#ifdef SHADOWS_TANGENT
    if (gl_FrontFacing) {
        visibility = impasto_light_visibility_frame(u_height, v_uv, l, normalize(v_surface_normal), v_grad_u, v_grad_v,
                                                    u_height_scale, u_midlevel, u_z_max, u_light_radius, u_max_steps);
    }
#endif
#ifdef OCCLUSION
    occlusion = texture(u_occlusion, v_uv).r;
#endif
#ifdef SHADOWS_AND_OCCLUSION
    vec2 shading = texture(u_shading, v_uv).rg;
    visibility = shading.r;
    occlusion = shading.g;
#endif
    f_color = vec4(blinn_phong_shadowed(n, l, v, decal, visibility, occlusion), 1.0);
#endif
}
