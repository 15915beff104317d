//! The renderer's WGSL parses and validates with naga, and its uniform block matches the Rust one.

#[test]
fn render_wgsl_validates_and_the_frame_block_matches() {
    let module = naga::front::wgsl::parse_str(loam_render::SHADER).unwrap_or_else(|e| panic!("{}", e.emit_to_string(loam_render::SHADER)));
    let info = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all())
        .validate(&module)
        .unwrap_or_else(|e| panic!("render.wgsl: {e:?}"));
    drop(info);
    let entry_points: Vec<&str> = module.entry_points.iter().map(|e| e.name.as_str()).collect();
    for name in ["sky_vs", "sky_fs", "ground_vs", "ground_fs", "box_vs", "box_fs", "surface_vs", "surface_fs", "rock_fs"] {
        assert!(entry_points.contains(&name), "{name} missing from {entry_points:?}");
    }
    let frame = module.types.iter().find(|(_, t)| t.name.as_deref() == Some("Frame")).expect("struct Frame").1;
    let size = frame.inner.size(module.to_ctx());
    assert_eq!(size as usize, std::mem::size_of::<loam_render::FrameUniforms>(), "Frame block size differs from FrameUniforms");
    let surface_in = module.types.iter().find(|(_, t)| t.name.as_deref() == Some("SurfaceIn")).expect("struct SurfaceIn").1;
    assert_eq!(surface_in.inner.size(module.to_ctx()) as usize, std::mem::size_of::<loam_render::Vertex>());
}
