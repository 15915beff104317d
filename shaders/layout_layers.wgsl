// loam: texel access for grids held in 2D array textures, one layer per z (the GL backend:
// wgpu-hal's GL binds a 3D storage texture as a single layer, so only z = 0 would be written).
// loam-core rewrites the kernels' texture_3d / texture_storage_3d to their 2D-array forms.
fn load_u(t: texture_2d_array<u32>, p: vec3<i32>) -> vec4<u32> {
    return textureLoad(t, p.xy, p.z, 0);
}
fn load_i(t: texture_2d_array<i32>, p: vec3<i32>) -> vec4<i32> {
    return textureLoad(t, p.xy, p.z, 0);
}
