// Vectors and matrices: swizzles, splats, vector-scalar operators, matrix
// products (scalarised FMul/FAdd chains), transpose, determinant, geometry.
@group(0) @binding(0) var<storage, read_write> out: array<vec4<f32>, 4>;

@compute @workgroup_size(1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let t = f32(id.x);
    let v = vec3<f32>(t, 2.0, -1.0);
    let m = mat3x3<f32>(v, v.zxy, vec3<f32>(1.0, t, 0.5));
    let w = m * v + v * 2.0;
    let r = v * m;
    let p = m * transpose(m);
    out[0] = vec4<f32>(w, determinant(m));
    out[1] = vec4<f32>(r.zyx, dot(v, w));
    out[2] = vec4<f32>(normalize(cross(v, w)), length(p[1]));
    out[3] = vec4<f32>(mix(v, w, 0.25), smoothstep(0.0, 4.0, t)).wzyx;
}
