// The renderer's material uniforms for impasto_blinn_phong (include impasto.glsl first).
uniform float u_ambient;
uniform vec3 u_diffuse;
uniform vec3 u_specular;
uniform float u_shininess;
uniform float u_blend;
uniform float u_unpainted;

// Blinn-Phong with the material from the uniforms, the light's visibility and the ambient occlusion:
// impasto_blinn_phong_shadowed in impasto.glsl.
vec3 blinn_phong_shadowed(vec3 n, vec3 l, vec3 v, vec3 decal, float visibility, float occlusion)
{
    return impasto_blinn_phong_shadowed(n, l, v, decal, u_ambient, u_diffuse, u_specular, u_shininess, u_blend,
                                        u_unpainted, visibility, occlusion);
}
