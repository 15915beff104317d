//! CPU port of `shaders/wind.wgsl` (`loam.wind`).

use super::common::*;
use crate::StepUniforms;

/// Inside the grid, not rock (wind does not blow through it) and holding no sand.
fn is_empty(mass_in: &[u32], u: &StepUniforms, solid: &crate::Solid, p: V3) -> bool {
    is_open(solid, p, u.size) && mass_in[index(p, u.size)] == 0
}

/// `loam.wind` over the whole grid.
pub fn wind(u: &StepUniforms, (mass_in, velocity_in, solid): super::contact::Inputs<'_>, velocity_out: &mut [[i32; 4]]) {
    for_each_voxel(u, |x| {
        let i = index(x, u.size);
        let vt = velocity_in[i];
        let mut v = [vt[0], vt[1], vt[2]];
        if mass_in[i] != 0 {
            let w = u.wind_step;
            for a in 0..3 {
                if w[a] != 0 {
                    let mut up = x;
                    up[a] -= w[a].signum();
                    if is_empty(mass_in, u, solid, up) {
                        v[a] = v[a].wrapping_add(w[a]);
                    }
                }
            }
            v = v.map(|c| c.clamp(-u.max_speed, u.max_speed));
        }
        velocity_out[i] = [v[0], v[1], v[2], vt[3]];
    });
}
