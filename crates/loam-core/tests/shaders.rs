//! Every WGSL kernel is validated by naga without a GPU, and the uniform struct's layout is
//! checked against `#[repr(C)] StepUniforms`.

use loam_core::shaders::{TextureLayout, KERNELS};

const LAYOUTS: [TextureLayout; 2] = [TextureLayout::Volume, TextureLayout::Layers];

fn parse(label: &str, src: &str) -> (naga::Module, naga::valid::ModuleInfo) {
    let module = naga::front::wgsl::parse_str(src).unwrap_or_else(|e| panic!("{label}: {}", e.emit_to_string(src)));
    let info = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::default())
        .validate(&module)
        .unwrap_or_else(|e| panic!("{label}: {}", e.emit_to_string(src)));
    (module, info)
}

#[test]
fn every_kernel_validates() {
    for (k, layout) in KERNELS.iter().flat_map(|k| LAYOUTS.map(|l| (k, l))) {
        let (module, _) = parse(k.label, &k.source(layout));
        assert!(
            module.entry_points.iter().any(|e| e.name == k.entry_point && e.workgroup_size == [4, 4, 4]),
            "{}: entry point {} with workgroup 4x4x4",
            k.label,
            k.entry_point
        );
    }
}

#[test]
fn kernels_validate_with_every_override_value() {
    let cases: &[(&str, &str, &[f64])] = &[("loam.advect", "K", &[1.0, 2.0, 3.0]), ("loam.overflow", "HEURISTIC", &[1.0, 2.0, 3.0, 4.0])];
    for (label, name, values) in cases {
        let k = KERNELS.iter().find(|k| k.label == *label).unwrap();
        for (v, layout) in values.iter().flat_map(|v| LAYOUTS.map(|l| (v, l))) {
            let src = k.source(layout);
            let (module, info) = parse(label, &src);
            let constants: naga::back::PipelineConstants = [(name.to_string(), *v)].into_iter().collect();
            let (module, _info) = naga::back::pipeline_constants::process_overrides(&module, &info, None, &constants)
                .unwrap_or_else(|e| panic!("{label} with {name}={v}: {e:?}"));
            assert!(module.overrides.iter().all(|(_, o)| o.init.is_some()), "{label}: every override resolved");
        }
    }
}

#[test]
fn uniform_struct_layout_matches_rust() {
    let k = &KERNELS[0];
    let (module, _) = parse(k.label, &k.source(TextureLayout::Volume));
    let ty = module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some("StepUniforms"))
        .map(|(h, _)| h)
        .expect("StepUniforms in common.wgsl");
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    assert_eq!(layouter[ty].size as usize, std::mem::size_of::<loam_core::StepUniforms>());
    let naga::TypeInner::Struct { members, .. } = &module.types[ty].inner else { panic!("struct") };
    let offsets: Vec<(String, u32)> = members.iter().map(|m| (m.name.clone().unwrap(), m.offset)).collect();
    let rust = [("size", 0u32), ("dt", 12), ("wind_step", 16), ("gravity_step", 28), ("max_speed", 32)];
    for (name, off) in rust {
        assert!(offsets.contains(&(name.to_string(), off)), "{name} at {off}: {offsets:?}");
    }
    assert_eq!(std::mem::offset_of!(loam_core::StepUniforms, max_speed), 32);
    assert_eq!(std::mem::offset_of!(loam_core::StepUniforms, wind_step), 16);
    assert_eq!(std::mem::offset_of!(loam_core::StepUniforms, gravity_step), 28);
}
