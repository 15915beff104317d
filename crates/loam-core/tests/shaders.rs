//! Every kernel of the registry is validated by naga without a GPU, and its declaration
//! (bindings and their types, entry points and workgroup sizes, overrides) is checked against
//! naga's reflection of the assembled WGSL; the uniform structs' layouts against `#[repr(C)]`;
//! the shared constants against the Rust ones.

use loam_core::kernels::{self, BindingKind, KernelDef};
use loam_core::shaders::{self, TextureLayout};
use loam_core::{Heuristic, Reach};

fn parse(label: &str, src: &str) -> (naga::Module, naga::valid::ModuleInfo) {
    let module = naga::front::wgsl::parse_str(src).unwrap_or_else(|e| panic!("{label}: {}", e.emit_to_string(src)));
    let info = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::default())
        .validate(&module)
        .unwrap_or_else(|e| panic!("{label}: {}", e.emit_to_string(src)));
    (module, info)
}

fn each_kernel_and_layout() -> impl Iterator<Item = (&'static KernelDef, TextureLayout)> {
    kernels::ALL.into_iter().flat_map(|k| TextureLayout::ALL.map(|l| (k, l)))
}

/// The registry's kind of a naga global, if it is one the registry can declare.
fn reflected_kind(module: &naga::Module, var: &naga::GlobalVariable, layout: TextureLayout) -> Option<BindingKind> {
    use naga::{AddressSpace, ImageClass, ImageDimension, ScalarKind, StorageAccess, TypeInner};
    match var.space {
        AddressSpace::Uniform => Some(BindingKind::Uniform),
        AddressSpace::Storage { access } => Some(BindingKind::Storage { read_only: !access.contains(StorageAccess::STORE) }),
        AddressSpace::Handle => {
            let TypeInner::Image { dim, arrayed, class } = module.types[var.ty].inner else { return None };
            let grid_dim = match layout {
                TextureLayout::Volume => dim == ImageDimension::D3 && !arrayed,
                TextureLayout::Layers => dim == ImageDimension::D2 && arrayed,
            };
            if !grid_dim {
                return None;
            }
            match class {
                ImageClass::Sampled { kind: ScalarKind::Uint, multi: false } => {
                    Some(BindingKind::GridRead(wgpu::TextureSampleType::Uint))
                }
                ImageClass::Sampled { kind: ScalarKind::Sint, multi: false } => {
                    Some(BindingKind::GridRead(wgpu::TextureSampleType::Sint))
                }
                ImageClass::Storage { format, access } if !access.contains(StorageAccess::LOAD) => {
                    let format = match format {
                        naga::StorageFormat::R32Uint => wgpu::TextureFormat::R32Uint,
                        naga::StorageFormat::Rgba32Sint => wgpu::TextureFormat::Rgba32Sint,
                        naga::StorageFormat::Rgba32Uint => wgpu::TextureFormat::Rgba32Uint,
                        _ => return None,
                    };
                    Some(BindingKind::GridWrite(format))
                }
                _ => None,
            }
        }
        _ => None,
    }
}

#[test]
fn every_kernel_validates_and_matches_its_declaration() {
    for (k, layout) in each_kernel_and_layout() {
        let (module, _) = parse(k.label, &k.source(layout));
        // Bindings: the same set, with the same names and kinds, as declared.
        let mut reflected: Vec<(u32, u32, String, Option<BindingKind>)> = module
            .global_variables
            .iter()
            .filter_map(|(_, v)| v.binding.as_ref().map(|b| (b.group, b.binding, v.name.clone().unwrap_or_default(), reflected_kind(&module, v, layout))))
            .collect();
        reflected.sort_by_key(|r| (r.0, r.1));
        let declared: Vec<(u32, u32, String, Option<BindingKind>)> = k
            .groups
            .iter()
            .enumerate()
            .flat_map(|(g, bs)| bs.iter().map(move |b| (g as u32, b.binding, b.name.to_string(), Some(b.kind))))
            .collect();
        assert_eq!(reflected, declared, "{} ({layout:?}): bindings", k.label);
        // Entry points: the declared ones, with their workgroup sizes, and no others.
        let mut names: Vec<&str> = module.entry_points.iter().map(|e| e.name.as_str()).collect();
        names.sort();
        let mut wanted: Vec<&str> = k.entry_points.iter().map(|e| e.name).collect();
        wanted.sort();
        assert_eq!(names, wanted, "{}: entry points", k.label);
        for e in k.entry_points {
            let ep = module.entry_points.iter().find(|m| m.name == e.name).unwrap();
            assert_eq!(ep.workgroup_size, e.workgroup, "{}::{}: workgroup size", k.label, e.name);
            assert!(e.groups >= 1 && e.groups <= k.groups.len(), "{}::{}: groups", k.label, e.name);
        }
        // Overrides: exactly the declared names.
        let overrides: Vec<String> = module.overrides.iter().filter_map(|(_, o)| o.name.clone()).collect();
        assert_eq!(overrides, k.overrides.iter().map(|s| s.to_string()).collect::<Vec<_>>(), "{}: overrides", k.label);
    }
}

#[test]
fn entry_points_use_only_the_groups_they_declare() {
    // An entry point declared with `groups: n` must not touch a binding of group n or above,
    // or its pipeline layout would lack that group.
    for (k, layout) in each_kernel_and_layout() {
        let (module, info) = parse(k.label, &k.source(layout));
        for (i, ep) in module.entry_points.iter().enumerate() {
            let groups = k.entry(&ep.name).unwrap().groups as u32;
            let ep_info = info.get_entry_point(i);
            for (handle, var) in module.global_variables.iter() {
                let Some(b) = &var.binding else { continue };
                if b.group >= groups {
                    assert!(ep_info[handle].is_empty(), "{}::{} uses group {} but declares {groups}", k.label, ep.name, b.group);
                }
            }
        }
    }
}

#[test]
fn every_pipeline_fits_webgpus_default_limits_but_scattering() {
    // What a browser grants without asking (wgpu's `Limits::defaults()` is WebGPU's): storage
    // buffers, storage textures, sampled textures and uniform buffers per stage, bind groups and
    // workgroup sizes, counted over the groups each entry point's pipeline layout holds. (A
    // read-write storage texture would fail the binding test above: none is declared.)
    // Scattering advection alone binds more storage buffers than 8: a device that allows fewer
    // than it needs gathers (K 1 to 3), see tests/webgpu_limits.rs.
    let limits = wgpu::Limits::defaults();
    let scattering = kernels::ADVECT_SCATTER.storage_buffers("scatter");
    assert_eq!(scattering, 10, "what the README says scattering asks for");
    for k in kernels::ALL {
        for e in k.entry_points {
            let count = |is: fn(&BindingKind) -> bool| k.bindings_counted(e.name, is);
            let storage = k.storage_buffers(e.name);
            let storage_textures = count(|k| matches!(k, BindingKind::GridWrite(_)));
            let sampled = count(|k| matches!(k, BindingKind::GridRead(_)));
            let uniforms = count(|k| matches!(k, BindingKind::Uniform));
            let what = format!("{}::{}", k.label, e.name);
            let storage_limit = if k.label == kernels::ADVECT_SCATTER.label { scattering } else { limits.max_storage_buffers_per_shader_stage };
            assert!(storage <= storage_limit, "{what}: {storage} storage buffers");
            assert!(storage_textures <= limits.max_storage_textures_per_shader_stage, "{what}: {storage_textures} storage textures");
            assert!(sampled <= limits.max_sampled_textures_per_shader_stage, "{what}: {sampled} textures");
            assert!(uniforms <= limits.max_uniform_buffers_per_shader_stage, "{what}: {uniforms} uniform buffers");
            assert!(e.groups as u32 <= limits.max_bind_groups, "{what}: {} groups", e.groups);
            let [x, y, z] = e.workgroup;
            assert!(x <= limits.max_compute_workgroup_size_x && y <= limits.max_compute_workgroup_size_y && z <= limits.max_compute_workgroup_size_z, "{what}: workgroup {:?}", e.workgroup);
            assert!(x * y * z <= limits.max_compute_invocations_per_workgroup, "{what}: {} invocations", x * y * z);
        }
    }
}

#[test]
fn kernels_validate_with_every_override_value() {
    let cases: [(&KernelDef, &str, Vec<f64>); 2] = [
        (&kernels::ADVECT, "K", Reach::seed().map(|k| k.get() as f64).collect()),
        (&kernels::OVERFLOW, "HEURISTIC", Heuristic::ALL.iter().map(|h| h.number() as f64).collect()),
    ];
    for (k, name, values) in cases {
        for (v, layout) in values.iter().flat_map(|v| TextureLayout::ALL.map(|l| (v, l))) {
            let src = k.source(layout);
            let (module, info) = parse(k.label, &src);
            let constants: naga::back::PipelineConstants = [(name.to_string(), *v)].into_iter().collect();
            let (module, _info) = naga::back::pipeline_constants::process_overrides(&module, &info, None, &constants)
                .unwrap_or_else(|e| panic!("{} with {name}={v}: {e:?}", k.label));
            assert!(module.overrides.iter().all(|(_, o)| o.init.is_some()), "{}: every override resolved", k.label);
        }
    }
}

/// The value of a WGSL `const` of a scalar literal in `module`.
fn const_value(module: &naga::Module, name: &str) -> Option<i64> {
    let (_, c) = module.constants.iter().find(|(_, c)| c.name.as_deref() == Some(name))?;
    match module.global_expressions[c.init] {
        naga::Expression::Literal(naga::Literal::U32(v)) => Some(v as i64),
        naga::Expression::Literal(naga::Literal::I32(v)) => Some(v as i64),
        _ => None,
    }
}

#[test]
fn shared_constants_reach_every_kernel_with_the_rust_values() {
    // The prelude is generated from the Rust constants; this checks that every kernel sees the
    // values Rust uses (a WGSL file that redefined one would fail to parse: naga rejects
    // redefinitions) and that the values are the ones the fixed-point arithmetic assumes.
    use loam_core::units::{FRAC_BITS, FRAC_HALF, FRAC_MASK, FRAC_ONE, MASS_ONE, VEL_ONE};
    use loam_core::model as m;
    assert_eq!(m::MAX_BRICKS_PER_AXIS, 1 << m::BRICK_COORD_BITS);
    assert_eq!(m::HEIGHT_ONE << m::MASS_TO_HEIGHT, MASS_ONE, "heights are mass units over 2^MASS_TO_HEIGHT");
    let rust: [(&str, i64); 26] = [
        ("MASS_ONE", MASS_ONE as i64),
        ("VEL_ONE", VEL_ONE as i64),
        ("FRAC_BITS", FRAC_BITS as i64),
        ("FRAC_ONE", FRAC_ONE as i64),
        ("FRAC_HALF", FRAC_HALF as i64),
        ("FRAC_MASK", FRAC_MASK as i64),
        ("WORKGROUP_EDGE", loam_core::model::WORKGROUP_EDGE as i64),
        ("LIST_GROUP", shaders::LIST_GROUP as i64),
        ("MAX_GROUPS", shaders::MAX_GROUPS as i64),
        ("MODEL_SAND", loam_core::Model::Sand as i64),
        ("SLOPE_WINDOW", loam_core::model::SLOPE_WINDOW as i64),
        ("DEEP_WINDOW", m::DEEP_WINDOW as i64),
        ("LOCAL_HEIGHT_BITS", m::LOCAL_HEIGHT_BITS as i64),
        ("PULL_LIMIT_BITS", m::PULL_LIMIT_BITS as i64),
        ("SUPPORT_DEPTH", loam_core::model::SUPPORT_DEPTH as i64),
        ("DUST_MASS", m::DUST_MASS as i64),
        ("HEIGHT_ONE", m::HEIGHT_ONE as i64),
        ("MASS_TO_HEIGHT", m::MASS_TO_HEIGHT as i64),
        ("GRADIENT_WEIGHTS", m::GRADIENT_WEIGHTS as i64),
        ("DEEP_GRADIENT_REACH", m::DEEP_GRADIENT_REACH as i64),
        ("DEEP_GRADIENT_WEIGHTS", m::DEEP_GRADIENT_WEIGHTS as i64),
        ("FLUX_PART_BITS", m::FLUX_PART_BITS as i64),
        ("FLUX_PART_MAX", m::FLUX_PART_MAX as i64),
        ("ACC_WORDS", m::ACC_WORDS as i64),
        ("BRICK_COORD_BITS", m::BRICK_COORD_BITS as i64),
        ("BRICK_COORD_MASK", (m::MAX_BRICKS_PER_AXIS - 1) as i64),
    ];
    assert_eq!(shaders::shared_constants().len(), rust.len(), "every shared constant is checked here");
    for (k, layout) in each_kernel_and_layout() {
        let (module, _) = parse(k.label, &k.source(layout));
        for (name, value) in rust {
            assert_eq!(const_value(&module, name), Some(value), "{}: {name}", k.label);
        }
    }
    assert_eq!(FRAC_ONE, 1 << FRAC_BITS);
    assert_eq!(FRAC_HALF * 2, FRAC_ONE as u32);
    assert_eq!(FRAC_MASK + 1, FRAC_ONE as u32);
}

#[test]
fn no_kernel_writes_a_shared_constant_as_a_literal() {
    // Every constant shared by Rust and WGSL comes through the generated prelude: the kernels use
    // its name, so changing the Rust constant changes them too. Checked on every file in
    // shaders/, comments aside: the fixed-point split (65536, 32768), the slope rule's height
    // units (256, the shift of 8 from mass units, the half of 7, Sobel's 2048), the brick
    // packing (10-bit coordinates, 1023), the flux parts (16 bits, 0xFFFF), the workgroup sizes
    // and the accumulator words.
    let banned = [
        "65536", "32768", "256u", ">> 8u", "<< 7u", "2048", "1023", "<< 10u", ">> 10u", "<< 20u", ">> 20u", "@workgroup_size(4", "@workgroup_size(64", "const ACC_WORDS",
        "const HEIGHT", "BRICK,",
    ];
    // 0xFFFF is also the low half of a u32: the wide arithmetic of common.wgsl and marching cubes'
    // packed cells (16-bit cell coordinates) use it as that, not as a flux part.
    let halves_allowed = ["common.wgsl", "marching_cubes.wgsl"];
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../shaders");
    let mut checked = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let src = std::fs::read_to_string(&path).unwrap();
        for line in src.lines().map(|l| l.split("//").next().unwrap()) {
            for literal in banned {
                assert!(!line.contains(literal), "{name}: literal {literal} in: {line}");
            }
            if !halves_allowed.contains(&name.as_str()) {
                assert!(!line.contains("0xFFFFu") && !line.contains("16u"), "{name}: a 16-bit part as a literal in: {line}");
            }
        }
        checked += 1;
    }
    assert!(checked >= 23, "read the shaders/ folder ({checked} files)");
    let axis_share = shaders::COMMON.split("fn axis_share").nth(1).unwrap().split("\n}").next().unwrap();
    assert!(axis_share.contains("FRAC_BITS") && axis_share.contains("FRAC_MASK") && !axis_share.contains("16u"), "{axis_share}");
}

#[test]
fn uniform_struct_layout_matches_rust() {
    use loam_core::StepUniforms;
    use std::mem::offset_of;
    let (size, wgsl) = wgsl_struct(&kernels::ADVECT, "StepUniforms");
    assert_eq!(size, std::mem::size_of::<StepUniforms>());
    let rust = [
        ("size", offset_of!(StepUniforms, size)),
        ("dt", offset_of!(StepUniforms, dt)),
        ("wind_step", offset_of!(StepUniforms, wind_step)),
        ("gravity_step", offset_of!(StepUniforms, gravity_step)),
        ("max_speed", offset_of!(StepUniforms, max_speed)),
        ("k", offset_of!(StepUniforms, k)),
        ("model", offset_of!(StepUniforms, model)),
        ("flow", offset_of!(StepUniforms, flow)),
        ("repose_rise", offset_of!(StepUniforms, repose_rise)),
        ("repose_rise_diagonal", offset_of!(StepUniforms, repose_rise_diagonal)),
        ("friction_step", offset_of!(StepUniforms, friction_step)),
        ("flow_friction_step", offset_of!(StepUniforms, flow_friction_step)),
    ];
    assert_eq!(wgsl, rust.map(|(n, o)| (n.to_string(), o as u32)).to_vec());
}

/// The size and (member, offset) list of WGSL struct `name` in kernel `k`'s module.
fn wgsl_struct(k: &KernelDef, name: &str) -> (usize, Vec<(String, u32)>) {
    let (module, _) = parse(k.label, &k.source(TextureLayout::Volume));
    let (ty, _) = module.types.iter().find(|(_, t)| t.name.as_deref() == Some(name)).unwrap_or_else(|| panic!("{name} in {}", k.label));
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    let naga::TypeInner::Struct { members, .. } = &module.types[ty].inner else { panic!("{name} is a struct") };
    (layouter[ty].size as usize, members.iter().map(|m| (m.name.clone().unwrap(), m.offset)).collect())
}

#[test]
fn brick_uniform_layout_matches_rust() {
    use loam_core::tiling::BrickUniforms;
    use std::mem::offset_of;
    let (size, wgsl) = wgsl_struct(&kernels::BRICKS, "BrickUniforms");
    assert_eq!(size, std::mem::size_of::<BrickUniforms>());
    let rust = [
        ("grid", offset_of!(BrickUniforms, grid)),
        ("edge", offset_of!(BrickUniforms, edge)),
        ("groups_edge", offset_of!(BrickUniforms, groups_edge)),
        ("reach", offset_of!(BrickUniforms, reach)),
        ("total", offset_of!(BrickUniforms, total)),
        ("source_reach", offset_of!(BrickUniforms, source_reach)),
        ("lift", offset_of!(BrickUniforms, lift)),
        ("rock", offset_of!(BrickUniforms, rock)),
        ("sink", offset_of!(BrickUniforms, sink)),
        ("_pad2", offset_of!(BrickUniforms, _pad)),
    ];
    assert_eq!(wgsl, rust.map(|(n, o)| (n.to_string(), o as u32)).to_vec());
}

#[test]
fn brush_uniform_layout_matches_rust() {
    use loam_core::stroke::BrushUniforms;
    use std::mem::offset_of;
    let (size, wgsl) = wgsl_struct(&kernels::BRUSH, "BrushUniforms");
    assert_eq!(size, std::mem::size_of::<BrushUniforms>());
    let rust = [
        ("origin", offset_of!(BrushUniforms, origin)),
        ("pour", offset_of!(BrushUniforms, pour)),
        ("extent", offset_of!(BrushUniforms, extent)),
        ("_pad", offset_of!(BrushUniforms, _pad)),
        ("velocity", offset_of!(BrushUniforms, velocity)),
    ];
    assert_eq!(wgsl, rust.map(|(n, o)| (n.to_string(), o as u32)).to_vec());
}
