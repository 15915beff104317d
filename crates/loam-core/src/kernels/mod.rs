//! The kernel registry: every compute kernel Loam compiles is declared here once — its label,
//! WGSL parts, entry points with their workgroup sizes, override constants and bindings — and
//! its bind-group layouts and pipelines are built from that declaration. `tests/shaders.rs`
//! checks each declaration against naga's reflection of the assembled WGSL (bindings, their
//! types, workgroup sizes, overrides), so a kernel and its table cannot drift apart.

mod defs;

pub use defs::*;

use crate::shaders::{self, TextureLayout};
use crate::Error;

/// What a binding holds, as the host sees it.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum BindingKind {
    /// A uniform buffer.
    Uniform,
    /// A grid texture read with `textureLoad` (3D, or a 2D array on GL).
    GridRead(wgpu::TextureSampleType),
    /// A write-only grid storage texture of this format.
    GridWrite(wgpu::TextureFormat),
    /// A storage buffer.
    Storage {
        /// Read-only in the shader.
        read_only: bool,
    },
}

/// One binding of a kernel's bind group.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct Binding {
    /// `@binding(n)`.
    pub binding: u32,
    /// The WGSL variable's name.
    pub name: &'static str,
    /// What it holds.
    pub kind: BindingKind,
}

/// One entry point of a kernel module.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct EntryPoint {
    /// The WGSL function (the CPU reference has the same name).
    pub name: &'static str,
    /// The label of its pipeline and of the compute passes (and timer scopes) that run it; a
    /// kernel compiled per override value may label each pass more finely (`loam.overflow.h2`).
    pub label: &'static str,
    /// `@workgroup_size`.
    pub workgroup: [u32; 3],
    /// Bind groups the entry point uses: groups `0..groups` of the kernel.
    pub groups: usize,
}

/// A compute kernel: one WGSL module and everything needed to build its pipelines.
#[derive(Copy, Clone, Debug)]
pub struct KernelDef {
    /// Label prefix of the module, layouts and pipelines (`loam.advect`).
    pub label: &'static str,
    /// WGSL parts after the generated preludes, concatenated in order.
    pub parts: &'static [&'static str],
    /// Entry points.
    pub entry_points: &'static [EntryPoint],
    /// Pipeline-overridable constants (`override NAME`); read by the naga test (tests/shaders.rs).
    #[cfg_attr(not(feature = "internals"), allow(dead_code))]
    pub overrides: &'static [&'static str],
    /// Bindings of each bind group, group 0 first.
    pub groups: &'static [&'static [Binding]],
}

impl Binding {
    /// The wgpu layout entry of this binding for grids in `layout`.
    pub fn layout_entry(&self, layout: TextureLayout) -> wgpu::BindGroupLayoutEntry {
        let buffer = |ty| wgpu::BindingType::Buffer { ty, has_dynamic_offset: false, min_binding_size: None };
        let ty = match self.kind {
            BindingKind::Uniform => buffer(wgpu::BufferBindingType::Uniform),
            BindingKind::Storage { read_only } => buffer(wgpu::BufferBindingType::Storage { read_only }),
            BindingKind::GridRead(sample_type) => {
                wgpu::BindingType::Texture { sample_type, view_dimension: layout.view_dimension(), multisampled: false }
            }
            BindingKind::GridWrite(format) => wgpu::BindingType::StorageTexture {
                access: wgpu::StorageTextureAccess::WriteOnly,
                format,
                view_dimension: layout.view_dimension(),
            },
        };
        wgpu::BindGroupLayoutEntry { binding: self.binding, visibility: wgpu::ShaderStages::COMPUTE, ty, count: None }
    }
}

impl KernelDef {
    /// The kernel's full WGSL for `layout` (see [`shaders::assemble`]).
    pub fn source(&self, layout: TextureLayout) -> String {
        shaders::assemble(layout, self.parts)
    }

    /// The entry point called `name`.
    pub fn entry(&self, name: &str) -> Option<&EntryPoint> {
        self.entry_points.iter().find(|e| e.name == name)
    }

    /// How many of the bindings the pipeline of entry point `name` holds (the groups it
    /// declares) are of a kind `is`: what a device's per-stage limits count.
    pub fn bindings_counted(&self, name: &str, is: fn(&BindingKind) -> bool) -> u32 {
        let groups = self.entry(name).map_or(self.groups.len(), |e| e.groups);
        self.groups[..groups].iter().flat_map(|g| g.iter()).filter(|b| is(&b.kind)).count() as u32
    }

    /// The storage buffers the pipeline of entry point `name` binds.
    pub fn storage_buffers(&self, name: &str) -> u32 {
        self.bindings_counted(name, |k| matches!(k, BindingKind::Storage { .. }))
    }

    /// The kernel's bind-group layouts for grids in `layout`, group 0 first.
    pub fn bind_group_layouts(&self, device: &wgpu::Device, layout: TextureLayout) -> Vec<wgpu::BindGroupLayout> {
        self.groups
            .iter()
            .enumerate()
            .map(|(g, bindings)| {
                let entries: Vec<_> = bindings.iter().map(|b| b.layout_entry(layout)).collect();
                let label = format!("{}.group{g}", self.label);
                device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some(&label), entries: &entries })
            })
            .collect()
    }

    /// Compiles the module for `layout`.
    pub fn module(&self, device: &wgpu::Device, layout: TextureLayout) -> wgpu::ShaderModule {
        device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(self.label),
            source: wgpu::ShaderSource::Wgsl(self.source(layout).into()),
        })
    }

    /// The pipeline of entry point `entry`, labelled as the registry says, with override
    /// `constants`, over the kernel's first `groups` bind-group layouts (`layouts` from
    /// [`KernelDef::bind_group_layouts`]).
    ///
    /// # Panics
    /// If `entry` is not one of the kernel's entry points: the registry is static, so that is a
    /// bug in Loam, not bad input.
    pub fn pipeline(&self, device: &wgpu::Device, module: &wgpu::ShaderModule, layouts: &[wgpu::BindGroupLayout], entry: &str, constants: &[(&str, f64)]) -> ComputeKernel {
        let label = self.entry_or_panic(entry).label;
        self.pipeline_labelled(device, module, layouts, entry, label, constants)
    }

    /// [`KernelDef::pipeline`] labelled `label`: for a kernel compiled once per override value,
    /// whose passes are labelled per value (`loam.advect.k2`, `loam.overflow.h3`).
    pub fn pipeline_labelled(
        &self,
        device: &wgpu::Device,
        module: &wgpu::ShaderModule,
        layouts: &[wgpu::BindGroupLayout],
        entry: &str,
        label: &'static str,
        constants: &[(&str, f64)],
    ) -> ComputeKernel {
        let groups = self.entry_or_panic(entry).groups;
        let groups: Vec<Option<&wgpu::BindGroupLayout>> = layouts[..groups].iter().map(Some).collect();
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some(label),
            bind_group_layouts: &groups,
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(label),
            layout: Some(&pipeline_layout),
            module,
            entry_point: Some(entry),
            compilation_options: wgpu::PipelineCompilationOptions { constants, ..Default::default() },
            cache: None,
        });
        ComputeKernel { pipeline, label }
    }

    fn entry_or_panic(&self, entry: &str) -> &EntryPoint {
        self.entry(entry).unwrap_or_else(|| panic!("{}: no entry point {entry}", self.label))
    }

    /// A bind group of group `group` from resources given by binding name. Checked as it is
    /// made: every binding of the group is given once, no unknown name is given, a texture goes
    /// where the registry declares a texture, and each resource holds what its binding holds
    /// ([`Binding::holds`]), so two same-typed resources swapped are refused.
    pub fn bind_group(
        &self,
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        group: usize,
        resources: &[(&str, Resource<'_>)],
    ) -> Result<wgpu::BindGroup, Error> {
        let given: Vec<_> = resources.iter().map(|(name, r)| (*name, r.holds(), matches!(r, Resource::Texture(..)))).collect();
        self.check_bindings(group, &given)?;
        let entries: Vec<_> = self.groups[group]
            .iter()
            .map(|b| {
                let (_, resource) = resources.iter().find(|(n, _)| *n == b.name).expect("checked: every binding is given");
                let resource = match *resource {
                    Resource::Texture(_, view) => wgpu::BindingResource::TextureView(view),
                    Resource::Buffer(_, buffer) => buffer.as_entire_binding(),
                };
                wgpu::BindGroupEntry { binding: b.binding, resource }
            })
            .collect();
        let label = format!("{}.group{group}", self.label);
        Ok(device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some(&label), layout, entries: &entries }))
    }

    /// What [`KernelDef::bind_group`] checks, on (binding name, what the resource holds,
    /// whether it is a texture) per resource given.
    pub fn check_bindings(&self, group: usize, given: &[(&str, &str, bool)]) -> Result<(), Error> {
        let wrong = |what: String| Error::Binding(format!("{} group {group}: {what}", self.label));
        let bindings = self.groups.get(group).ok_or_else(|| wrong("no such group".into()))?;
        if let Some((name, ..)) = given.iter().find(|(n, ..)| !bindings.iter().any(|b| b.name == *n)) {
            return Err(wrong(format!("no binding named {name}")));
        }
        for b in bindings.iter() {
            let mut named = given.iter().filter(|(n, ..)| *n == b.name);
            let &(_, holds, texture) = named.next().ok_or_else(|| wrong(format!("binding {} ({}) is not given", b.binding, b.name)))?;
            if named.next().is_some() {
                return Err(wrong(format!("binding {} is given twice", b.name)));
            }
            let wants_texture = matches!(b.kind, BindingKind::GridRead(_) | BindingKind::GridWrite(_));
            if texture != wants_texture {
                return Err(wrong(format!("binding {} wants a {}", b.name, if wants_texture { "texture" } else { "buffer" })));
            }
            if !b.accepts(holds) {
                return Err(wrong(format!("binding {} holds {}, given {holds}", b.name, b.holds())));
            }
        }
        Ok(())
    }
}

/// A compiled entry point and the label of the passes that run it.
#[derive(Debug)]
pub struct ComputeKernel {
    /// The pipeline.
    pub pipeline: wgpu::ComputePipeline,
    /// Its compute passes' label and timer scope (from the registry).
    pub label: &'static str,
}

/// A resource given to [`KernelDef::bind_group`], with what it holds (`mass`, `heights`,
/// `slope_resting`, `overflow_list`): the name a binding's [`Binding::holds`] must accept.
#[derive(Copy, Clone, Debug)]
pub enum Resource<'a> {
    /// A grid texture's view.
    Texture(&'static str, &'a wgpu::TextureView),
    /// A buffer.
    Buffer(&'static str, &'a wgpu::Buffer),
}

impl Resource<'_> {
    /// What the resource holds.
    pub fn holds(&self) -> &'static str {
        match *self {
            Resource::Texture(holds, _) | Resource::Buffer(holds, _) => holds,
        }
    }
}

impl Binding {
    /// What the binding holds: its name without a `brick_` prefix or a direction suffix
    /// (`_in`, `_out`, `_last`, `_now`, `_next`, `_start`), so `mass_in` and `mass_out` hold
    /// mass and `heights_in` heights. `brick_list` (group 1 of the simulation kernels) holds
    /// any list.
    pub fn holds(&self) -> &'static str {
        let name = self.name.strip_prefix("brick_").unwrap_or(self.name);
        ["_in", "_out", "_last", "_now", "_next", "_start"].iter().find_map(|s| name.strip_suffix(s)).unwrap_or(name)
    }

    /// Whether a resource holding `holds` may be bound here.
    pub fn accepts(&self, holds: &str) -> bool {
        let wants = self.holds();
        wants == holds || (wants == "list" && holds.ends_with("_list"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `loam.slope_flux`'s group 0 as a world gives it.
    fn slope_flux_given() -> Vec<(&'static str, &'static str, bool)> {
        vec![
            ("u", "u", false),
            ("mass_in", "mass", true),
            ("velocity_in", "velocity", true),
            ("flux_out", "flux", true),
            ("heights_in", "heights", true),
            ("slope_sending", "slope_sending", false),
        ]
    }

    #[test]
    fn a_bind_group_by_name_takes_each_resource_where_the_registry_declares_it() {
        assert!(SLOPE_FLUX.check_bindings(0, &slope_flux_given()).is_ok());
        // Order does not matter: bindings are found by name.
        let mut reversed = slope_flux_given();
        reversed.reverse();
        assert!(SLOPE_FLUX.check_bindings(0, &reversed).is_ok());
    }

    #[test]
    fn two_same_typed_resources_swapped_are_refused() {
        // mass_in and heights_in are both R32Uint grids read with textureLoad: by position the
        // swap would validate and run. By name, what each resource holds is checked.
        let mut swapped = slope_flux_given();
        swapped[1] = ("mass_in", "heights", true);
        swapped[4] = ("heights_in", "mass", true);
        let e = SLOPE_FLUX.check_bindings(0, &swapped).unwrap_err().to_string();
        assert!(e.contains("binding mass_in holds mass, given heights"), "{e}");
        // Two flag buffers swapped.
        let given = [("bricks", "bricks", false), ("overfull_last", "overfull", false), ("overfull_next", "overfull", false), ("overflow_list", "overflow_args", false), ("overflow_args", "overflow_list", false)];
        assert!(OVERFLOW_BRICKS.check_bindings(0, &given).is_err());
    }

    #[test]
    fn a_missing_a_doubled_an_unknown_or_a_mistyped_binding_is_refused() {
        let missing: Vec<_> = slope_flux_given().into_iter().filter(|g| g.0 != "heights_in").collect();
        assert!(SLOPE_FLUX.check_bindings(0, &missing).unwrap_err().to_string().contains("heights_in"));
        let mut doubled = slope_flux_given();
        doubled.push(("mass_in", "mass", true));
        assert!(SLOPE_FLUX.check_bindings(0, &doubled).unwrap_err().to_string().contains("twice"));
        let mut unknown = slope_flux_given();
        unknown.push(("mass_out", "mass", true));
        assert!(SLOPE_FLUX.check_bindings(0, &unknown).unwrap_err().to_string().contains("no binding named mass_out"));
        let mut buffer_for_texture = slope_flux_given();
        buffer_for_texture[1] = ("mass_in", "mass", false);
        assert!(SLOPE_FLUX.check_bindings(0, &buffer_for_texture).unwrap_err().to_string().contains("wants a texture"));
    }

    #[test]
    fn every_binding_of_the_registry_holds_something_named() {
        // Each binding's `holds` is a resource name the host side gives (see gpu/stages).
        let known = [
            "u", "mass", "velocity", "flux", "heights", "acc", "active", "must_resolve", "slope_resting", "slope_sending", "bricks", "list", "changed",
            "overfull", "occupied", "active_list", "source_list", "dispatch_args", "overfull_end", "overflow_list", "overflow_args", "resolve_list",
            "resolve_args", "slope_list", "slope_args", "stroke", "amounts", "moved", "tables", "counters", "active_cells", "cases", "vertices",
            "draw_args", "blocks", "solid", "rock_near", "header", "bodies", "masks", "body_acc", "forces",
        ];
        for def in ALL {
            for b in def.groups.iter().flat_map(|g| g.iter()) {
                assert!(known.contains(&b.holds()), "{}: {} holds {}", def.label, b.name, b.holds());
            }
        }
    }
}
