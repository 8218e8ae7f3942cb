#version 330
// The painted surface: displacement by the heightfield (the paper's vertex texture fetch).
// Defines: DISPLACED (move vertices along the normal by s * (h - midlevel)); PIXEL_NORMALS (the
// fragment shader normal-maps from the heightfield, so pass the tangent gradients on).
#include "impasto.glsl"

in vec3 in_position;
in vec3 in_normal;
in vec2 in_uv;
in vec3 in_grad_u;
in vec3 in_grad_v;

uniform mat4 u_view_proj;
uniform sampler2D u_height;
uniform float u_height_scale;
uniform float u_midlevel;
uniform vec2 u_vertex_step;  // spacing of the mesh's vertices in (u, v)

out vec3 v_position;
out vec3 v_normal;
out vec2 v_uv;
#if defined(PIXEL_NORMALS) || defined(SHADOWS_TANGENT)
out vec3 v_grad_u;
out vec3 v_grad_v;
#endif
#ifdef SHADOWS_TANGENT
out vec3 v_surface_normal;  // the undisplaced surface's normal, for the shadow ray's frame
#endif

float height_at(vec2 uv)
{
    return textureLod(u_height, uv, 0.0).r;
}

void main()
{
    vec3 p = in_position;
    vec3 n = in_normal;
#ifdef DISPLACED
    p = impasto_displace(p, in_normal, height_at(in_uv), u_height_scale, u_midlevel);
#ifndef PIXEL_NORMALS
    // The displaced mesh's own vertex normal: the slope over one vertex spacing (Fig. 8, left).
    vec2 du = vec2(u_vertex_step.x, 0.0);
    vec2 dv = vec2(0.0, u_vertex_step.y);
    vec2 dh = vec2(height_at(in_uv + du) - height_at(in_uv - du),
                   height_at(in_uv + dv) - height_at(in_uv - dv)) / (2.0 * u_vertex_step);
    n = impasto_height_normal(in_normal, in_grad_u, in_grad_v, dh, u_height_scale);
#endif
#endif
    v_position = p;
    v_normal = n;
    v_uv = in_uv;
#if defined(PIXEL_NORMALS) || defined(SHADOWS_TANGENT)
    v_grad_u = in_grad_u;
    v_grad_v = in_grad_v;
#endif
#ifdef SHADOWS_TANGENT
    v_surface_normal = in_normal;
#endif
    gl_Position = u_view_proj * vec4(p, 1.0);
}
