//! Recording an extraction: everything classified, or only the cells whose samples changed.

use std::sync::atomic::Ordering;

use wgpu::util::DeviceExt;

use super::{Surface, SurfacePipelines, CLASSIFY, CLASSIFY_BLOCKS, COMPACT, GENERATE, GENERATE_GROUP, PREPARE_DRAW, PREPARE_GENERATE};
use crate::GpuTimer;

impl Surface {
    /// Records an extraction that classifies again only the cells whose samples lie in
    /// `changed`: the 4³ blocks of voxels (block coordinates) in which the mass behind
    /// `mass_view` differs from what this surface's last extraction read. The other cells keep
    /// their cases; the triangles are made anew for every cell on the surface, so the result is
    /// the full extraction's. The first extraction, or one at another iso value, classifies
    /// everything.
    #[allow(clippy::too_many_arguments)] // encode_extract_timed's, and what changed
    pub fn encode_extract_changed(
        &self,
        pipelines: &SurfacePipelines,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        mass_view: &wgpu::TextureView,
        iso: f32,
        changed: &[[u32; 3]],
        timer: Option<&mut GpuTimer>,
    ) {
        self.encode(pipelines, device, encoder, mass_view, iso, Some(changed), timer);
    }

    /// The 4³ blocks of cells whose cases the voxel blocks `changed` affect, packed as
    /// `classify_blocks` reads them (a voxel is a corner of the cells at it and one below it).
    fn cell_blocks(&self, changed: &[[u32; 3]]) -> Vec<u32> {
        let brick = crate::model::WORKGROUP_EDGE;
        let grid = self.size.map(|d| (d + 1).div_ceil(brick));
        let mut marked = vec![false; (grid[0] * grid[1] * grid[2]) as usize];
        let mut out = vec![0];
        for b in changed {
            for dz in 0..2 {
                for dy in 0..2 {
                    for dx in 0..2 {
                        let c = [b[0] + dx, b[1] + dy, b[2] + dz];
                        if (0..3).any(|a| c[a] >= grid[a]) {
                            continue;
                        }
                        let i = (c[0] + grid[0] * (c[1] + grid[1] * c[2])) as usize;
                        if !std::mem::replace(&mut marked[i], true) {
                            out.push(c[0] | (c[1] << 10) | (c[2] << 20));
                        }
                    }
                }
            }
        }
        out[0] = out.len() as u32 - 1;
        out
    }

    #[allow(clippy::too_many_arguments)]
    pub(super) fn encode(
        &self,
        pipelines: &SurfacePipelines,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        mass_view: &wgpu::TextureView,
        iso: f32,
        changed: Option<&[[u32; 3]]>,
        mut timer: Option<&mut GpuTimer>,
    ) {
        let (group, dispatch_group) = self.bind_groups(pipelines, device, mass_view, iso);
        let iso_bits = iso.to_bits() as u64;
        let cases_valid = self.cases_iso.swap(iso_bits, Ordering::Relaxed) == iso_bits;
        let incremental = changed.filter(|_| cases_valid);
        if incremental.is_some_and(|c| c.is_empty()) && self.extracted.load(Ordering::Relaxed) {
            return; // nothing changed: the last extraction's triangles stand
        }
        self.extracted.store(true, Ordering::Relaxed);
        let blocks = incremental.map(|c| {
            let words = self.cell_blocks(c);
            let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("loam.surface.blocks"),
                contents: bytemuck::cast_slice(&words),
                usage: wgpu::BufferUsages::STORAGE,
            });
            let resources = [("blocks", crate::kernels::Resource::Buffer("blocks", &buffer))];
            let group = crate::kernels::SURFACE.bind_group(device, &pipelines.blocks_layout, 2, &resources).expect(super::REGISTRY_MATCH);
            (words[0], group)
        });
        encoder.clear_buffer(&self.counters, 0, None);
        let cells = self.cells as u32;
        let mut plan = vec![];
        if blocks.is_some() {
            plan.extend([CLASSIFY_BLOCKS, COMPACT]);
        } else {
            plan.push(CLASSIFY);
        }
        plan.extend([PREPARE_GENERATE, GENERATE, PREPARE_DRAW]);
        for entry in plan {
            let kernel = &pipelines.pipelines[entry];
            let timestamp_writes = timer.as_deref_mut().and_then(|t| t.pass_writes(kernel.label));
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some(kernel.label), timestamp_writes });
            pass.set_pipeline(&kernel.pipeline);
            pass.set_bind_group(0, &group, &[]);
            match entry {
                CLASSIFY => {
                    let g = self.size.map(|d| (d + 1).div_ceil(crate::model::WORKGROUP_EDGE));
                    pass.dispatch_workgroups(g[0], g[1], g[2]);
                }
                CLASSIFY_BLOCKS => {
                    let (count, blocks_group) = blocks.as_ref().expect("blocks made above");
                    pass.set_bind_group(1, &dispatch_group, &[]);
                    pass.set_bind_group(2, blocks_group, &[]);
                    let (x, y) = crate::tiling::split_groups(*count);
                    pass.dispatch_workgroups(x, y, 1);
                }
                COMPACT => {
                    let (x, y) = crate::tiling::split_groups(cells.div_ceil(GENERATE_GROUP));
                    pass.dispatch_workgroups(x, y, 1);
                }
                PREPARE_GENERATE => {
                    pass.set_bind_group(1, &dispatch_group, &[]);
                    pass.dispatch_workgroups(1, 1, 1);
                }
                GENERATE => pass.dispatch_workgroups_indirect(&self.dispatch, 0),
                _ => pass.dispatch_workgroups(1, 1, 1),
            }
        }
    }
}
