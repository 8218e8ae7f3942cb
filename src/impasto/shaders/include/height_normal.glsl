// Normal of a surface displaced along its normal by s * h(u, v)  (impasto/shaders/include).
//
//   n = normalize(N - s * (dh/du * grad_u + dh/dv * grad_v))
//
// N is the mesh's unit normal; grad_u, grad_v are the surface gradients of the texture coordinates
// (the dual basis of dP/du, dP/dv in the tangent plane; on the plane of aspect a: (1/a,0,0), (0,1,0));
// dh = (dh/du, dh/dv) per texture-coordinate unit. On the plane this is exactly
// normalize(-s dh/dx, -s dh/dy, 1), the normal of z = s h(x, y). Include it; it defines one function.
vec3 height_normal(vec3 N, vec3 grad_u, vec3 grad_v, vec2 dh, float s)
{
    return normalize(N - s * (dh.x * grad_u + dh.y * grad_v));
}
