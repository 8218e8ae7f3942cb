// impasto.glsl: the paper's surface detail as a standalone GLSL library (GLSL 3.30 core and later).
//
// Drop this file into your own OpenGL program (it has no #version, no uniforms, no inputs or outputs,
// only functions; every name starts with impasto_) and call what you need. impasto's own renderer is
// built from these same functions. Conventions (impasto's docs/DESIGN.md):
//   - heights h are in [0, 1]; a surface point moves along its unit normal N by s * (h - midlevel),
//     s in object units (impasto's painting is 1 unit tall);
//   - slopes dh = (dh/du, dh/dv) are per texture-coordinate unit, u to the right, v up (OpenGL);
//   - grad_u, grad_v are the surface gradients of the texture coordinates: the dual basis of
//     dP/du, dP/dv in the tangent plane. On a plane x in [-a/2, a/2], y in [-1/2, 1/2] with
//     u = x/a + 1/2, v = y + 1/2 they are (1/a, 0, 0) and (0, 1, 0);
//   - lighting is in linear RGB; decode sRGB colour textures first (or sample them as sRGB).
//
// Vertex shader, displacement mapping (the paper's vertex texture fetch):
//     float h = textureLod(heights, uv, 0.0).r;
//     position = impasto_displace(position, normal, h, s, midlevel);
// Fragment shader, normal mapping from the heightfield itself:
//     vec2 dh = impasto_slope_central(heights, ivec2(uv * vec2(textureSize(heights, 0))));
//     vec3 n = impasto_height_normal(normalize(normal), grad_u, grad_v, dh, s);
//     vec3 rgb = impasto_blinn_phong(n, l, v, decal, 0.2, vec3(1.0), vec3(0.25), 32.0, 1.0);

// Displacement: the point moved along its unit normal by s * (h - midlevel).
vec3 impasto_displace(vec3 position, vec3 normal, float h, float s, float midlevel)
{
    return position + normal * (s * (h - midlevel));
}

// One texel of a heightfield, the coordinates clamped to its edges (a painting does not tile).
float impasto_height_texel(sampler2D heights, ivec2 texel)
{
    ivec2 last = textureSize(heights, 0) - 1;
    return texelFetch(heights, clamp(texel, ivec2(0), last), 0).r;
}

// Slope (dh/du, dh/dv) at a texel by central differences, per texture-coordinate unit.
vec2 impasto_slope_central(sampler2D heights, ivec2 p)
{
    float dx = (impasto_height_texel(heights, p + ivec2(1, 0)) - impasto_height_texel(heights, p - ivec2(1, 0))) * 0.5;
    float dy = (impasto_height_texel(heights, p + ivec2(0, 1)) - impasto_height_texel(heights, p - ivec2(0, 1))) * 0.5;
    return vec2(dx, dy) * vec2(textureSize(heights, 0));
}

// Slope by a 3x3 derivative stencil (side, centre, side) / norm: Sobel (1, 2, 1) / 8 or Scharr (3, 10, 3) / 32,
// normalised so that a linear ramp gives its exact slope.
vec2 impasto_slope_3x3(sampler2D heights, ivec2 p, float side, float centre, float norm)
{
    float dx = (side * (impasto_height_texel(heights, p + ivec2(1, 1)) - impasto_height_texel(heights, p + ivec2(-1, 1)))
              + centre * (impasto_height_texel(heights, p + ivec2(1, 0)) - impasto_height_texel(heights, p + ivec2(-1, 0)))
              + side * (impasto_height_texel(heights, p + ivec2(1, -1)) - impasto_height_texel(heights, p + ivec2(-1, -1)))) / norm;
    float dy = (side * (impasto_height_texel(heights, p + ivec2(1, 1)) - impasto_height_texel(heights, p + ivec2(1, -1)))
              + centre * (impasto_height_texel(heights, p + ivec2(0, 1)) - impasto_height_texel(heights, p + ivec2(0, -1)))
              + side * (impasto_height_texel(heights, p + ivec2(-1, 1)) - impasto_height_texel(heights, p + ivec2(-1, -1)))) / norm;
    return vec2(dx, dy) * vec2(textureSize(heights, 0));
}

vec2 impasto_slope_sobel(sampler2D heights, ivec2 p) { return impasto_slope_3x3(heights, p, 1.0, 2.0, 8.0); }
vec2 impasto_slope_scharr(sampler2D heights, ivec2 p) { return impasto_slope_3x3(heights, p, 3.0, 10.0, 32.0); }

// Normal of the displaced surface: n = normalize(N - s * (dh/du * grad_u + dh/dv * grad_v)).
// On the plane this is exactly normalize(-s dh/dx, -s dh/dy, 1), the normal of z = s h(x, y), so
// normal mapping and displacement mapping agree.
vec3 impasto_height_normal(vec3 N, vec3 grad_u, vec3 grad_v, vec2 dh, float s)
{
    return normalize(N - s * (dh.x * grad_u + dh.y * grad_v));
}

// The paper's Blinn-Phong, in linear RGB. n, l, v: unit normal, towards the light, towards the eye.
//   color = diffuse * (max(N.L, 0) + ambient) * mix(1, decal, blend) + specular * spec
//   spec  = N.L > 0 ? pow(max(N.H, 0), shininess) : 0,   H = normalize(L + V)
// blend = 0 drops the decal: the lighting-only view (the paper's Fig. 4c).
vec3 impasto_blinn_phong(vec3 n, vec3 l, vec3 v, vec3 decal, float ambient, vec3 diffuse, vec3 specular,
                         float shininess, float blend)
{
    float n_dot_l = dot(n, l);
    float spec = 0.0;
    if (n_dot_l > 0.0) {
        spec = pow(max(dot(n, normalize(l + v)), 0.0), shininess);
    }
    return diffuse * (max(n_dot_l, 0.0) + ambient) * mix(vec3(1.0), decal, blend) + specular * spec;
}

// Blinn-Phong with shadows and occlusion: the light reaches the point by `visibility` (0..1, from
// impasto_light_visibility), the ambient light by `occlusion` (0..1), and the paint without its colour
// (blend 0) is `unpainted` grey instead of white:
//   color = diffuse * (max(N.L, 0) visibility + ambient occlusion) * mix(unpainted, decal, blend)
//         + specular * spec * visibility
// With visibility = occlusion = unpainted = 1 this is impasto_blinn_phong.
vec3 impasto_blinn_phong_shadowed(vec3 n, vec3 l, vec3 v, vec3 decal, float ambient, vec3 diffuse, vec3 specular,
                                  float shininess, float blend, float unpainted, float visibility, float occlusion)
{
    float n_dot_l = dot(n, l);
    float spec = 0.0;
    if (n_dot_l > 0.0) {
        spec = pow(max(dot(n, normalize(l + v)), 0.0), shininess);
    }
    return diffuse * (max(n_dot_l, 0.0) * visibility + ambient * occlusion) * mix(vec3(unpainted), decal, blend)
           + specular * spec * visibility;
}

// How much of a light disk of angular `radius` (radians; 0: a point) centred `elevation` above the
// horizontal shows over a `horizon` elevation: the disk's area above a horizontal line.
float impasto_visible_fraction(float elevation, float horizon, float radius)
{
    if (radius <= 0.0) {
        return elevation > horizon ? 1.0 : 0.0;
    }
    float x = clamp((elevation - horizon) / radius, -1.0, 1.0);
    return (3.14159265 - acos(x) + x * sqrt(1.0 - x * x)) / 3.14159265;
}

// The horizon towards a directional light from the horizon map (the renderer's horizons.comp or
// horizons.frag: per azimuth, the steepest rise of the unscaled heights), as the tangent of its
// elevation: rises_a . weight_a + rises_b . weight_b (the two azimuths either side of the light's) at
// height scale |s| (the map of -h for s < 0).
float impasto_horizon_rise(vec4 rises_a, vec4 weight_a, vec4 rises_b, vec4 weight_b, float s)
{
    return abs(s) * (dot(rises_a, weight_a) + dot(rises_b, weight_b));
}

// How much of a directional light a texel sees, from the horizon map: the light's disk of angular
// `radius` centred `elevation` high over the horizon of impasto_horizon_rise. (A light of no size is seen
// where the rise is below tan(elevation), which needs no atan.)
// impasto.heightfield.horizon_visibility computes the same in NumPy.
float impasto_horizon_visibility(vec4 rises_a, vec4 weight_a, vec4 rises_b, vec4 weight_b, float s, float elevation,
                                 float radius)
{
    return impasto_visible_fraction(elevation, atan(impasto_horizon_rise(rises_a, weight_a, rises_b, weight_b, s)), radius);
}

// How much of the light a point of the displaced plane sees past the relief (1 lit, 0 in shadow).
// The plane is `aspect` wide and 1 tall, heights z = s (h - midlevel); `l` is the unit direction
// towards the light at the point, `reach` how far along the painting the ray may go (a point light's
// horizontal distance; a directional light: any large number), `z_max` the highest paint. The ray
// steps one texel (1 / rows) at a time, sampling bilinearly, until it leaves the painting, passes
// `reach`, rises above z_max or takes `max_steps` steps; the steepest rise seen is the horizon.
// impasto.heightfield.light_visibility computes the same in NumPy.
float impasto_light_visibility(sampler2D heights, vec2 uv, vec3 l, float s, float midlevel, float aspect,
                               float z_max, float reach, float radius, int max_steps)
{
    float lxy = length(l.xy);
    if (lxy < 1e-6) {
        return 1.0;
    }
    vec2 d = l.xy / lxy;
    float elevation = atan(l.z, lxy);
    float z0 = s * (textureLod(heights, uv, 0.0).r - midlevel);
    float step_len = 1.0 / float(textureSize(heights, 0).y);
    float low = max(elevation - radius, 1e-3);
    float far = min(reach, (z_max - z0) / tan(low));
    int steps = int(min(ceil(far / step_len), float(max_steps)));
    vec2 ray = vec2(d.x / aspect, d.y) * step_len;  // one step, in texture coordinates
    // the steepest rise so far, num / (den step_len), kept as a fraction: no division a step (a seventh
    // of the march on llvmpipe)
    float num = -1e30, den = 1.0;
    for (int k = 1; k <= steps; ++k) {
        vec2 q = uv + ray * float(k);
        if (q.x < 0.0 || q.x > 1.0 || q.y < 0.0 || q.y > 1.0) {
            break;
        }
        float rise = s * (textureLod(heights, q, 0.0).r - midlevel) - z0;
        bool steeper = rise * den > num * float(k);
        num = steeper ? rise : num;
        den = steeper ? float(k) : den;
    }
    return impasto_visible_fraction(elevation, atan(num / (den * step_len)), radius);
}

// sRGB transfer functions (IEC 61966-2-1).
vec3 impasto_srgb_to_linear(vec3 c)
{
    return mix(c / 12.92, pow((c + 0.055) / 1.055, vec3(2.4)), step(0.04045, c));
}

vec3 impasto_linear_to_srgb(vec3 c)
{
    return mix(c * 12.92, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(0.0031308, c));
}

// The same on a curved surface, in its tangent frame: the surface is taken as its tangent plane at the
// point (an approximation where it curves within a shadow's length). `normal` is the undisplaced
// surface's unit normal and grad_u, grad_v the gradients of the texture coordinates; the ray steps one
// texel at a time along the light's direction in the tangent plane.
float impasto_light_visibility_frame(sampler2D heights, vec2 uv, vec3 l, vec3 normal, vec3 grad_u, vec3 grad_v,
                                     float s, float midlevel, float z_max, float radius, int max_steps)
{
    float up = dot(l, normal);
    vec3 along = l - up * normal;
    float lxy = length(along);
    if (lxy < 1e-6) {
        return 1.0;
    }
    vec3 d = along / lxy;
    vec2 duv = vec2(dot(d, grad_u), dot(d, grad_v));  // texture coordinates per object unit along d
    vec2 size = vec2(textureSize(heights, 0));
    float step_len = 1.0 / max(max(abs(duv.x) * size.x, abs(duv.y) * size.y), 1e-6);
    float elevation = atan(up, lxy);
    float z0 = s * (textureLod(heights, uv, 0.0).r - midlevel);
    float low = max(elevation - radius, 1e-3);
    int steps = int(min(ceil((z_max - z0) / tan(low) / step_len), float(max_steps)));
    vec2 ray = duv * step_len;  // one step, in texture coordinates
    float num = -1e30, den = 1.0;  // the steepest rise so far, num / (den step_len), as in impasto_light_visibility
    for (int k = 1; k <= steps; ++k) {
        vec2 q = uv + ray * float(k);
        if (q.x < 0.0 || q.x > 1.0 || q.y < 0.0 || q.y > 1.0) {
            break;
        }
        float rise = s * (textureLod(heights, q, 0.0).r - midlevel) - z0;
        bool steeper = rise * den > num * float(k);
        num = steeper ? rise : num;
        den = steeper ? float(k) : den;
    }
    return impasto_visible_fraction(elevation, atan(num / (den * step_len)), radius);
}
