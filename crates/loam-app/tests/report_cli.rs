//! `loam report stability|thesis|accuracy --quick` and `loam bench` as a user runs them: the
//! files exist, parse, name the adapter and build, and hold what the reports promise; bad input
//! is one line, exit 2, and writes nothing. The reports run one at a time (each is about a
//! minute on lavapipe in a debug build). Every report and the bench need a GPU: without one
//! (or with LOAM_SKIP_GPU_TESTS=1) they are reported as skipped.

mod common;

use common::skip::gpu_or_skip;
use std::path::PathBuf;
use std::process::{Command, Output};
use std::sync::Mutex;

static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

fn loam(args: &[&str]) -> Output {
    let _turn = ONE_AT_A_TIME.lock().unwrap_or_else(|p| p.into_inner());
    let out = Command::new(env!("CARGO_BIN_EXE_loam")).args(args).env("XDG_RUNTIME_DIR", "/tmp").output().expect("run loam");
    out
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("loam-report-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn ok(out: &Output) {
    assert!(out.status.success(), "exit {:?}\nstdout: {}\nstderr: {}", out.status.code(), String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
}

fn read(p: PathBuf) -> String {
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Parses a CSV with quoted fields; returns the header and the rows, each as many fields as the header.
fn csv(text: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let parse = |line: &str| {
        let (mut fields, mut cur, mut quoted) = (Vec::new(), String::new(), false);
        let mut chars = line.chars().peekable();
        while let Some(c) = chars.next() {
            match (c, quoted) {
                ('"', true) if chars.peek() == Some(&'"') => {
                    cur.push('"');
                    chars.next();
                }
                ('"', _) => quoted = !quoted,
                (',', false) => fields.push(std::mem::take(&mut cur)),
                _ => cur.push(c),
            }
        }
        fields.push(cur);
        fields
    };
    let mut lines = text.lines();
    let header = parse(lines.next().expect("a header"));
    let rows: Vec<Vec<String>> = lines.map(parse).collect();
    for r in &rows {
        assert_eq!(r.len(), header.len(), "row {r:?}");
    }
    (header, rows)
}

fn col(header: &[String], name: &str) -> usize {
    header.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name} in {header:?}"))
}

fn names_adapter_and_build(md: &str) {
    assert!(md.contains("- adapter: "), "{md}");
    assert!(md.contains("- backend: "), "{md}");
    assert!(md.contains("- build: debug") || md.contains("- build: release"), "{md}");
}

#[test]
fn stability_quick_passes_every_case_and_writes_a_row_each() {
    if !gpu_or_skip(None) {
        return;
    }
    let d = dir("stability");
    let out = loam(&["report", "stability", "--quick", "--out", d.to_str().unwrap()]);
    ok(&out);
    let md = read(d.join("stability.md"));
    names_adapter_and_build(&md);
    let rows: Vec<&str> = md.lines().filter(|l| l.starts_with('|') && l.ends_with("| pass |")).collect();
    // 14 cases x 2 variants x 2 models, all passing, with exact mass and GPU = CPU.
    assert_eq!(rows.len(), 56, "{md}");
    for model in ["seed", "sand"] {
        assert_eq!(rows.iter().filter(|r| r.contains(&format!("| {model} K="))).count(), 28, "{model} rows");
    }
    assert!(rows.iter().all(|r| r.contains("(exact)") && r.contains("| yes | pass |")));
    for case in ["dt 0.5 s", "gravity x100", "wind >> gravity", "full grid", "single voxel", "50x capacity", "checkerboard 1/0", "density 0.5", "density 1.0", "speed >> K/dt", "grid 1x1x1", "grid 1x64x1", "grid 256x2x256"] {
        assert!(rows.iter().any(|r| r.starts_with(&format!("| {case} |"))), "no row for {case}");
    }
    assert!(md.contains("**56 of 56 runs pass.**"));
}

#[test]
fn fidelity_quick_measures_the_angle_of_repose_and_the_runout_law() {
    if !gpu_or_skip(None) {
        return;
    }
    let d = dir("fidelity");
    // The physics on the CPU reference (the same bits as the GPU's, which the GPU = CPU tests
    // and this report's own exactness rows check; on lavapipe, half the time); GPU = CPU, the
    // costs and the shelf's sleep on the adapter.
    let out = loam(&["report", "fidelity", "--quick", "--backend", "cpu", "--out", d.to_str().unwrap()]);
    ok(&out);
    let md = read(d.join("fidelity.md"));
    names_adapter_and_build(&md);
    assert!(md.contains("physics (collapses, heaps, falls, silos, blade, hourglass) run on: cpu reference (loam-core::cpu)"), "{md}");
    // Each angle's row: the flank within 2° of the angle asked for, mass exact.
    for r in ["25", "33", "40"] {
        let row = md.lines().find(|l| l.starts_with(&format!("| {r}° |"))).unwrap_or_else(|| panic!("no repose row {r}: {md}"));
        let flank: f64 = row.split('|').nth(3).unwrap().trim().trim_end_matches('°').parse().unwrap();
        assert!((flank - r.parse::<f64>().unwrap()).abs() <= 2.0, "{row}");
        assert!(row.ends_with("| yes |"), "{row}");
    }
    assert!(md.contains("| exponent, a ≥ 2 |") && md.contains("| prefactor, a ≥ 2 |"), "{md}");
    // The collapse in time and space, in the sand model and with flow: each column's front, R99
    // and times in τ; the front against time at a = 2; the resolution study's two R0.
    let tables: Vec<Vec<Vec<&str>>> = md
        .split("| a | R0 | front |")
        .skip(1)
        .map(|t| t.lines().skip(2).take_while(|l| l.starts_with("| ")).map(|l| l.split('|').map(str::trim).collect()).collect())
        .collect();
    assert_eq!(tables.len(), 2, "the sand model and flow: {md}");
    assert_eq!((tables[0].len(), tables[1].len()), (5, 2), "five columns, two of them again with flow: {md}");
    for rows in &tables {
        for row in rows {
            let (r0, front, r99): (f64, f64, f64) = (row[2].parse().unwrap(), row[3].parse().unwrap(), row[8].parse().unwrap());
            assert!(front > r0 && r99 > r0 * 0.9, "the sand ran out: {row:?}");
            assert!(row[11].ends_with('τ') && (row[13].ends_with('τ') || row[13] == "not at rest"), "times in τ: {row:?}");
        }
    }
    // With flow the tall columns run out further (measured at a = 2 and 4, R0 = 4: 1.46 and
    // 2.93 R0 against 0.97 and 1.46) and rest sooner.
    for flow in &tables[1] {
        let sand = tables[0].iter().find(|r| r[1] == flow[1]).unwrap_or_else(|| panic!("no a = {} without flow: {md}", flow[1]));
        let (without, with): (f64, f64) = (sand[4].parse().unwrap(), flow[4].parse().unwrap());
        assert!(with >= 1.2 * without, "a = {}: runout {with} with flow, {without} without", flow[1]);
    }
    // Heaps poured from a source, with and without flow: mass all there, at rest.
    let heaps: Vec<&str> = md.lines().filter(|l| l.starts_with("| 33° | no |") || l.starts_with("| 33° | yes |")).collect();
    assert_eq!(heaps.len(), 2, "{md}");
    assert!(heaps.iter().all(|l| l.ends_with("| yes | yes |")), "{heaps:?}");
    assert!(md.contains("The front against time at a = 1.97"), "{md}");
    assert!(md.contains("Resolution at a = 2") && md.contains("Spread of the runout over these R0:"), "{md}");
    let exact: Vec<&str> = md.lines().filter(|l| l.starts_with("| K=")).collect();
    assert_eq!(exact.len(), 6, "{md}");
    assert!(exact.iter().all(|l| l.ends_with("| yes | yes |")), "GPU = CPU and mass exact in the sand model: {exact:?}");
    let csv = read(d.join("fidelity.csv"));
    assert_eq!(csv.lines().next(), Some("experiment,parameter,value,measured,reference,steps"));
    assert_eq!(csv.lines().filter(|l| l.starts_with("collapse_runout,")).count(), 5);
    assert_eq!(csv.lines().filter(|l| l.starts_with("collapse_front,")).count(), 5);
    assert_eq!(csv.lines().filter(|l| l.starts_with("collapse_resolution,")).count(), 2);
    assert_eq!(csv.lines().filter(|l| l.starts_with("collapse_front_flow,")).count(), 2);
    assert_eq!(csv.lines().filter(|l| l.starts_with("poured_heap_flank_deg")).count(), 2);
    assert!(csv.lines().filter(|l| l.starts_with("collapse_front_in_time,")).count() >= 5 * 3, "{csv}");
    let png = std::fs::read(d.join("runout.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    // With rock: the silos drain with exact books, at a rate that halves under g / 4 (W ∝ √g
    // within 20%) and barely changes with 3× the head; the shelf rests asleep; the hourglass
    // stays symmetric; GPU = CPU with rock, a source and a sink in both models.
    let silos: Vec<&str> = md.lines().filter(|l| ["| 4 | 10.0 |", "| 5 | 12.5 |", "| 6 | 15.0 |"].iter().any(|p| l.starts_with(p))).collect();
    assert_eq!(silos.len(), 3, "{md}");
    assert!(silos.iter().all(|l| l.ends_with("| yes |")), "{silos:?}");
    let figure = |label: &str| -> f64 {
        let row = md.lines().find(|l| l.starts_with(label)).unwrap_or_else(|| panic!("no row {label}"));
        row.split('|').nth(2).unwrap().trim().parse().unwrap()
    };
    let g_ratio = figure("| W at g/4 / W at g");
    assert!((0.4..=0.6).contains(&g_ratio), "W at g/4 over W at g: {g_ratio}");
    let head_ratio = figure("| W with 3× the fill");
    assert!((0.8..=1.2).contains(&head_ratio), "W with 3x the fill: {head_ratio}");
    assert!(md.contains("sand voxels still moving | 0 |") && md.contains("(asleep: 0) | 0 |"), "{md}");
    assert!(md.contains("x ↔ −x, z ↔ −z, x ↔ z | 0, 0, 0 |"), "{md}");
    let rock: Vec<&str> = md.lines().filter(|l| l.starts_with("| rock, ")).collect();
    assert_eq!(rock.len(), 6, "{md}");
    assert!(rock.iter().all(|l| l.ends_with("| yes | yes |")), "{rock:?}");
    assert!(md.contains("| drop r10, a floor of rock |") && md.contains("| hourglass, draining |"), "{md}");
    assert_eq!(csv.lines().filter(|l| l.starts_with("silo_discharge,")).count(), 5);
    // Bodies: the blade pushes a berm and feels the sand against its motion, mass exact, no
    // sand inside it; GPU = CPU with moving bodies.
    assert!(md.contains("Mass exact at every reading: yes; sand voxels inside the blade at any reading: 0."), "{md}");
    let blade: Vec<Vec<f64>> = md
        .lines()
        .skip_while(|l| !l.starts_with("| pushed (voxels) |"))
        .skip(2)
        .take_while(|l| l.starts_with("| "))
        .map(|l| l.split('|').filter_map(|c| c.trim().parse().ok()).collect())
        .collect();
    assert_eq!(blade.len(), 9, "{md}");
    let last = blade.last().unwrap();
    assert!((last[0] - 30.0).abs() < 0.5 && last[1] >= 3.0 && last[3] < 0.0, "pushed, berm, pushed mass, force: {last:?}");
    assert!(blade[0][3] > last[3], "the force grows with the berm: {blade:?}");
    let bodies: Vec<&str> = md.lines().filter(|l| l.starts_with("| three moving bodies")).collect();
    assert_eq!(bodies.len(), 6, "{md}");
    assert!(bodies.iter().all(|l| l.ends_with("| yes | yes |")), "{bodies:?}");
    assert_eq!(csv.lines().filter(|l| l.starts_with("blade,")).count(), 9);
}

/// `report silo --backend cpu` opens no adapter (an adapter name that matches none would fail
/// it) and drains the quick report's D = 4 silo to the same figures as the fidelity report's
/// (38.4 voxels/s on lavapipe and on the CPU alike), its books exact.
#[test]
fn silo_on_the_cpu_reference_needs_no_adapter_and_gives_the_gpus_figures() {
    let d = dir("silo-cpu");
    let out = Command::new(env!("CARGO_BIN_EXE_loam"))
        .args(["report", "silo", "--quick", "--orifices", "4", "--backend", "cpu", "--out", d.to_str().unwrap()])
        .env("XDG_RUNTIME_DIR", "/tmp")
        .env("WGPU_ADAPTER_NAME", "no adapter is called this")
        .output()
        .expect("run loam");
    ok(&out);
    let md = read(d.join("silo.md"));
    assert!(md.contains("- adapter: cpu reference (loam-core::cpu)"), "{md}");
    let row = md.lines().find(|l| l.starts_with("| 4 | 10.0 | 15.0 |")).unwrap_or_else(|| panic!("no D = 4 row: {md}"));
    assert!(row.contains("| 38.4 |") && row.ends_with("| 250 | yes |"), "{row}");
    let csv = read(d.join("silo.csv"));
    assert_eq!(csv.lines().filter(|l| l.starts_with("silo_discharge,")).count(), 3, "{csv}");
}

#[test]
fn thesis_quick_writes_all_six_tables_beside_the_thesis_numbers() {
    if !gpu_or_skip(None) {
        return;
    }
    let d = dir("thesis");
    let out = loam(&["report", "thesis", "--quick", "--out", d.to_str().unwrap()]);
    ok(&out);
    let md = read(d.join("thesis.md"));
    names_adapter_and_build(&md);
    assert!(md.contains("vsync-capped at 60"));
    for t in ["4.1", "4.2", "4.3", "4.4", "4.5", "4.6"] {
        assert!(md.contains(&format!("## Table {t}")), "table {t}");
    }
    let (h, rows) = csv(&read(d.join("thesis.csv")));
    // 9 (K x radius) + 4 heuristics x 5 pass counts + grids 16, 32, 64 in quick mode.
    assert_eq!(rows.len(), 9 + 20 + 3);
    let (ms, sps, fps, table) = (col(&h, "ms_per_step"), col(&h, "steps_per_s"), col(&h, "thesis_fps"), col(&h, "table"));
    for r in &rows {
        let m: f64 = r[ms].parse().unwrap();
        let s: f64 = r[sps].parse().unwrap();
        assert!(m > 0.0 && (s * m / 1e3 - 1.0).abs() < 1e-2, "{r:?}");
        assert!(r[col(&h, "time_source")] == "gpu" || r[col(&h, "time_source")] == "wall");
    }
    // The thesis's own numbers, copied from the seed.
    assert_eq!(rows[0][fps], "60.06");
    assert_eq!(rows.iter().filter(|r| r[table] == "4.3").map(|r| r[fps].as_str()).collect::<Vec<_>>(), ["60.03", "60.01", "59.8", "56.52", "53.31"]);
    // More overflow passes cost more (17 against 1 pass, every heuristic): a 5x difference in work.
    for t in ["4.2", "4.3", "4.4", "4.5"] {
        let m: Vec<f64> = rows.iter().filter(|r| r[table] == t).map(|r| r[ms].parse().unwrap()).collect();
        assert!(m[4] > m[0], "table {t}: {m:?}");
    }
}

#[test]
fn accuracy_quick_writes_csv_png_and_a_recommendation() {
    if !gpu_or_skip(None) {
        return;
    }
    let d = dir("accuracy");
    let out = loam(&["report", "accuracy", "--quick", "--out", d.to_str().unwrap()]);
    ok(&out);
    let md = read(d.join("accuracy.md"));
    names_adapter_and_build(&md);
    assert!(md.contains("## Recommendation") && md.contains("**Recommended"), "{md}");
    assert!(md.contains("**Reference**"));
    let (h, rows) = csv(&read(d.join("accuracy.csv")));
    assert_eq!(rows.len(), 4 * 18, "4 scenes x 17 configurations + the reference");
    let (err, mass, ms, front, scene) = (col(&h, "error_m"), col(&h, "mass_error_units"), col(&h, "ms_per_step"), col(&h, "pareto"), col(&h, "scene"));
    for r in &rows {
        assert_eq!(r[mass], "0", "mass must be exact: {r:?}");
        // Errors in metres (one voxel of the 16-voxel grid): the ballistic RMS within a tenth
        // of a voxel (at most 0.026 measured), the RMS height against the reference within one
        // voxel (at most 0.73, on the 12-voxel grid; 0.06 on the others).
        let e: f64 = r[err].parse().unwrap();
        let bound = if r[scene] == "free_fall" { 0.1 } else { 1.0 };
        assert!(e < bound, "error {e} m, more than {bound} m: {r:?}");
        assert!(r[ms].parse::<f64>().unwrap() > 0.0);
    }
    for s in ["free_fall", "column", "wind_pile", "drop"] {
        assert!(rows.iter().any(|r| r[scene] == s && r[front] == "true"), "{s} has a Pareto front");
    }
    // The reference of the height-field scenes has zero error by definition.
    assert!(rows.iter().filter(|r| r[scene] == "column" && r[col(&h, "group")] == "reference").all(|r| r[err].parse::<f64>().unwrap() == 0.0));
    let png = std::fs::read(d.join("accuracy.png")).unwrap();
    let reader = png::Decoder::new(std::io::Cursor::new(png)).read_info().unwrap();
    assert!(reader.info().width >= 800 && reader.info().height >= 600);
    // Against physics: one row per configuration, the sand model's piles at the angle asked for.
    assert!(md.contains("## Against physics") && md.contains("**Recommendation (against physics).**"), "{md}");
    let (h, rows) = csv(&read(d.join("accuracy_physics.csv")));
    assert_eq!(rows.len(), 4, "base, dt, K, model");
    let (model, repose, group) = (col(&h, "model"), col(&h, "repose_error_deg"), col(&h, "group"));
    for r in &rows {
        if r[model] == "sand" {
            // |flank - repose|: within 2° at the default settings (0.55° measured), within 5°
            // at dt = 1/30 s or K = 2 (2.96° and 0.55° measured).
            let e: f64 = r[repose].parse().unwrap();
            let bound = if r[group] == "base" { 2.0 } else { 5.0 };
            assert!(e <= bound, "the pile within {bound}° of the angle asked for: {r:?}");
        } else {
            assert_eq!(r[repose], "", "the seed's column does not collapse: {r:?}");
        }
    }
    assert!(std::fs::read(d.join("accuracy_physics.png")).unwrap().starts_with(b"\x89PNG"));
}

#[test]
fn bench_prints_the_roofline_table_and_writes_json() {
    if !gpu_or_skip(None) {
        return;
    }
    let d = dir("bench");
    std::fs::create_dir_all(&d).unwrap();
    let json = d.join("bench.json");
    let out = loam(&["bench", "--size", "8", "--reps", "1", "--json", json.to_str().unwrap()]);
    ok(&out);
    let text = String::from_utf8_lossy(&out.stdout);
    for k in ["loam.copy", "loam.advect.k3", "loam.overflow.h2", "loam.surface (MC)", "step + extract", "of copy", "x copy", "scene: settled", "scene: all moving", "scene: drop, falling", "scene: drop r10, falling", "scene: drop r10 on rock, falling", "scene: hourglass, draining", "scene: blade through a bed"] {
        assert!(text.contains(k), "{k} missing from\n{text}");
    }
    let v: serde_json::Value = serde_json::from_str(&read(json)).unwrap();
    let kernels = v["kernels"].as_array().unwrap();
    assert_eq!(kernels.len(), 24);
    assert!(kernels.iter().all(|k| k["multiple_of_copy"].as_f64().unwrap() > 0.0));
    assert_eq!(kernels[0]["name"], "loam.copy");
    // Each row's bandwidth is its bytes over its time on the 8³ grid, and its fraction and
    // multiple of the copy follow from its bandwidth and time against the copy's.
    let field = |k: &serde_json::Value, name: &str| k[name].as_f64().unwrap_or_else(|| panic!("{name} in {k}"));
    let rel = |a: f64, b: f64| (a / b - 1.0).abs();
    let copy = &kernels[0];
    for k in kernels {
        let ms = field(k, "ms");
        assert!(ms.is_finite() && ms > 0.0, "{k}");
        assert!(rel(field(k, "gb_per_s"), field(k, "bytes_per_voxel") * 512.0 / ms / 1e6) < 1e-9, "{k}");
        assert!(rel(field(k, "fraction_of_copy"), field(k, "gb_per_s") / field(copy, "gb_per_s")) < 1e-9, "{k}");
        assert!(rel(field(k, "multiple_of_copy"), ms / field(copy, "ms")) < 1e-9, "{k}");
    }
    assert!(v["adapter"].as_str().unwrap().len() > 3 && (v["build"] == "debug" || v["build"] == "release"));
}

#[test]
fn bad_input_is_one_line_exit_2_and_writes_nothing() {
    let d = dir("bad");
    std::fs::create_dir_all(&d).unwrap();
    let file = d.join("a-file");
    std::fs::write(&file, b"x").unwrap();
    let missing_parent = d.join("no").join("such").join("dir");
    let cases: Vec<Vec<String>> = vec![
        vec!["report".into(), "thesis".into(), "--quick".into(), "--out".into(), missing_parent.display().to_string()],
        vec!["report".into(), "accuracy".into(), "--out".into(), file.display().to_string()],
        vec!["report".into(), "stability".into(), "--quick".into()],
        vec!["report".into(), "silo".into(), "--out".into(), file.display().to_string()],
        vec!["report".into(), "silo".into(), "--orifices".into(), "4,1".into(), "--out".into(), d.join("no").display().to_string()],
        vec!["report".into(), "silo".into(), "--orifices".into(), "NaN".into(), "--out".into(), d.join("no").display().to_string()],
        vec!["report".into(), "nonsense".into(), "--out".into(), d.display().to_string()],
        vec!["bench".into(), "--size".into(), "0".into()],
        vec!["bench".into(), "--size".into(), "64".into(), "--json".into(), missing_parent.join("b.json").display().to_string()],
    ];
    for args in cases {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = loam(&a);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{a:?}: {err}");
        assert_eq!(err.trim_end().lines().filter(|l| l.starts_with("error:")).count(), 1, "{a:?}: {err}");
        assert!(!err.contains("panicked"), "{a:?}: {err}");
    }
    assert!(!d.join("no").exists(), "nothing was created");
    assert_eq!(std::fs::read(&file).unwrap(), b"x");
}
