//! Marching cubes: the kernel validates and its uniforms match Rust; the CPU reference converges
//! to the analytic area and volume of a sphere, is watertight with the right topology; the GPU
//! gives the same triangles as the CPU (positions within 1e-5 after sorting) on whatever
//! adapter the environment selects (run once plain and once with WGPU_BACKEND=gl); walls close
//! the surface; overflow is reported and growing gives the full mesh.

mod common;

use std::f64::consts::PI;
use std::sync::OnceLock;

use common::{gpu, Gpu, Rng};
use loam_core::gpu::device::validated;
use loam_core::TextureLayout;
use loam_core::surface::{cpu, gpu as sgpu, Mesh, Surface, SurfaceCounts, SurfacePipelines, SurfaceUniforms};
use loam_core::{SimParams, State, World};

const ISO: f32 = 0.5;

// ---- fields -------------------------------------------------------------------------------

fn field(size: [u32; 3], f: impl Fn([f64; 3]) -> f64) -> Vec<f32> {
    let mut out = Vec::with_capacity((size[0] * size[1] * size[2]) as usize);
    for z in 0..size[2] {
        for y in 0..size[1] {
            for x in 0..size[0] {
                out.push(f([x as f64, y as f64, z as f64]).clamp(0.0, 1.0) as f32);
            }
        }
    }
    out
}

/// A ball: density ramps from 1 to 0 over two voxels across the sphere of radius `r`.
fn sphere(size: [u32; 3], c: [f64; 3], r: f64) -> Vec<f32> {
    field(size, |p| {
        let d = ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2)).sqrt();
        0.5 + 0.5 * (r - d)
    })
}

/// A torus around the y axis through `c`, radii `big` and `small`.
fn torus(size: [u32; 3], c: [f64; 3], big: f64, small: f64) -> Vec<f32> {
    field(size, |p| {
        let (x, y, z) = (p[0] - c[0], p[1] - c[1], p[2] - c[2]);
        let ring = ((x * x + z * z).sqrt() - big).hypot(y);
        0.5 + 0.5 * (small - ring)
    })
}

/// A smooth random field: a few low-frequency waves.
fn noise(size: [u32; 3], seed: u64, wavelength: f64) -> Vec<f32> {
    let mut rng = Rng::new(seed);
    let waves: Vec<([f64; 3], f64)> = (0..6)
        .map(|_| {
            let k = [rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)].map(|v| v as f64 * 2.0 * PI / wavelength);
            (k, rng.range(0.0, std::f32::consts::TAU) as f64)
        })
        .collect();
    field(size, |p| 0.5 + 0.25 * waves.iter().map(|(k, ph)| (k[0] * p[0] + k[1] * p[1] + k[2] * p[2] + ph).sin()).sum::<f64>() / 2.0)
}

/// Soil of density 1 below height `h`, touching four walls and the floor.
fn floor(size: [u32; 3], h: u32) -> Vec<f32> {
    field(size, |p| if p[1] < h as f64 { 1.0 } else { 0.0 })
}

/// The field as the GPU sees it: rounded to mass units.
fn quantised(size: [u32; 3], density: &[f32]) -> (State, Vec<f32>) {
    let state = State::from_densities(size, density).unwrap();
    let d = state.densities();
    (state, d)
}

// ---- GPU helpers ----------------------------------------------------------------------------

fn pipelines(g: &Gpu) -> &'static SurfacePipelines {
    static MC: OnceLock<SurfacePipelines> = OnceLock::new();
    MC.get_or_init(|| SurfacePipelines::new(&g.ctx.device, TextureLayout::for_backend(g.ctx.adapter.get_info().backend)))
}

fn world(g: &Gpu, state: &State) -> World {
    World::new(&g.ctx.device, &g.ctx.queue, g.pipelines.clone(), state, SimParams::seed()).unwrap()
}

/// GPU mesh of `state` through `extract_checked`, starting from `capacity` triangles.
fn gpu_mesh(g: &Gpu, state: &State, iso: f32, capacity: u32) -> (Mesh, SurfaceCounts) {
    let (device, queue) = (&g.ctx.device, &g.ctx.queue);
    let w = world(g, state);
    let mc = pipelines(g);
    assert_eq!(mc.layout(), w.texture_layout());
    let mut surface = Surface::new(device, state.size(), capacity).unwrap();
    let counts = validated(device, || surface.extract_checked(mc, device, queue, w.mass_view(), iso)).unwrap().unwrap();
    let mesh = validated(device, || surface.read_mesh(device, queue)).unwrap().unwrap();
    assert_eq!(mesh.triangle_count() as u32, counts.triangles);
    let draw = surface.read_draw_args(device, queue).unwrap();
    assert_eq!((draw.vertex_count, draw.instance_count, draw.first_vertex, draw.first_instance), (3 * counts.triangles, 1, 0, 0));
    (mesh, counts)
}

/// Same triangles after canonical sorting: positions within 1e-5, normals within 1e-4.
fn assert_same(cpu: &Mesh, gpu: &Mesh, what: &str) {
    assert_eq!(cpu.triangle_count(), gpu.triangle_count(), "{what}: triangle counts");
    let (a, b) = (cpu.canonical(), gpu.canonical());
    let (mut dp, mut dn) = (0f32, 0f32);
    for (u, v) in a.vertices.iter().zip(&b.vertices) {
        for k in 0..4 {
            dp = dp.max((u.position[k] - v.position[k]).abs());
            dn = dn.max((u.normal[k] - v.normal[k]).abs());
        }
    }
    eprintln!("{what}: {} triangles, GPU-CPU max |dp| {dp:.2e}, max |dn| {dn:.2e}", cpu.triangle_count());
    assert!(dp <= 1e-5, "{what}: positions differ by {dp}");
    assert!(dn <= 1e-4, "{what}: normals differ by {dn}");
}

fn assert_closed(mesh: &Mesh, what: &str) -> i64 {
    assert_eq!(mesh.invalid_vertices(), 0, "{what}: NaN, non-unit normal or bad w");
    let w = mesh.weld(0.0);
    assert!(w.is_watertight(), "{what}: {:?}", w.edge_report());
    assert!(mesh.volume() > 0.0, "{what}: volume {}", mesh.volume());
    w.euler_characteristic()
}

// ---- shader ----------------------------------------------------------------------------------

#[test]
fn kernel_validates_and_uniforms_match_rust() {
    for layout in [TextureLayout::Volume, TextureLayout::Layers] {
        let src = sgpu::source(layout);
        let module = naga::front::wgsl::parse_str(&src).unwrap_or_else(|e| panic!("{}", e.emit_to_string(&src)));
        naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::default())
            .validate(&module)
            .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&src)));
        for name in sgpu::ENTRY_POINTS {
            let ep = module.entry_points.iter().find(|e| e.name == name).unwrap_or_else(|| panic!("entry point {name}"));
            let want = match name {
                "classify" | "classify_blocks" => [4, 4, 4],
                "generate" | "compact" => [sgpu::GENERATE_GROUP, 1, 1],
                _ => [1, 1, 1],
            };
            assert_eq!(ep.workgroup_size, want, "{name}");
        }
        let mut layouter = naga::proc::Layouter::default();
        layouter.update(module.to_ctx()).unwrap();
        let find = |n: &str| module.types.iter().find(|(_, t)| t.name.as_deref() == Some(n)).map(|(h, _)| h).unwrap();
        assert_eq!(layouter[find("SurfaceUniforms")].size as usize, std::mem::size_of::<SurfaceUniforms>());
        assert_eq!(layouter[find("SurfaceVertex")].size as usize, std::mem::size_of::<loam_core::surface::SurfaceVertex>());
        assert_eq!(layouter[find("Tables")].size as usize, 4 * loam_core::surface::tables::tables().gpu_words().len());
        let naga::TypeInner::Struct { members, .. } = &module.types[find("SurfaceUniforms")].inner else { panic!() };
        let offsets: Vec<(&str, u32)> = members.iter().map(|m| (m.name.as_deref().unwrap(), m.offset)).collect();
        assert_eq!(&offsets[..5], &[("size", 0), ("iso", 12), ("cells", 16), ("active_capacity", 28), ("triangle_capacity", 32)]);
    }
    assert_eq!(std::mem::size_of::<loam_core::surface::SurfaceVertex>(), 32);
}

// ---- CPU reference ---------------------------------------------------------------------------

#[test]
fn cpu_sphere_area_and_volume_converge() {
    let mut rows = Vec::new();
    for n in [16u32, 32, 64, 128] {
        let r = 0.3 * n as f64;
        let c = [(n - 1) as f64 / 2.0 + 0.13, (n - 1) as f64 / 2.0 - 0.21, (n - 1) as f64 / 2.0 + 0.07];
        let mesh = cpu::marching_cubes(&sphere([n; 3], c, r), [n; 3], ISO);
        assert_eq!(assert_closed(&mesh, &format!("sphere {n}")), 2, "sphere {n}: Euler characteristic");
        let area_err = (mesh.area() / (4.0 * PI * r * r) - 1.0).abs();
        let vol_err = (mesh.volume() / (4.0 / 3.0 * PI * r * r * r) - 1.0).abs();
        eprintln!("sphere {n}^3 r={r:.1}: {} triangles, area error {:.4}%, volume error {:.4}%", mesh.triangle_count(), area_err * 100.0, vol_err * 100.0);
        rows.push((n, area_err, vol_err));
    }
    // Stated tolerances per resolution (area, volume), and the error falls with resolution.
    let tol = [(16, 0.02, 0.03), (32, 0.005, 0.008), (64, 0.0012, 0.002), (128, 0.0003, 0.0005)];
    for ((n, a, v), (tn, ta, tv)) in rows.iter().zip(tol) {
        assert_eq!(*n, tn);
        assert!(*a < ta, "sphere {n}: area error {a} above {ta}");
        assert!(*v < tv, "sphere {n}: volume error {v} above {tv}");
    }
    // Second order: each doubling divides the errors by about four.
    for k in 1..rows.len() {
        assert!(rows[k].1 < rows[k - 1].1 / 3.0 && rows[k].2 < rows[k - 1].2 / 3.0, "errors fall with resolution: {rows:?}");
    }
}

#[test]
fn cpu_topology_sphere_torus_noise() {
    let n = 40;
    let mesh = cpu::marching_cubes(&torus([n; 3], [19.6, 19.3, 19.4], 11.0, 4.5), [n; 3], ISO);
    assert_eq!(assert_closed(&mesh, "torus"), 0, "torus: Euler characteristic");
    // Normals point out of the soil: away from the core circle.
    let outward = mesh
        .vertices
        .iter()
        .filter(|v| {
            let p = v.xyz();
            let (x, z) = (p[0] as f64 - 19.6, p[2] as f64 - 19.4);
            let rho = x.hypot(z);
            let core = [19.6 + 11.0 * x / rho, 19.3, 19.4 + 11.0 * z / rho];
            (0..3).map(|k| (p[k] as f64 - core[k]) * v.normal[k] as f64).sum::<f64>() > 0.0
        })
        .count();
    assert_eq!(outward, mesh.vertices.len());
    let two_balls: Vec<f32> = sphere([n; 3], [10.2, 19.5, 19.5], 6.0)
        .iter()
        .zip(sphere([n; 3], [29.3, 19.5, 19.5], 6.0))
        .map(|(a, b)| a.max(b))
        .collect();
    assert_eq!(assert_closed(&cpu::marching_cubes(&two_balls, [n; 3], ISO), "two balls"), 4);
    for seed in 1..4 {
        let mesh = cpu::marching_cubes(&noise([30, 26, 34], seed, 12.0), [30, 26, 34], ISO);
        assert!(mesh.triangle_count() > 1000);
        assert_closed(&mesh, &format!("noise {seed}"));
    }
    // Ties: a field quantised to sixteenths, so many samples are exactly at iso.
    let d: Vec<f32> = noise([20, 20, 20], 9, 8.0).iter().map(|v| (v * 16.0).round() / 16.0).collect();
    assert!(d.iter().filter(|&&v| v == ISO).count() > 300);
    let mesh = cpu::marching_cubes(&d, [20; 3], ISO);
    assert_eq!(mesh.invalid_vertices(), 0);
    assert_ties_leave_no_holes(&mesh, "ties (cpu)");
}

/// With samples exactly at iso, the vertices of every edge meeting such a sample land on it:
/// triangles collapse and the surface may pinch there (a welded edge in four triangles), but the
/// tie rule is the same in every cell, so there is never a hole or a flipped triangle.
fn assert_ties_leave_no_holes(mesh: &Mesh, what: &str) {
    let w = mesh.weld(0.0);
    let r = w.edge_report();
    eprintln!("{what}: {} triangles, {} collapsed at samples, {r:?}", mesh.triangle_count(), w.collapsed);
    assert!(w.collapsed > 0, "{what}: the field should put vertices on samples");
    assert_eq!((r.boundary, r.misoriented), (0, 0), "{what}: {r:?}");
    assert!(r.non_manifold * 100 < r.edges, "{what}: {r:?}");
}

// ---- GPU against CPU ---------------------------------------------------------------------------

#[test]
fn gpu_matches_cpu() {
    let Some((g, _lock)) = gpu() else { return };
    let cases: Vec<(String, [u32; 3], Vec<f32>)> = vec![
        ("sphere 16".into(), [16; 3], sphere([16; 3], [7.6, 7.3, 7.4], 4.8)),
        ("sphere 32".into(), [32; 3], sphere([32; 3], [15.6, 15.3, 15.4], 9.6)),
        ("sphere 64".into(), [64; 3], sphere([64; 3], [31.6, 31.3, 31.4], 19.2)),
        ("torus 32".into(), [32; 3], torus([32; 3], [15.6, 15.3, 15.4], 8.5, 3.6)),
        ("noise 30x26x34".into(), [30, 26, 34], noise([30, 26, 34], 3, 12.0)),
        ("floor 12x10x9".into(), [12, 10, 9], floor([12, 10, 9], 4)),
        ("ties".into(), [20; 3], noise([20; 3], 9, 8.0).iter().map(|v| (v * 16.0).round() / 16.0).collect()),
    ];
    for (what, size, density) in cases {
        let (state, d) = quantised(size, &density);
        let cpu_mesh = cpu::marching_cubes(&d, size, ISO);
        let (gpu_mesh, counts) = gpu_mesh(g, &state, ISO, 1 << 12);
        assert_eq!(counts.active_cells as usize, cpu::classify(&d, size, ISO).len(), "{what}: active cells");
        assert_same(&cpu_mesh, &gpu_mesh, &what);
        if what == "ties" {
            assert_ties_leave_no_holes(&gpu_mesh, "ties (gpu)");
        } else {
            let chi = assert_closed(&gpu_mesh, &format!("{what} (gpu)"));
            if what.starts_with("sphere") {
                assert_eq!(chi, 2, "{what}: Euler characteristic");
            }
            if what.starts_with("torus") {
                assert_eq!(chi, 0, "{what}: Euler characteristic");
            }
        }
        assert_eq!(gpu_mesh.invalid_vertices(), 0, "{what}");
    }
    // Another iso value.
    let size = [25; 3];
    let (state, d) = quantised(size, &noise(size, 5, 10.0));
    let (gpu_mesh, _) = gpu_mesh(g, &state, 0.37, 1 << 12);
    assert_same(&cpu::marching_cubes(&d, size, 0.37), &gpu_mesh, "noise at iso 0.37");
}

#[test]
fn floor_touching_walls_is_closed() {
    let (x, y, z, h) = (12u32, 10u32, 9u32, 4u32);
    let density = floor([x, y, z], h);
    // The box [-0.5, X-0.5] x [-0.5, h-0.5] x [-0.5, Z-0.5] with its edges chamfered (a right
    // triangle of legs 0.5 in cross-section, over each edge's length - 1) and its corners cut
    // (5/48 each, leaving an equilateral triangle of side 0.5 sqrt 2).
    let (a, b, c) = (x as f64, h as f64, z as f64);
    let expect_volume = a * b * c - 8.0 * 5.0 / 48.0 - 0.5 * (a + b + c - 3.0);
    let expect_area = 2.0 * ((a - 1.0) * (b - 1.0) + (b - 1.0) * (c - 1.0) + (a - 1.0) * (c - 1.0))
        + 4.0 * 0.5f64.sqrt() * (a + b + c - 3.0)
        + 3f64.sqrt();
    let check = |mesh: &Mesh, what: &str| {
        assert_eq!(assert_closed(mesh, what), 2);
        assert!((mesh.volume() - expect_volume).abs() < 1e-3, "{what}: volume {}", mesh.volume());
        assert!((mesh.area() - expect_area).abs() < 1e-3, "{what}: area {}", mesh.area());
        let (lo, hi) = mesh.bounds().unwrap();
        assert_eq!(lo, [-0.5, -0.5, -0.5]);
        assert_eq!(hi, [x as f32 - 0.5, h as f32 - 0.5, z as f32 - 0.5]);
    };
    check(&cpu::marching_cubes(&density, [x, y, z], ISO), "cpu floor");
    let Some((g, _lock)) = gpu() else { return };
    let (state, _) = quantised([x, y, z], &density);
    check(&gpu_mesh(g, &state, ISO, 16).0, "gpu floor");
}

#[test]
fn overflow_is_reported_and_growth_gives_the_full_mesh() {
    let Some((g, _lock)) = gpu() else { return };
    let (device, queue) = (&g.ctx.device, &g.ctx.queue);
    let size = [25; 3];
    let (state, d) = quantised(size, &sphere(size, [12.1, 11.8, 11.9], 7.0));
    let cpu_mesh = cpu::marching_cubes(&d, size, ISO);
    let w = world(g, &state);
    let mc = pipelines(g);
    let mut surface = Surface::new(device, size, 1).unwrap();
    assert_eq!(surface.triangle_capacity(), 1);
    validated(device, || {
        let mut encoder = device.create_command_encoder(&Default::default());
        surface.encode_extract(mc, device, &mut encoder, w.mass_view(), ISO);
        queue.submit([encoder.finish()]);
    })
    .unwrap();
    let counts = surface.read_counts(device, queue).unwrap();
    assert!(counts.overflowed());
    assert_eq!(counts.triangles as usize, cpu_mesh.triangle_count(), "the needed count is exact");
    assert_eq!(surface.read_needed(device, queue).unwrap(), counts.triangles);
    assert_eq!(counts.drawn_triangles, 1, "the draw covers only what was written");
    assert_eq!(surface.read_draw_args(device, queue).unwrap().vertex_count, 3);
    let err = surface.read_mesh(device, queue).unwrap_err().to_string();
    assert!(err.contains("needed") && err.contains(&counts.triangles.to_string()), "{err}");
    // Growing replaces the buffers: the old counts are stale until the next extraction.
    assert!(surface.ensure_capacity(device, queue).unwrap());
    assert!(surface.triangle_capacity() >= counts.triangles);
    assert!(surface.read_counts(device, queue).is_err());
    validated(device, || {
        let mut encoder = device.create_command_encoder(&Default::default());
        surface.encode_extract(mc, device, &mut encoder, w.mass_view(), ISO);
        queue.submit([encoder.finish()]);
    })
    .unwrap();
    assert!(!surface.ensure_capacity(device, queue).unwrap());
    assert_same(&cpu_mesh, &surface.read_mesh(device, queue).unwrap(), "after growing");

    // The renderer's non-blocking path: poll_counts never waits; its counts lead to grow_for.
    let mut small = Surface::new(device, size, 8).unwrap();
    let extract = |s: &Surface| {
        validated(device, || {
            let mut encoder = device.create_command_encoder(&Default::default());
            s.encode_extract(mc, device, &mut encoder, w.mass_view(), ISO);
            queue.submit([encoder.finish()]);
        })
        .unwrap()
    };
    extract(&small);
    let poll = |s: &Surface| {
        for _ in 0..10 {
            if let Some(c) = s.poll_counts(device, queue) {
                return c;
            }
            device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
        }
        panic!("poll_counts never delivered");
    };
    let c = poll(&small);
    assert!(c.overflowed() && c.triangles as usize == cpu_mesh.triangle_count(), "{c:?}");
    assert!(small.grow_for(device, &c).unwrap());
    assert!(!small.grow_for(device, &c).unwrap(), "already large enough");
    extract(&small);
    // Counts may come from before the growth (dropped) or after it.
    let c = (0..3).map(|_| poll(&small)).find(|c| c.triangle_capacity == small.triangle_capacity()).unwrap();
    assert!(!c.overflowed(), "{c:?}");
    assert_same(&cpu_mesh, &small.read_mesh(device, queue).unwrap(), "after poll_counts and grow_for");

    // Both lists overflowing (a rough field activates most cells), fixed by extract_checked.
    let rough: Vec<f32> = {
        let mut rng = Rng::new(77);
        (0..25 * 25 * 25).map(|_| rng.unit()).collect()
    };
    let (state, d) = quantised(size, &rough);
    let active = cpu::classify(&d, size, ISO).len();
    let (gpu_rough, counts) = gpu_mesh(g, &state, ISO, 1);
    assert!(active > 4096 && counts.active_capacity >= active as u32, "{active} active cells, {counts:?}");
    assert_same(&cpu::marching_cubes(&d, size, ISO), &gpu_rough, "rough field from capacity 1");
}

/// The renderer's loop: the world steps (its current mass texture alternates), the surface is
/// extracted from `mass_view()` each time and matches the CPU on the read-back state.
#[test]
fn follows_the_world_between_steps() {
    let Some((g, _lock)) = gpu() else { return };
    let (device, queue) = (&g.ctx.device, &g.ctx.queue);
    let size = [20, 18, 22];
    let (state, _) = quantised(size, &sphere(size, [9.7, 11.2, 10.4], 5.5));
    let mut w = world(g, &state);
    let mc = pipelines(g);
    let mut surface = Surface::new(device, size, 256).unwrap();
    let mut views = Vec::new();
    let mut volumes = Vec::new();
    for round in 0..4 {
        let counts = validated(device, || surface.extract_checked(mc, device, queue, w.mass_view(), ISO)).unwrap().unwrap();
        let d = w.read_state(device, queue).unwrap().densities();
        let mesh = surface.read_mesh(device, queue).unwrap();
        assert_same(&cpu::marching_cubes(&d, size, ISO), &mesh, &format!("after {} steps", 7 * round));
        assert!(counts.triangles > 0);
        views.push(w.mass_view().clone());
        volumes.push(mesh.volume());
        w.step(device, queue, 7);
    }
    assert!(volumes.windows(2).all(|v| v[0] != v[1]), "the surface moves: {volumes:?}");
    assert!(views[0] != views[1] || views[1] != views[2], "the world's mass view alternates");
}

/// The 4³ voxel blocks in which `a` and `b` differ.
fn changed_blocks(a: &State, b: &State) -> Vec<[u32; 3]> {
    let mut blocks: Vec<[u32; 3]> = (0..a.len()).filter(|&i| a.mass[i] != b.mass[i]).map(|i| a.position(i).map(|c| c / 4)).collect();
    blocks.sort_unstable();
    blocks.dedup();
    blocks
}

#[test]
fn an_extraction_of_the_changed_blocks_equals_the_full_one() {
    let Some((g, _lock)) = gpu() else { return };
    let (device, queue) = (&g.ctx.device, &g.ctx.queue);
    let mc = pipelines(g);
    let size = [30, 26, 34];
    let (before, _) = quantised(size, &noise(size, 3, 12.0));
    let mut w = world(g, &before);
    let mut surface = Surface::new(device, size, 1 << 15).unwrap();
    validated(device, || surface.extract_checked(mc, device, queue, w.mass_view(), ISO)).unwrap().unwrap();
    // Edits: a sphere dug out of the middle, one voxel at a corner, a slab at the top face.
    let mut after = before.clone();
    for i in 0..after.len() {
        let p = after.position(i).map(|c| c as f64);
        if (p[0] - 14.0).powi(2) + (p[1] - 12.0).powi(2) + (p[2] - 17.0).powi(2) < 36.0 {
            after.mass[i] = 0;
        }
        if p[1] >= 24.0 && p[0] < 9.0 {
            after.mass[i] = loam_core::units::MASS_ONE;
        }
    }
    let corner = after.index([0, 0, 0]);
    after.mass[corner] ^= loam_core::units::MASS_ONE;
    let changed = changed_blocks(&before, &after);
    assert!(!changed.is_empty() && changed.len() < 8 * 7 * 9, "{} of the blocks changed", changed.len());
    w.set_state(queue, &after).unwrap();
    let mut encoder = device.create_command_encoder(&Default::default());
    surface.encode_extract_changed(mc, device, &mut encoder, w.mass_view(), ISO, &changed, None);
    queue.submit([encoder.finish()]);
    let counts = surface.read_counts(device, queue).unwrap();
    let incremental = validated(device, || surface.read_mesh(device, queue)).unwrap().unwrap();
    let (full, full_counts) = gpu_mesh(g, &after, ISO, 1 << 15);
    assert_eq!((counts.active_cells, counts.triangles), (full_counts.active_cells, full_counts.triangles), "counts");
    let densities: Vec<f32> = after.densities();
    assert_same(&cpu::marching_cubes(&densities, size, ISO), &incremental, "changed blocks only");
    assert_same(&full, &incremental, "changed blocks against the full extraction");
    // Nothing changed since: nothing to do, and the surface stands.
    let mut encoder = device.create_command_encoder(&Default::default());
    surface.encode_extract_changed(mc, device, &mut encoder, w.mass_view(), ISO, &[], None);
    queue.submit([encoder.finish()]);
    assert_eq!(surface.read_counts(device, queue).unwrap().triangles, counts.triangles);
    assert_same(&full, &surface.read_mesh(device, queue).unwrap(), "nothing changed");
}
