// loam.copy: the roofline reference. Reads one mass texel (R32Uint) and one velocity texel
// (Rgba32Sint) and writes them to the other pair of textures: 20 bytes read + 20 bytes written
// per voxel, the least traffic a kernel over the simulation's state can have. Same storage,
// same layout (3D textures, or 2D arrays on GL), same 4x4x4 workgroups as the simulation kernels.

struct CopyUniforms {
    size: vec3<u32>,
    _pad: u32,
};

@group(0) @binding(0) var<uniform> u: CopyUniforms;
@group(0) @binding(1) var mass_in: texture_3d<u32>;
@group(0) @binding(2) var velocity_in: texture_3d<i32>;
@group(0) @binding(3) var mass_out: texture_storage_3d<r32uint, write>;
@group(0) @binding(4) var velocity_out: texture_storage_3d<rgba32sint, write>;

@compute @workgroup_size(WORKGROUP_EDGE, WORKGROUP_EDGE, WORKGROUP_EDGE)
fn copy(@builtin(global_invocation_id) gid: vec3<u32>) {
    if any(gid >= u.size) {
        return;
    }
    let x = vec3<i32>(gid);
    textureStore(mass_out, STORE_AT(x), load_u(mass_in, x));
    textureStore(velocity_out, STORE_AT(x), load_i(velocity_in, x));
}
