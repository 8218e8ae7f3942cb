// The paper's Blinn-Phong lighting, in linear RGB  (impasto/shaders/include).
//
//   color = diffuse * (max(N.L, 0) + ambient) * mix(1, decal, blend) + specular * spec
//   spec  = N.L > 0 ? pow(max(N.H, 0), shininess) : 0,   H = normalize(L + V)
//
// n, l, v are unit vectors (normal, towards the light, towards the eye); decal is linear RGB.
uniform float u_ambient;
uniform vec3 u_diffuse;
uniform vec3 u_specular;
uniform float u_shininess;
uniform float u_blend;

vec3 blinn_phong(vec3 n, vec3 l, vec3 v, vec3 decal)
{
    float n_dot_l = dot(n, l);
    float diffuse = max(n_dot_l, 0.0);
    float spec = 0.0;
    if (n_dot_l > 0.0) {
        spec = pow(max(dot(n, normalize(l + v)), 0.0), u_shininess);
    }
    return u_diffuse * (diffuse + u_ambient) * mix(vec3(1.0), decal, u_blend) + u_specular * spec;
}
