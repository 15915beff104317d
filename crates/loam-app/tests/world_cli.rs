//! World files and time series from the command line: `--out-world` then `--world` goes on with
//! the same bits, bad world files are refused in one line without writing anything, and
//! `--every N --out-vtk DIR` writes a ParaView time series that an independent reader (VTK's
//! own, from Python) reads back equal to the `.npy` outputs.

mod common;

use common::skip::gpu_or_skip;
use common::{loam, one_line_error};
use std::path::{Path, PathBuf};
use std::process::Output;

fn dir(name: &str) -> PathBuf {
    common::dir("world", name)
}

/// A small scene with all a world file holds: rock, sand, a body moving through it, a source
/// and a sink.
const SCENE: &str = r#"
name = "busy"
size = [20, 16, 18]
steps = 100
[params]
model = "sand"
[[shape]]
kind = "box"
material = "rock"
min = [0, 0, 0]
max = [19, 0, 17]
[[shape]]
kind = "box"
min = [0, 1, 0]
max = [19, 4, 17]
[[shape]]
kind = "sphere"
centre = [10, 9, 9]
radius = 3
[[source]]
kind = "sphere"
centre = [5, 13, 13]
radius = 1.5
rate = 20
[[sink]]
min = [17, 1, 0]
max = [19, 3, 3]
[[body]]
kind = "sphere"
centre = [5, 6, 5]
radius = 2
velocity = [4, 0, 3]
"#;

fn ok(out: Output) -> Output {
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    out
}

fn simulate(args: &[&str]) -> Output {
    ok(loam().arg("simulate").args(args).output().unwrap())
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn a_world_saved_halfway_and_loaded_goes_on_with_the_same_bits() {
    let d = dir("halfway");
    let scene = d.join("busy.toml");
    std::fs::write(&scene, SCENE).unwrap();
    let backends: &[&str] = if gpu_or_skip(Some("the gpu backend, ran the cpu one")) { &["cpu", "gpu"] } else { &["cpu"] };
    let mut finals = Vec::new();
    for &b in backends {
        let (half, straight_d, straight_v, resumed_d, resumed_v, last) =
            (d.join(format!("half-{b}.loam")), d.join(format!("sd-{b}.npy")), d.join(format!("sv-{b}.npy")), d.join(format!("rd-{b}.npy")), d.join(format!("rv-{b}.npy")), d.join(format!("last-{b}.loam")));
        simulate(&["--scene", s(&scene), "--steps", "100", "--backend", b, "--out-density", s(&straight_d), "--out-velocity", s(&straight_v), "--out-world", s(&last)]);
        simulate(&["--scene", s(&scene), "--steps", "50", "--backend", b, "--out-world", s(&half)]);
        let out = simulate(&["--world", s(&half), "--steps", "50", "--backend", b, "--out-density", s(&resumed_d), "--out-velocity", s(&resumed_v)]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("from step 50"), "{err}");
        assert_eq!(std::fs::read(&straight_d).unwrap(), std::fs::read(&resumed_d).unwrap(), "{b}: density");
        assert_eq!(std::fs::read(&straight_v).unwrap(), std::fs::read(&resumed_v).unwrap(), "{b}: velocity");
        finals.push(std::fs::read(&last).unwrap());
    }
    if let [cpu, gpu] = &finals[..] {
        // Same world, same bytes: only the header's text could differ, and it does not.
        assert_eq!(cpu, gpu, "the GPU's world file is the CPU's");
    }
    let world = loam_core::WorldFile::read(&d.join("last-cpu.loam")).unwrap();
    assert_eq!((world.steps, world.bodies.len(), world.exchange.sources.len(), world.exchange.sinks.len()), (100, 1, 1, 1));
    assert!(world.exchanged.poured > 0 && world.state.solid().count() == 20 * 18);
}

#[test]
fn bad_world_files_are_refused_in_one_line_and_nothing_is_written() {
    let d = dir("bad");
    let good = d.join("good.loam");
    simulate(&["--scene", "blob", "--steps", "1", "--backend", "cpu", "--out-world", s(&good)]);
    let bytes = std::fs::read(&good).unwrap();
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("text.loam", b"hello, not a world".to_vec(), "not a Loam world file"),
        ("short.loam", bytes[..bytes.len() / 2].to_vec(), "truncated"),
        ("newer.loam", [&bytes[..8], &7u32.to_le_bytes()[..], &bytes[12..]].concat(), "version 7"),
        ("damaged.loam", { let mut b = bytes.clone(); let i = b.len() - 9; b[i] ^= 1; b }, "checksum"),
    ];
    let out_d = d.join("out.npy");
    for (name, contents, says) in cases {
        let p = d.join(name);
        std::fs::write(&p, contents).unwrap();
        let out = loam().args(["simulate", "--world", s(&p), "--backend", "cpu", "--out-density", s(&out_d)]).output().unwrap();
        one_line_error(&out, says);
        assert!(!out_d.exists(), "{name}: nothing written");
    }
    let out = loam().args(["simulate", "--world", s(&d.join("missing.loam")), "--backend", "cpu"]).output().unwrap();
    one_line_error(&out, "missing.loam");
    let out = loam().args(["simulate", "--world", s(&good), "--scene", "drop"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "--world and --scene together are refused");
}

/// Reads every file the `.pvd` lists with VTK's XML reader and checks it against the numbered
/// `.npy` of the same step (density, velocity, rock); prints the steps it read.
const READER: &str = r#"
import sys, os
import xml.etree.ElementTree as ET
import numpy as np
import vtk
from vtk.util.numpy_support import vtk_to_numpy
vtk_dir, npy_base = sys.argv[1], sys.argv[2]
steps = []
for ds in ET.parse(os.path.join(vtk_dir, "loam.pvd")).getroot().iter("DataSet"):
    r = vtk.vtkXMLImageDataReader()
    r.SetFileName(os.path.join(vtk_dir, ds.get("file")))
    r.Update()
    img = r.GetOutput()
    nx, ny, nz = img.GetDimensions()
    assert img.GetSpacing() == (1.0, 1.0, 1.0) and img.GetOrigin() == (0.5, 0.5, 0.5), (img.GetSpacing(), img.GetOrigin())
    pd = img.GetPointData()
    # VTK's points run x fastest: as (Z, Y, X) C order, transposed to the .npy's (X, Y, Z).
    dens = vtk_to_numpy(pd.GetArray("density")).reshape(nz, ny, nx).transpose(2, 1, 0)
    vel = vtk_to_numpy(pd.GetArray("velocity")).reshape(nz, ny, nx, 3).transpose(2, 1, 0, 3)
    rock = vtk_to_numpy(pd.GetArray("rock")).reshape(nz, ny, nx).transpose(2, 1, 0)
    step = int(ds.get("file").split(".")[1])
    want_d = np.load(f"{npy_base}/d.{step:06d}.npy")
    want_v = np.load(f"{npy_base}/v.{step:06d}.npy")
    want_r = np.load(f"{npy_base}/r.{step:06d}.npy")
    assert dens.shape == want_d.shape, (dens.shape, want_d.shape)
    assert np.array_equal(dens, want_d), f"density at step {step}"
    assert np.array_equal(vel, want_v), f"velocity at step {step}"
    assert np.array_equal(rock, want_r), f"rock at step {step}"
    assert float(ds.get("timestep")) > 0 or step == 0
    steps.append(step)
print(" ".join(map(str, steps)))
"#;

#[test]
fn every_n_steps_writes_a_time_series_that_vtk_reads_back_equal_to_the_npy_outputs() {
    let d = dir("series");
    let vtk_dir = d.join("vtk");
    let (dp, vp, rp) = (d.join("d.npy"), d.join("v.npy"), d.join("r.npy"));
    simulate(&["--scene", "hourglass", "--steps", "25", "--every", "10", "--backend", "cpu", "--out-vtk", s(&vtk_dir), "--out-density", s(&dp), "--out-velocity", s(&vp), "--out-solid", s(&rp)]);
    for step in [0, 10, 20, 25] {
        for base in ["d", "v", "r"] {
            assert!(d.join(format!("{base}.{step:06}.npy")).is_file(), "{base} at {step}");
        }
        assert!(vtk_dir.join(format!("loam.{step:06}.vti")).is_file(), "vti at {step}");
    }
    assert_eq!(std::fs::read(&dp).unwrap(), std::fs::read(d.join("d.000025.npy")).unwrap(), "the plain name holds the last");
    let script = d.join("read.py");
    std::fs::write(&script, READER).unwrap();
    // Debian's python3-vtk9 (installed by .ci/run) is for the system's Python.
    let python = ["/usr/bin/python3", "python3"].into_iter().find(|p| std::process::Command::new(p).args(["-c", "import vtk, numpy"]).output().is_ok_and(|o| o.status.success()));
    let Some(python) = python else {
        common::skip::skipped("no Python with the vtk and numpy packages (apt install python3-vtk9 python3-numpy)");
        return;
    };
    let out = std::process::Command::new(python).arg(&script).arg(&vtk_dir).arg(&d).output().unwrap();
    assert!(out.status.success(), "the VTK reader: {}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(String::from_utf8_lossy(&out.stdout).trim(), "0 10 20 25");
}

#[test]
fn the_vtk_folder_and_every_are_checked_before_any_work() {
    let d = dir("checks");
    let file = d.join("a-file");
    std::fs::write(&file, b"x").unwrap();
    one_line_error(&loam().args(["simulate", "--scene", "blob", "--backend", "cpu", "--out-vtk", s(&file)]).output().unwrap(), "is a file");
    one_line_error(&loam().args(["simulate", "--scene", "blob", "--backend", "cpu", "--out-vtk", s(&d.join("no/such/dir"))]).output().unwrap(), "does not exist");
    let out = loam().args(["simulate", "--scene", "blob", "--backend", "cpu", "--every", "0"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}
