//! `loam simulate` as a user runs it: outputs, statistics, and one clear line for bad input.

mod common;

use common::skip::gpu_or_skip;
use common::{loam, one_line_error};
use std::path::{Path, PathBuf};

use loam_core::npy::{encode_npy, parse_npy};

fn dir(name: &str) -> PathBuf {
    common::dir("simulate", name)
}

fn write(path: &Path, bytes: &[u8]) {
    std::fs::write(path, bytes).unwrap();
}

/// A (X, Y, Z) float32 array with a small pile in it.
fn pile(x: usize, y: usize, z: usize) -> Vec<f32> {
    let mut d = vec![0f32; x * y * z];
    for i in 0..x {
        for j in 0..y {
            for k in 0..z {
                if j < 2 || (j < y / 2 && i.abs_diff(x / 2) < 3 && k.abs_diff(z / 2) < 3) {
                    d[(i * y + j) * z + k] = 1.0;
                }
            }
        }
    }
    d
}

fn int32_npy() -> Vec<u8> {
    let mut b = encode_npy(&[4, 4, 4], &[0.0; 64]);
    let at = b.windows(3).position(|w| w == b"<f4").unwrap();
    b[at..at + 3].copy_from_slice(b"<i4");
    b
}

#[test]
fn simulate_writes_fields_and_stats_with_exact_mass_on_both_backends() {
    let d = dir("ok");
    let input = d.join("in.npy");
    write(&input, &encode_npy(&[12, 10, 8], &pile(12, 10, 8)));
    let mut results = Vec::new();
    let backends: &[&str] = if gpu_or_skip(Some("its gpu backend and the comparison with it, ran the cpu one")) { &["gpu", "cpu"] } else { &["cpu"] };
    for &backend in backends {
        let (od, ov, st) = (d.join(format!("d-{backend}.npy")), d.join(format!("v-{backend}.npy")), d.join(format!("s-{backend}.json")));
        let out = loam()
            .args(["simulate", "--density"])
            .arg(&input)
            .args(["--steps", "25", "--k", "2", "--heuristic", "2,1", "--wind", "3,0,-1", "--backend", backend])
            .arg("--out-density")
            .arg(&od)
            .arg("--out-velocity")
            .arg(&ov)
            .arg("--stats")
            .arg(&st)
            .output()
            .unwrap();
        assert!(out.status.success(), "{backend}: {}", String::from_utf8_lossy(&out.stderr));
        let density = parse_npy(&od, &std::fs::read(&od).unwrap()).unwrap();
        assert_eq!(density.shape, vec![12, 10, 8]);
        let velocity = parse_npy(&ov, &std::fs::read(&ov).unwrap()).unwrap();
        assert_eq!(velocity.shape, vec![12, 10, 8, 3]);
        let stats: serde_json::Value = serde_json::from_slice(&std::fs::read(&st).unwrap()).unwrap();
        assert_eq!(stats["backend"], backend);
        let steps = stats["steps"].as_array().unwrap();
        assert_eq!(steps.len(), 25);
        let start = stats["initial_mass_units"].as_u64().unwrap();
        assert!(start > 0);
        for s in steps {
            assert_eq!(s["mass_units"].as_u64().unwrap(), start, "exact mass at step {}", s["step"]);
            for key in ["mass", "overflowed_voxels", "max_density", "max_speed"] {
                assert!(s.get(key).is_some(), "stats has {key}");
            }
        }
        results.push((std::fs::read(&od).unwrap(), std::fs::read(&ov).unwrap()));
    }
    assert!(results.iter().all(|r| *r == results[0]), "GPU and CPU outputs are identical files");
}

#[test]
fn simulate_runs_scenes() {
    let d = dir("scene");
    // The default backend (the GPU) where there is one, else the CPU.
    let mut blob = loam();
    blob.args(["simulate", "--scene", "blob", "--steps", "5", "--out-density"]).arg(d.join("b.npy"));
    if !gpu_or_skip(Some("the default (gpu) backend, ran the cpu one")) {
        blob.args(["--backend", "cpu"]);
    }
    let out = blob.output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let file = d.join("mine.toml");
    std::fs::write(&file, "size = [8, 8, 8]\n[params]\npasses = 0\n[[shape]]\nkind = \"box\"\nmin = [2, 2, 2]\nmax = [5, 5, 5]\n").unwrap();
    let out = loam().args(["simulate", "--scene"]).arg(&file).args(["--steps", "3", "--backend", "cpu"]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn bad_input_gets_one_clear_line_and_no_output() {
    let d = dir("bad");
    let good = d.join("good.npy");
    write(&good, &encode_npy(&[4, 4, 4], &pile(4, 4, 4)));
    let mut cases: Vec<(&str, Vec<u8>, Vec<&str>, &str)> = vec![
        ("text.npy", b"not numpy at all".to_vec(), vec![], "not a .npy file"),
        ("int.npy", int32_npy(), vec![], "dtype '<i4'"),
        ("shape2.npy", encode_npy(&[8, 8], &[0.0; 64]), vec![], "shape (X, Y, Z)"),
        ("nan.npy", encode_npy(&[2, 2, 2], &[0.0, 1.0, f32::NAN, 0.0, 0.0, 0.0, 0.0, 0.0]), vec![], "not finite"),
        ("inf.npy", encode_npy(&[2, 2, 2], &[0.0, 1.0, f32::INFINITY, 0.0, 0.0, 0.0, 0.0, 0.0]), vec![], "not finite"),
        ("neg.npy", encode_npy(&[2, 2, 2], &[0.0, -0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]), vec![], "negative"),
        ("empty.npy", encode_npy(&[0, 4, 4], &[]), vec![], "empty"),
        ("huge.npy", encode_npy(&[1, 1, 9000], &[0.0; 9000]), vec![], "exceeds the adapter"),
        ("k.npy", encode_npy(&[4, 4, 4], &pile(4, 4, 4)), vec!["--k", "17"], "K = 17"),
        ("m.npy", encode_npy(&[4, 4, 4], &pile(4, 4, 4)), vec!["--model", "clay"], "model 'clay'"),
        ("r0.npy", encode_npy(&[4, 4, 4], &pile(4, 4, 4)), vec!["--repose", "0"], "angle of repose 0.0°"),
        ("r95.npy", encode_npy(&[4, 4, 4], &pile(4, 4, 4)), vec!["--repose", "95"], "angle of repose 95.0°"),
        ("rx.npy", encode_npy(&[4, 4, 4], &pile(4, 4, 4)), vec!["--repose", "steep"], "'steep' is not a number"),
        ("h.npy", encode_npy(&[4, 4, 4], &pile(4, 4, 4)), vec!["--heuristic", "5"], "heuristic 5"),
        ("hs.npy", encode_npy(&[4, 4, 4], &pile(4, 4, 4)), vec!["--heuristic", "2,x"], "heuristic 'x'"),
        ("dt.npy", encode_npy(&[4, 4, 4], &pile(4, 4, 4)), vec!["--dt", "-0.1"], "dt"),
        ("dtnan.npy", encode_npy(&[4, 4, 4], &pile(4, 4, 4)), vec!["--dt", "NaN"], "dt"),
        ("dtinf.npy", encode_npy(&[4, 4, 4], &pile(4, 4, 4)), vec!["--dt", "inf"], "dt"),
        ("wind.npy", encode_npy(&[4, 4, 4], &pile(4, 4, 4)), vec!["--wind", "1,2"], "three numbers"),
    ];
    // A grid beyond the adapter's limits is bad input only where there is an adapter.
    if !gpu_or_skip(Some("its case of a grid beyond the adapter's limits")) {
        cases.retain(|c| c.0 != "huge.npy");
    }
    for (name, bytes, extra, expect) in cases {
        let input = d.join(name);
        write(&input, &bytes);
        let out_file = d.join(format!("out-{name}"));
        let out = loam().args(["simulate", "--density"]).arg(&input).args(["--steps", "2"]).args(&extra).arg("--out-density").arg(&out_file).output().unwrap();
        one_line_error(&out, expect);
        assert!(!out_file.exists(), "{name}: no partial output");
    }
    // Unreadable input, wrong velocity shape, missing output folder, missing input.
    let out = loam().args(["simulate", "--density"]).arg(d.join("missing.npy")).output().unwrap();
    one_line_error(&out, "cannot read");
    let vel = d.join("vel.npy");
    write(&vel, &encode_npy(&[4, 4, 4], &[0.0; 64]));
    let out = loam().args(["simulate", "--density"]).arg(&good).arg("--velocity").arg(&vel).output().unwrap();
    one_line_error(&out, "velocity must have shape");
    let out = loam().args(["simulate", "--density"]).arg(&good).arg("--out-density").arg(d.join("nope/x.npy")).output().unwrap();
    one_line_error(&out, "does not exist");
    let out = loam().args(["simulate"]).output().unwrap();
    one_line_error(&out, "--density");
    let out = loam().args(["simulate", "--density"]).arg(&good).args(["--steps", "many"]).output().unwrap();
    one_line_error(&out, "many");
}

/// `pile` with a rock slab under the pile's column, as uint8 (1 rock), bool or float32.
fn slab(x: usize, y: usize, z: usize) -> Vec<u8> {
    (0..x * y * z).map(|i| u8::from((i / z) % y == 3 && i / (y * z) < 2)).collect()
}

fn with_descr(mut npy: Vec<u8>, from: &[u8; 3], to: &[u8; 3]) -> Vec<u8> {
    let at = npy.windows(3).position(|w| w == from).unwrap();
    npy[at..at + 3].copy_from_slice(to);
    npy
}

#[test]
fn simulate_takes_rock_and_keeps_the_books_of_sources_and_sinks() {
    let d = dir("rock");
    // Rock from a uint8, a bool and a float32 file gives the same run; --out-solid writes it back.
    let (x, y, z) = (12, 10, 8);
    let mut density = pile(x, y, z);
    let rock = slab(x, y, z);
    for (i, r) in rock.iter().enumerate() {
        if *r != 0 {
            density[i] = 0.0;
        }
    }
    let input = d.join("in.npy");
    write(&input, &encode_npy(&[x, y, z], &density));
    let u8_file = d.join("solid-u8.npy");
    write(&u8_file, &loam_core::npy::encode_npy_u8(&[x, y, z], &rock));
    let bool_file = d.join("solid-bool.npy");
    write(&bool_file, &with_descr(loam_core::npy::encode_npy_u8(&[x, y, z], &rock), b"|u1", b"|b1"));
    let f32_file = d.join("solid-f32.npy");
    write(&f32_file, &encode_npy(&[x, y, z], &rock.iter().map(|&r| r as f32 * 2.5).collect::<Vec<_>>()));
    let mut finals = Vec::new();
    for (name, solid) in [("u8", &u8_file), ("bool", &bool_file), ("f32", &f32_file)] {
        let (od, os) = (d.join(format!("d-{name}.npy")), d.join(format!("s-{name}.npy")));
        let out = loam()
            .args(["simulate", "--backend", "cpu", "--steps", "20", "--density"])
            .arg(&input)
            .arg("--solid")
            .arg(solid)
            .arg("--out-density")
            .arg(&od)
            .arg("--out-solid")
            .arg(&os)
            .output()
            .unwrap();
        assert!(out.status.success(), "{name}: {}", String::from_utf8_lossy(&out.stderr));
        let back = parse_npy(&os, &std::fs::read(&os).unwrap()).unwrap();
        assert_eq!(back.data.iter().map(|&v| v as u8).collect::<Vec<_>>(), rock, "{name}: --out-solid gives the rock back");
        finals.push(std::fs::read(&od).unwrap());
    }
    assert!(finals.windows(2).all(|w| w[0] == w[1]), "the three encodings of the rock run alike");
    // Sand inside rock, a solid of another shape: one line, exit 2, nothing written.
    let inside = d.join("inside.npy");
    write(&inside, &loam_core::npy::encode_npy_u8(&[x, y, z], &vec![1; x * y * z]));
    let out_file = d.join("never.npy");
    let out = loam().args(["simulate", "--backend", "cpu", "--density"]).arg(&input).arg("--solid").arg(&inside).arg("--out-density").arg(&out_file).output().unwrap();
    one_line_error(&out, "voxels hold sand inside rock");
    assert_eq!(out.status.code(), Some(2));
    let wrong = d.join("wrong.npy");
    write(&wrong, &loam_core::npy::encode_npy_u8(&[4, 4, 4], &[0; 64]));
    let out = loam().args(["simulate", "--backend", "cpu", "--density"]).arg(&input).arg("--solid").arg(&wrong).arg("--out-density").arg(&out_file).output().unwrap();
    one_line_error(&out, "solid must have shape");
    assert!(!out_file.exists());
    // A scene with a source and a sink: start + poured - drained = now, every step.
    let scene = d.join("books.toml");
    std::fs::write(
        &scene,
        "size = [12, 16, 12]\n[[shape]]\nkind = \"plate\"\nmaterial = \"rock\"\nmin = [0, 4, 0]\nmax = [11, 4, 11]\nhole_centre = [5.5, 5.5]\nhole_radius = 3\n\
         [[source]]\nkind = \"box\"\nmin = [4, 7, 4]\nmax = [7, 8, 7]\nrate = 30\nvelocity = [0, -4, 0]\n[[sink]]\nmin = [0, 0, 0]\nmax = [11, 1, 11]\n",
    )
    .unwrap();
    let stats = d.join("books.json");
    let out = loam().args(["simulate", "--backend", "cpu", "--steps", "60", "--scene"]).arg(&scene).arg("--stats").arg(&stats).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let doc: serde_json::Value = serde_json::from_slice(&std::fs::read(&stats).unwrap()).unwrap();
    let start = doc["initial_mass_units"].as_u64().unwrap();
    let rows = doc["steps"].as_array().unwrap();
    assert_eq!(rows.len(), 60);
    for r in rows {
        let (now, poured, drained) = (r["mass_units"].as_u64().unwrap(), r["poured_units"].as_u64().unwrap(), r["drained_units"].as_u64().unwrap());
        assert_eq!(start + poured - drained, now, "step {}", r["step"]);
    }
    let last = rows.last().unwrap();
    assert!(last["poured_units"].as_u64().unwrap() > 0 && last["drained_units"].as_u64().unwrap() > 0, "{last}");
    // Never more than asked; less, and the run says so (here the stream's lower layer fills
    // for a few steps as the falling sand gathers into whole voxels).
    let asked = 60 * loam_core::exchange::units_per_step(30.0, 1.0 / 60.0);
    let poured = last["poured_units"].as_u64().unwrap();
    assert!(poured <= asked, "{poured} poured, {asked} asked");
    assert_eq!(String::from_utf8_lossy(&out.stderr).contains("loam: the sources poured"), poured < asked, "{}", String::from_utf8_lossy(&out.stderr));
    // One voxel asked for 30 voxels/s cannot pass it: the run says so, in a line of its own.
    let narrow = d.join("narrow.toml");
    std::fs::write(&narrow, "size = [8, 12, 8]\n[[source]]\nkind = \"box\"\nmin = [4, 9, 4]\nmax = [4, 9, 4]\nrate = 30\n").unwrap();
    let out = loam().args(["simulate", "--backend", "cpu", "--steps", "30", "--scene"]).arg(&narrow).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    let note = err.lines().find(|l| l.starts_with("loam: the sources poured")).unwrap_or_else(|| panic!("no note of the shortfall: {err}"));
    assert!(note.contains("% of what their rates ask for") && note.contains(&format!("of {} units", 30 * loam_core::exchange::units_per_step(30.0, 1.0 / 60.0))), "{note}");
    // A negative rate and an unknown material: one line each.
    for (bad, expect) in [
        ("size = [8, 8, 8]\n[[source]]\nkind = \"sphere\"\ncentre = [4, 4, 4]\nradius = 1\nrate = -3\n", "rate -3"),
        ("size = [8, 8, 8]\n[[shape]]\nkind = \"box\"\nmaterial = \"lava\"\nmin = [0, 0, 0]\nmax = [1, 1, 1]\n", "unknown material 'lava'"),
        ("size = [8, 8, 8]\n[[sink]]\nmin = [0, 0, 0]\nmax = [8, 1, 1]\n", "not inside the [8, 8, 8] grid"),
    ] {
        let file = d.join("bad.toml");
        std::fs::write(&file, bad).unwrap();
        let out = loam().args(["simulate", "--backend", "cpu", "--steps", "1", "--scene"]).arg(&file).output().unwrap();
        one_line_error(&out, expect);
        assert_eq!(out.status.code(), Some(2), "{expect}");
    }
}
