//! `loam mesh` end to end: the built binary on generated .npy fields. The OBJ and PLY it writes
//! are parsed here and must be closed; their area and volume must agree within 0.5% with a
//! deliberately independent marching-tetrahedra mesher written in this file (no shared table or
//! code), and with the analytic value for a slab touching the walls. Bad inputs exit with code 2,
//! one line on stderr, and no output file.

mod common;

use common::skip::gpu_or_skip;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_loam");

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("loam-mesh-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// A field of shape (X, Y, Z) from f(x, y, z), clamped to [0, 1].
struct Field {
    size: [usize; 3],
    /// C order: value at [x, y, z] is data[(x * Y + y) * Z + z].
    data: Vec<f32>,
}

impl Field {
    fn new(size: [usize; 3], f: impl Fn(f64, f64, f64) -> f64) -> Self {
        let mut data = Vec::with_capacity(size[0] * size[1] * size[2]);
        for x in 0..size[0] {
            for y in 0..size[1] {
                for z in 0..size[2] {
                    data.push(f(x as f64, y as f64, z as f64).clamp(0.0, 1.0) as f32);
                }
            }
        }
        Self { size, data }
    }

    /// The value the mesher sees: rounded to 1/65536 (the simulation's mass units).
    fn at(&self, x: i64, y: i64, z: i64) -> f64 {
        let [sx, sy, sz] = self.size.map(|d| d as i64);
        if x < 0 || y < 0 || z < 0 || x >= sx || y >= sy || z >= sz {
            return 0.0;
        }
        let v = self.data[((x * sy + y) * sz + z) as usize] as f64;
        (v * 65536.0).round() / 65536.0
    }

    fn write(&self, path: &Path) {
        loam_core::npy::write_npy(path, &self.size, &self.data).unwrap();
    }
}

// ---- an independent mesher: marching tetrahedra on the Kuhn split of each cell ----------------

/// Area and enclosed volume of the iso surface by marching tetrahedra: each cell (cells -1..size,
/// outside samples 0) split into six tetrahedra along its main diagonal; in each tetrahedron the
/// surface of the linear interpolant, oriented away from the samples above iso.
fn marching_tetrahedra(f: &Field, iso: f64) -> (f64, f64) {
    let [sx, sy, sz] = f.size.map(|d| d as i64);
    let (mut area, mut volume) = (0.0, 0.0);
    let perms = [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]];
    for cx in -1..sx {
        for cy in -1..sy {
            for cz in -1..sz {
                let corner = |o: [i64; 3]| -> ([f64; 3], f64) {
                    let p = [cx + o[0], cy + o[1], cz + o[2]];
                    (p.map(|v| v as f64), f.at(p[0], p[1], p[2]))
                };
                let mut any_in = false;
                let mut any_out = false;
                for o in 0..8 {
                    let v = corner([o & 1, (o >> 1) & 1, (o >> 2) & 1]).1;
                    if v > iso {
                        any_in = true;
                    } else {
                        any_out = true;
                    }
                }
                if !(any_in && any_out) {
                    continue;
                }
                for perm in perms {
                    let mut o = [0i64; 3];
                    let mut tet = vec![corner(o)];
                    for &axis in &perm {
                        o[axis] += 1;
                        tet.push(corner(o));
                    }
                    for tri in tet_surface(&tet, iso) {
                        let n = cross(sub(tri[1], tri[0]), sub(tri[2], tri[0]));
                        area += 0.5 * dot(n, n).sqrt();
                        volume += dot(tri[0], cross(tri[1], tri[2])) / 6.0;
                    }
                }
            }
        }
    }
    (area, volume)
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The surface inside one tetrahedron: a triangle or a quad (two triangles), each oriented with
/// its normal pointing away from the inside vertices.
fn tet_surface(tet: &[([f64; 3], f64)], iso: f64) -> Vec<[[f64; 3]; 3]> {
    let inside: Vec<usize> = (0..4).filter(|&i| tet[i].1 > iso).collect();
    let outside: Vec<usize> = (0..4).filter(|&i| tet[i].1 <= iso).collect();
    if inside.is_empty() || outside.is_empty() {
        return vec![];
    }
    let cut = |a: usize, b: usize| -> [f64; 3] {
        let (pa, va) = tet[a];
        let (pb, vb) = tet[b];
        let t = (iso - va) / (vb - va);
        [pa[0] + t * (pb[0] - pa[0]), pa[1] + t * (pb[1] - pa[1]), pa[2] + t * (pb[2] - pa[2])]
    };
    let mut points = Vec::new();
    for &i in &inside {
        for &o in &outside {
            points.push(cut(i, o));
        }
    }
    let tris = if points.len() == 3 {
        vec![[points[0], points[1], points[2]]]
    } else {
        // Two in, two out: points are (i0,o0) (i0,o1) (i1,o0) (i1,o1); round the quad they go
        // (i0,o0) (i0,o1) (i1,o1) (i1,o0).
        vec![[points[0], points[1], points[3]], [points[0], points[3], points[2]]]
    };
    let mut centre_in = [0.0; 3];
    for &i in &inside {
        for (c, p) in centre_in.iter_mut().zip(tet[i].0) {
            *c += p / inside.len() as f64;
        }
    }
    tris.into_iter()
        .map(|t| {
            let n = cross(sub(t[1], t[0]), sub(t[2], t[0]));
            if dot(n, sub(t[0], centre_in)) < 0.0 {
                [t[0], t[2], t[1]]
            } else {
                t
            }
        })
        .collect()
}

// ---- reading what loam wrote --------------------------------------------------------------------

struct Indexed {
    positions: Vec<[f64; 3]>,
    triangles: Vec<[usize; 3]>,
}

impl Indexed {
    fn area(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.positions[i]);
                0.5 * dot(cross(sub(b, a), sub(c, a)), cross(sub(b, a), sub(c, a))).sqrt()
            })
            .sum()
    }

    fn volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.positions[i]);
                dot(a, cross(b, c)) / 6.0
            })
            .sum()
    }

    /// Every directed edge once and its reverse once: closed and consistently wound.
    fn assert_closed(&self, what: &str) -> i64 {
        let mut directed: HashMap<(usize, usize), u32> = HashMap::new();
        for t in &self.triangles {
            for k in 0..3 {
                *directed.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
            }
        }
        for (&(a, b), &n) in &directed {
            assert_eq!(n, 1, "{what}: edge {a}-{b} traversed {n} times the same way");
            assert_eq!(directed.get(&(b, a)), Some(&1), "{what}: edge {a}-{b} has no twin (a hole)");
        }
        assert!(self.positions.iter().flatten().all(|v| v.is_finite()), "{what}: non-finite position");
        let v = self.positions.len() as i64;
        v - directed.len() as i64 / 2 + self.triangles.len() as i64
    }
}

fn parse_obj(path: &Path) -> Indexed {
    parse_obj_group(path, None)
}

/// The OBJ's vertices, and the triangles of object `group` (all when None).
fn parse_obj_group(path: &Path, group: Option<&str>) -> Indexed {
    let text = std::fs::read_to_string(path).unwrap();
    let mut current: Option<String> = None;
    let mut positions = Vec::new();
    let mut normals = 0;
    let mut triangles = Vec::new();
    for line in text.lines() {
        let mut parts = line.split_whitespace();
        match parts.next() {
            Some("v") => positions.push([0, 1, 2].map(|_| parts.next().unwrap().parse::<f64>().unwrap())),
            Some("vn") => {
                let n = [0, 1, 2].map(|_| parts.next().unwrap().parse::<f64>().unwrap());
                assert!((dot(n, n).sqrt() - 1.0).abs() < 1e-3, "unit normals");
                normals += 1;
            }
            Some("f") => {
                let idx: Vec<usize> = parts.map(|p| p.split("//").next().unwrap().parse::<usize>().unwrap() - 1).collect();
                assert_eq!(idx.len(), 3);
                if group.is_none() || group == current.as_deref() {
                    triangles.push([idx[0], idx[1], idx[2]]);
                }
            }
            Some("o") => current = parts.next().map(str::to_string),
            Some("g") => assert_eq!(parts.next(), current.as_deref(), "each object is its group"),
            Some(t) if t.starts_with('#') => {}
            None => {}
            other => panic!("unexpected OBJ line {other:?}"),
        }
    }
    assert_eq!(normals, positions.len());
    assert!(triangles.iter().flatten().all(|&i| i < positions.len()));
    if group.is_some() {
        // Only the group's own vertices, renumbered.
        let mut map = HashMap::new();
        let mut used = Vec::new();
        for t in triangles.iter_mut() {
            for i in t.iter_mut() {
                *i = *map.entry(*i).or_insert_with(|| {
                    used.push(positions[*i]);
                    used.len() - 1
                });
            }
        }
        positions = used;
    }
    Indexed { positions, triangles }
}

fn parse_ply(path: &Path) -> Indexed {
    let bytes = std::fs::read(path).unwrap();
    let end = b"end_header\n";
    let at = bytes.windows(end.len()).position(|w| w == end).unwrap() + end.len();
    let header = std::str::from_utf8(&bytes[..at]).unwrap();
    assert!(header.starts_with("ply\nformat binary_little_endian 1.0\n"));
    let count = |el: &str| -> usize {
        header.lines().find_map(|l| l.strip_prefix(&format!("element {el} "))).unwrap().parse().unwrap()
    };
    let (nv, nf) = (count("vertex"), count("face"));
    assert_eq!(bytes.len(), at + nv * 24 + nf * 13, "PLY body size");
    let f32_at = |o: usize| f32::from_le_bytes(bytes[o..o + 4].try_into().unwrap()) as f64;
    let positions = (0..nv).map(|i| [0, 1, 2].map(|k| f32_at(at + i * 24 + k * 4))).collect();
    let base = at + nv * 24;
    let triangles = (0..nf)
        .map(|i| {
            let o = base + i * 13;
            assert_eq!(bytes[o], 3);
            [0, 1, 2].map(|k| i32::from_le_bytes(bytes[o + 1 + 4 * k..o + 5 + 4 * k].try_into().unwrap()) as usize)
        })
        .collect();
    Indexed { positions, triangles }
}

fn loam_mesh(args: &[&str]) -> std::process::Output {
    Command::new(BIN).arg("mesh").args(args).env("XDG_RUNTIME_DIR", "/tmp").output().unwrap()
}

fn mesh_ok(density: &Path, out: &Path, extra: &[&str]) -> String {
    let mut args = vec!["--density", density.to_str().unwrap(), "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = loam_mesh(&args);
    let stderr = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(o.status.success(), "loam mesh {args:?} failed: {stderr}");
    let summary = stderr.lines().find(|l| l.starts_with("loam mesh:")).unwrap_or_else(|| panic!("no summary in {stderr}"));
    assert!(summary.contains("triangles") && summary.contains("area") && summary.contains("volume"), "{summary}");
    summary.to_string()
}

fn rel(a: f64, b: f64) -> f64 {
    (a / b - 1.0).abs()
}

// ---- tests --------------------------------------------------------------------------------------

fn sphere_field() -> Field {
    // Not a cube, and off-centre, so swapped axes would show.
    Field::new([30, 36, 28], |x, y, z| {
        let d = ((x - 14.3).powi(2) + (y - 19.1).powi(2) + (z - 13.6).powi(2)).sqrt();
        0.5 + 0.5 * (9.0 - d)
    })
}

fn noise_field() -> Field {
    // Low-frequency waves in a window that falls to zero before the walls.
    // Blobs with handles (genus > 0): wavelengths of 22 to 36 voxels, windowed to zero at the walls.
    // (The two meshers' areas differ by O(curvature^2): about 0.8% at half this scale.)
    let waves = [([0.41, 0.27, -0.33], 0.4), ([-0.32, 0.37, 0.29], 2.1), ([0.31, -0.43, 0.18], 4.0), ([0.25, 0.34, 0.46], 5.2)];
    let (nx, ny, nz) = (72.0, 65.0, 70.0);
    Field::new([72, 65, 70], move |x, y, z| {
        let (u, v, w) = (x * 40.0 / nx, y * 36.0 / ny, z * 38.0 / nz);
        let s: f64 = waves.iter().map(|(k, ph): &([f64; 3], f64)| (k[0] * u + k[1] * v + k[2] * w + ph).sin()).sum();
        let window = |v: f64, n: f64| (std::f64::consts::PI * v / (n - 1.0)).sin().sqrt();
        (0.45 + 0.3 * s) * window(x, nx) * window(y, ny) * window(z, nz)
    })
}

#[test]
fn obj_and_ply_are_closed_and_match_an_independent_mesher() {
    let backends: &[&str] = if gpu_or_skip(Some("its gpu backend, ran the cpu one")) { &["gpu", "cpu"] } else { &["cpu"] };
    for (name, field) in [("sphere", sphere_field()), ("noise", noise_field())] {
        let npy = tmp(&format!("{name}.npy"));
        field.write(&npy);
        let (mt_area, mt_volume) = marching_tetrahedra(&field, 0.5);
        let mut results = Vec::new();
        for backend in backends {
            for ext in ["obj", "ply"] {
                let out = tmp(&format!("{name}-{backend}.{ext}"));
                let summary = mesh_ok(&npy, &out, &["--backend", backend]);
                let mesh = if ext == "obj" { parse_obj(&out) } else { parse_ply(&out) };
                let what = format!("{name} {backend} {ext}");
                let chi = mesh.assert_closed(&what);
                let (area, volume) = (mesh.area(), mesh.volume());
                eprintln!(
                    "{what}: {} triangles, area {area:.3} (MT {mt_area:.3}, {:.3}%), volume {volume:.3} (MT {mt_volume:.3}, {:.3}%), chi {chi} | {summary}",
                    mesh.triangles.len(),
                    rel(area, mt_area) * 100.0,
                    rel(volume, mt_volume) * 100.0
                );
                assert!(rel(area, mt_area) < 0.005, "{what}: area {area} vs {mt_area}");
                assert!(rel(volume, mt_volume) < 0.005, "{what}: volume {volume} vs {mt_volume}");
                assert_eq!(chi % 2, 0, "{what}: a closed orientable surface has an even Euler characteristic");
                if name == "noise" {
                    assert!(chi < 2, "{what}: the noise field has handles (chi {chi})");
                }
                if name == "sphere" {
                    assert_eq!(chi, 2, "{what}: Euler characteristic");
                    // Along the array's axes: the centre is where the field put it.
                    let c: Vec<f64> = (0..3)
                        .map(|k| mesh.positions.iter().map(|p| p[k]).sum::<f64>() / mesh.positions.len() as f64)
                        .collect();
                    assert!((c[0] - 14.3).abs() < 0.05 && (c[1] - 19.1).abs() < 0.05 && (c[2] - 13.6).abs() < 0.05, "{what}: centre {c:?}");
                }
                results.push((area, volume, mesh.triangles.len()));
            }
        }
        // Every backend and format describes the same surface.
        for r in &results {
            assert_eq!(r.2, results[0].2, "{name}: triangle counts {results:?}");
            assert!(rel(r.0, results[0].0) < 1e-6 && rel(r.1, results[0].1) < 1e-6, "{name}: {results:?}");
        }
    }
}

#[test]
fn slab_touching_the_walls_is_closed_with_the_analytic_area_and_volume() {
    // Soil of density 1 up to y = 5 (samples 0..5), touching the floor and four walls.
    let (a, b, c) = (40usize, 14usize, 36usize);
    let h = 6.0;
    let field = Field::new([a, b, c], |_, y, _| if y < h { 1.0 } else { 0.0 });
    let npy = tmp("slab.npy");
    field.write(&npy);
    // The box [-0.5, a-0.5] x [-0.5, h-0.5] x [-0.5, c-0.5] with its edges chamfered at 0.5
    // (cells with two soil corners) and its corners cut (cells with one).
    let (fa, fb, fc) = (a as f64, h, c as f64);
    let volume = fa * fb * fc - 8.0 * 5.0 / 48.0 - 0.5 * (fa + fb + fc - 3.0);
    let area = 2.0 * ((fa - 1.0) * (fb - 1.0) + (fb - 1.0) * (fc - 1.0) + (fa - 1.0) * (fc - 1.0))
        + 4.0 * 0.5f64.sqrt() * (fa + fb + fc - 3.0)
        + 3f64.sqrt();
    let (mt_area, mt_volume) = marching_tetrahedra(&field, 0.5);
    let backend = if gpu_or_skip(Some("its gpu backend, ran the cpu one")) { "gpu" } else { "cpu" };
    let out = tmp("slab.ply");
    mesh_ok(&npy, &out, &["--backend", backend]);
    let mesh = parse_ply(&out);
    assert_eq!(mesh.assert_closed("slab"), 2);
    eprintln!("slab: area {:.3} analytic {area:.3} MT {mt_area:.3}; volume {:.3} analytic {volume:.3} MT {mt_volume:.3}", mesh.area(), mesh.volume());
    assert!(rel(mesh.area(), area) < 1e-6, "area {} vs {area}", mesh.area());
    assert!(rel(mesh.volume(), volume) < 1e-6, "volume {} vs {volume}", mesh.volume());
    assert!(rel(mesh.volume(), mt_volume) < 0.005, "volume {} vs marching tetrahedra {mt_volume}", mesh.volume());
    let lo = (0..3).map(|k| mesh.positions.iter().map(|p| p[k]).fold(f64::MAX, f64::min)).collect::<Vec<_>>();
    let hi = (0..3).map(|k| mesh.positions.iter().map(|p| p[k]).fold(f64::MIN, f64::max)).collect::<Vec<_>>();
    assert_eq!(lo, vec![-0.5, -0.5, -0.5]);
    assert_eq!(hi, vec![fa - 0.5, h - 0.5, fc - 0.5]);
}

#[test]
fn rock_is_its_own_object_or_file_with_the_analytic_volume() {
    // Rock up to y = 2 across the grid (touching the floor and walls), sand of density 1 on it
    // from y = 3 to 5.
    let (a, b, c) = (20usize, 12usize, 16usize);
    let sand = Field::new([a, b, c], |_, y, _| if (3.0..6.0).contains(&y) { 1.0 } else { 0.0 });
    let rock = Field::new([a, b, c], |_, y, _| if y < 3.0 { 1.0 } else { 0.0 });
    let (density, solid) = (tmp("rock-sand.npy"), tmp("rock-solid.npy"));
    sand.write(&density);
    rock.write(&solid);
    let (fa, fb, fc) = (a as f64, 3.0, c as f64);
    let volume = fa * fb * fc - 8.0 * 5.0 / 48.0 - 0.5 * (fa + fb + fc - 3.0);
    let obj = tmp("rock.obj");
    let summary = mesh_ok(&density, &obj, &["--backend", "cpu", "--solid", solid.to_str().unwrap()]);
    assert!(summary.contains("triangles"), "{summary}");
    let r = parse_obj_group(&obj, Some("rock"));
    let s = parse_obj_group(&obj, Some("sand"));
    assert_eq!(r.assert_closed("rock"), 2);
    assert_eq!(s.assert_closed("sand"), 2);
    assert!(rel(r.volume(), volume) < 1e-6, "rock volume {} vs {volume}", r.volume());
    let ply = tmp("rock.ply");
    mesh_ok(&density, &ply, &["--backend", "cpu", "--solid", solid.to_str().unwrap()]);
    let rock_ply = parse_ply(&tmp("rock-rock.ply"));
    assert!(rel(rock_ply.volume(), volume) < 1e-6, "rock.ply volume {}", rock_ply.volume());
    assert!(rel(parse_ply(&ply).volume(), s.volume()) < 1e-6, "the sand's PLY is the sand's OBJ group");
    // Sand inside rock is refused.
    let o = loam_mesh(&["--density", density.to_str().unwrap(), "--solid", density.to_str().unwrap(), "--out", tmp("never.obj").to_str().unwrap(), "--backend", "cpu"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("voxels hold sand inside rock"));
    assert!(!tmp("never.obj").exists());
}

#[test]
fn bad_input_is_one_line_and_exit_code_two() {
    let good = tmp("good.npy");
    sphere_field().write(&good);
    let text = tmp("text.npy");
    std::fs::write(&text, "not an array").unwrap();
    let ints = tmp("ints.npy");
    let mut b = loam_core::npy::encode_npy(&[4, 4, 4], &[0.0; 64]);
    let at = b.windows(3).position(|w| w == b"<f4").unwrap();
    b[at + 1] = b'i';
    std::fs::write(&ints, b).unwrap();
    let flat = tmp("flat.npy");
    loam_core::npy::write_npy(&flat, &[8, 8], &[1.0; 64]).unwrap();
    let empty_dim = tmp("empty_dim.npy");
    loam_core::npy::write_npy(&empty_dim, &[0, 4, 4], &[]).unwrap();
    let nan = tmp("nan.npy");
    let mut d = vec![1.0f32; 27];
    d[13] = f32::NAN;
    loam_core::npy::write_npy(&nan, &[3, 3, 3], &d).unwrap();
    let inf = tmp("inf.npy");
    d[13] = f32::INFINITY;
    loam_core::npy::write_npy(&inf, &[3, 3, 3], &d).unwrap();
    let negative = tmp("negative.npy");
    d[13] = -0.25;
    loam_core::npy::write_npy(&negative, &[3, 3, 3], &d).unwrap();
    let zeros = tmp("zeros.npy");
    loam_core::npy::write_npy(&zeros, &[3, 3, 3], &[0.0; 27]).unwrap();
    let p = |x: &Path| x.to_str().unwrap().to_string();
    let out = p(&tmp("bad-out.obj"));
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec!["--density".into(), p(&tmp("missing.npy")), "--out".into(), out.clone()], "cannot read"),
        (vec!["--density".into(), p(&text), "--out".into(), out.clone()], "not a .npy"),
        (vec!["--density".into(), p(&ints), "--out".into(), out.clone()], "dtype"),
        (vec!["--density".into(), p(&flat), "--out".into(), out.clone()], "shape"),
        (vec!["--density".into(), p(&empty_dim), "--out".into(), out.clone()], "empty"),
        (vec!["--density".into(), p(&nan), "--out".into(), out.clone()], "not finite"),
        (vec!["--density".into(), p(&inf), "--out".into(), out.clone()], "not finite"),
        (vec!["--density".into(), p(&negative), "--out".into(), out.clone()], "negative"),
        (vec!["--density".into(), p(&zeros), "--out".into(), out.clone()], "0 everywhere"),
        (vec!["--density".into(), p(&good), "--out".into(), out.clone(), "--iso".into(), "nan".into()], "not finite"),
        (vec!["--density".into(), p(&good), "--out".into(), out.clone(), "--iso".into(), "0".into()], "must lie in"),
        (vec!["--density".into(), p(&good), "--out".into(), out.clone(), "--iso".into(), "-1".into()], "must lie in"),
        (vec!["--density".into(), p(&good), "--out".into(), out.clone(), "--iso".into(), "1".into()], "must lie in"),
        (vec!["--density".into(), p(&good), "--out".into(), p(&tmp("mesh.stl"))], "unknown mesh format"),
        (vec!["--density".into(), p(&good), "--out".into(), "/nonexistent-folder/x.obj".into()], "does not exist"),
        (vec!["--density".into(), p(&good), "--out".into(), out.clone(), "--backend".into(), "tpu".into()], "tpu"),
    ];
    for (args, expect) in cases {
        let o = Command::new(BIN).arg("mesh").args(&args).env("XDG_RUNTIME_DIR", "/tmp").output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        let lines: Vec<&str> = stderr.lines().filter(|l| !l.contains("XDG_RUNTIME_DIR")).collect();
        assert_eq!(o.status.code(), Some(2), "{args:?}: {stderr}");
        assert_eq!(lines.len(), 1, "{args:?}: one line, got {stderr:?}");
        assert!(lines[0].starts_with("error: ") && lines[0].contains(expect), "{args:?}: {:?} should mention {expect:?}", lines[0]);
        assert!(!Path::new(&out).exists(), "{args:?}: no output on error");
        assert!(!stderr.contains("panicked"), "{args:?}");
    }
}
