//! Compute pipelines of the simulation: built once per device from the kernel registry
//! ([`crate::kernels`]), shared by every world on it.

use crate::kernels::{ADVECT, ADVECT_SCATTER, BRICKS, BRUSH, OVERFLOW, OVERFLOW_BRICKS, RESOLVE_BRICKS, SLOPE_APPLY, SLOPE_BRICKS, SLOPE_HEIGHTS, SLOPE_FLUX, WIND};
use crate::params::{Heuristic, Model, Reach};
use crate::plan::Kernel;
use crate::shaders::TextureLayout;

pub use crate::kernels::{FLUX_FORMAT, MASS_FORMAT, VELOCITY_FORMAT};

/// The simulation's pipelines and bind group layouts for one device.
#[derive(Debug)]
pub struct SimPipelines {
    layout: TextureLayout,
    pub(crate) advect_layout: wgpu::BindGroupLayout,
    pub(crate) wind_layout: wgpu::BindGroupLayout,
    pub(crate) overflow_layout: wgpu::BindGroupLayout,
    pub(crate) scatter_layout: wgpu::BindGroupLayout,
    pub(crate) slope_flux_layout: wgpu::BindGroupLayout,
    pub(crate) slope_apply_layout: wgpu::BindGroupLayout,
    pub(crate) slope_flux: wgpu::ComputePipeline,
    pub(crate) slope_apply: wgpu::ComputePipeline,
    /// By model (`Model as usize`): the advection kernels are specialised on it (contact.wgsl).
    pub(crate) scatter: [wgpu::ComputePipeline; 2],
    /// By model (`Model as usize`), like `scatter`.
    pub(crate) resolve: [wgpu::ComputePipeline; 2],
    /// Group 1 of every simulation kernel: the active bricks.
    pub(crate) brick_list_layout: wgpu::BindGroupLayout,
    pub(crate) plan_layout: wgpu::BindGroupLayout,
    pub(crate) plan_bricks: wgpu::ComputePipeline,
    pub(crate) overflow_plan_layout: wgpu::BindGroupLayout,
    pub(crate) plan_overflow: wgpu::ComputePipeline,
    pub(crate) prepare_overflow: wgpu::ComputePipeline,
    pub(crate) copy_back: wgpu::ComputePipeline,
    pub(crate) resolve_plan_layout: wgpu::BindGroupLayout,
    pub(crate) slope_plan_layout: wgpu::BindGroupLayout,
    pub(crate) plan_slope_heights: wgpu::ComputePipeline,
    pub(crate) plan_slope_flux: wgpu::ComputePipeline,
    pub(crate) slope_heights_layout: wgpu::BindGroupLayout,
    pub(crate) slope_heights: wgpu::ComputePipeline,
    pub(crate) plan_slope_apply: wgpu::ComputePipeline,
    pub(crate) prepare_slope: wgpu::ComputePipeline,
    pub(crate) slope_copy_back: wgpu::ComputePipeline,
    pub(crate) plan_resolve: wgpu::ComputePipeline,
    pub(crate) prepare_resolve: wgpu::ComputePipeline,
    pub(crate) brush_layout: wgpu::BindGroupLayout,
    pub(crate) brush: wgpu::ComputePipeline,
    pub(crate) prepare_bricks: wgpu::ComputePipeline,
    /// One per K, K = 1 first.
    /// advect[K index][model].
    advect: Vec<[wgpu::ComputePipeline; 2]>,
    wind: wgpu::ComputePipeline,
    overflow: [wgpu::ComputePipeline; 4],
}

impl SimPipelines {
    /// Compiles every simulation kernel for `device`, in the texture layout its backend needs.
    pub fn new(device: &wgpu::Device) -> Self {
        Self::with_layout(device, TextureLayout::for_backend(device.adapter_info().backend))
    }

    /// Compiles every simulation kernel for `device` in a given texture layout.
    pub fn with_layout(device: &wgpu::Device, tex: TextureLayout) -> Self {
        let [advect_layouts, mut wind_layouts, mut overflow_layouts, mut scatter_layouts, mut flux_layouts, mut apply_layouts, mut heights_layouts] =
            [&ADVECT, &WIND, &OVERFLOW, &ADVECT_SCATTER, &SLOPE_FLUX, &SLOPE_APPLY, &SLOPE_HEIGHTS].map(|k| k.bind_group_layouts(device, tex));
        // One brick-list layout for all of them, so one bind group serves every kernel.
        let brick_list_layout = advect_layouts[1].clone();
        wind_layouts[1] = brick_list_layout.clone();
        overflow_layouts[1] = brick_list_layout.clone();
        scatter_layouts[1] = brick_list_layout.clone();
        flux_layouts[1] = brick_list_layout.clone();
        apply_layouts[1] = brick_list_layout.clone();
        heights_layouts[1] = brick_list_layout.clone();
        let slope_heights =
            SLOPE_HEIGHTS.pipeline(device, &SLOPE_HEIGHTS.module(device, tex), &heights_layouts, "slope_heights", "loam.slope_heights", &[]);
        let slope_flux = SLOPE_FLUX.pipeline(device, &SLOPE_FLUX.module(device, tex), &flux_layouts, "slope_flux", "loam.slope_flux", &[]);
        let apply_module = SLOPE_APPLY.module(device, tex);
        let slope_apply = SLOPE_APPLY.pipeline(device, &apply_module, &apply_layouts, "slope_apply", "loam.slope_apply", &[]);
        let slope_copy_back = SLOPE_APPLY.pipeline(device, &apply_module, &apply_layouts, "copy_back", "loam.slope_apply.copy_back", &[]);
        let slope_plan_layouts = SLOPE_BRICKS.bind_group_layouts(device, tex);
        let slope_plan_module = SLOPE_BRICKS.module(device, tex);
        let [plan_slope_heights, plan_slope_flux, plan_slope_apply, prepare_slope] = [
            ("plan_slope_heights", "loam.slope_bricks.heights"),
            ("plan_slope_flux", "loam.slope_bricks.flux"),
            ("plan_slope_apply", "loam.slope_bricks.apply"),
            ("prepare_slope", "loam.slope_bricks.prepare"),
        ]
        .map(|(entry, label)| SLOPE_BRICKS.pipeline(device, &slope_plan_module, &slope_plan_layouts, entry, label, &[]));
        let scatter_module = ADVECT_SCATTER.module(device, tex);
        let model_constant = |m: Model| [("MODEL", m as u32 as f64)];
        let scatter = Model::ALL
            .map(|m| ADVECT_SCATTER.pipeline(device, &scatter_module, &scatter_layouts, "scatter", "loam.advect.scatter", &model_constant(m)));
        let resolve = Model::ALL
            .map(|m| ADVECT_SCATTER.pipeline(device, &scatter_module, &scatter_layouts, "resolve", "loam.advect.resolve", &model_constant(m)));
        let brush_layouts = BRUSH.bind_group_layouts(device, tex);
        let brush = BRUSH.pipeline(device, &BRUSH.module(device, tex), &brush_layouts, "brush", "loam.brush", &[]);
        let overflow_plan_layouts = OVERFLOW_BRICKS.bind_group_layouts(device, tex);
        let overflow_plan_module = OVERFLOW_BRICKS.module(device, tex);
        let plan_overflow =
            OVERFLOW_BRICKS.pipeline(device, &overflow_plan_module, &overflow_plan_layouts, "plan_overflow", "loam.overflow_bricks.plan", &[]);
        let prepare_overflow =
            OVERFLOW_BRICKS.pipeline(device, &overflow_plan_module, &overflow_plan_layouts, "prepare_overflow", "loam.overflow_bricks.prepare", &[]);
        let resolve_plan_layouts = RESOLVE_BRICKS.bind_group_layouts(device, tex);
        let resolve_plan_module = RESOLVE_BRICKS.module(device, tex);
        let plan_resolve =
            RESOLVE_BRICKS.pipeline(device, &resolve_plan_module, &resolve_plan_layouts, "plan_resolve", "loam.resolve_bricks.plan", &[]);
        let prepare_resolve =
            RESOLVE_BRICKS.pipeline(device, &resolve_plan_module, &resolve_plan_layouts, "prepare_resolve", "loam.resolve_bricks.prepare", &[]);
        let plan_layouts = BRICKS.bind_group_layouts(device, tex);
        let bricks_module = BRICKS.module(device, tex);
        let plan_bricks = BRICKS.pipeline(device, &bricks_module, &plan_layouts, "plan_bricks", "loam.bricks.plan", &[]);
        let prepare_bricks = BRICKS.pipeline(device, &bricks_module, &plan_layouts, "prepare_bricks", "loam.bricks.prepare", &[]);
        let advect_module = ADVECT.module(device, tex);
        let advect = Reach::seed()
            .map(|k| {
                let label = Kernel::Advect { k }.label();
                Model::ALL.map(|m| ADVECT.pipeline(device, &advect_module, &advect_layouts, "advect", label, &[("K", k.get() as f64), ("MODEL", m as u32 as f64)]))
            })
            .collect();
        let wind = WIND.pipeline(device, &WIND.module(device, tex), &wind_layouts, "wind", Kernel::Wind.label(), &[]);
        let overflow_module = OVERFLOW.module(device, tex);
        let copy_back = OVERFLOW.pipeline(device, &overflow_module, &overflow_layouts, "copy_back", "loam.overflow.copy_back", &[("HEURISTIC", 1.0)]);
        let overflow = Heuristic::ALL.map(|h| {
            let constants = [("HEURISTIC", h.number() as f64)];
            OVERFLOW.pipeline(device, &overflow_module, &overflow_layouts, "overflow", Kernel::Overflow(h).label(), &constants)
        });
        let first = |v: Vec<wgpu::BindGroupLayout>| v.into_iter().next().expect("the registry declares group 0");
        Self {
            layout: tex,
            advect_layout: first(advect_layouts),
            wind_layout: first(wind_layouts),
            overflow_layout: first(overflow_layouts),
            scatter_layout: first(scatter_layouts),
            slope_flux_layout: first(flux_layouts),
            slope_apply_layout: first(apply_layouts),
            slope_flux,
            slope_apply,
            scatter,
            resolve,
            brick_list_layout,
            plan_layout: first(plan_layouts),
            plan_bricks,
            prepare_bricks,
            overflow_plan_layout: first(overflow_plan_layouts),
            plan_overflow,
            prepare_overflow,
            copy_back,
            resolve_plan_layout: first(resolve_plan_layouts),
            slope_plan_layout: first(slope_plan_layouts),
            plan_slope_heights,
            plan_slope_flux,
            slope_heights_layout: first(heights_layouts),
            slope_heights,
            plan_slope_apply,
            prepare_slope,
            slope_copy_back,
            plan_resolve,
            prepare_resolve,
            brush_layout: first(brush_layouts),
            brush,
            advect,
            wind,
            overflow,
        }
    }

    /// The texture layout these pipelines read and write.
    pub fn layout(&self) -> TextureLayout {
        self.layout
    }

    /// The gathering advection kernel for `k` and `model`, compiled for the seed's K only.
    pub(crate) fn gather(&self, k: Reach, model: Model) -> Option<&wgpu::ComputePipeline> {
        self.advect.get(k.index()).map(|by_model| &by_model[model as usize])
    }

    /// Scattering advection's two kernels for `model`: the scatter and the resolve.
    pub(crate) fn scatter(&self, model: Model) -> (&wgpu::ComputePipeline, &wgpu::ComputePipeline) {
        (&self.scatter[model as usize], &self.resolve[model as usize])
    }

    /// The pipeline of a one-pass kernel (wind, overflow) in `model`; advection is
    /// [`SimPipelines::gather`] or [`SimPipelines::scatter`] (scatter + resolve), and this
    /// gives its scatter.
    pub(crate) fn pipeline(&self, kernel: Kernel, model: Model) -> &wgpu::ComputePipeline {
        match kernel {
            Kernel::Advect { .. } => &self.scatter[model as usize],
            Kernel::Wind => &self.wind,
            Kernel::Slope => &self.slope_apply,
            Kernel::Overflow(h) => &self.overflow[(h.number() - 1) as usize],
        }
    }
}
