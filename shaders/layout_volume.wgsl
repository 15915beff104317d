// loam: texel access for grids held in 3D textures (Vulkan, Metal, DX12).
// Kernels declare texture_3d / texture_storage_3d and store with STORE_AT(x).
fn load_u(t: texture_3d<u32>, p: vec3<i32>) -> vec4<u32> {
    return textureLoad(t, p, 0);
}
fn load_i(t: texture_3d<i32>, p: vec3<i32>) -> vec4<i32> {
    return textureLoad(t, p, 0);
}
