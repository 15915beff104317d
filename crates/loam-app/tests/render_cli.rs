//! `loam render` as a user runs it: a PNG of the asked size showing sand where the soil
//! projects, sky elsewhere, colour rising with altitude; one clear line for bad input.

mod common;

use common::skip::gpu_or_skip;
use common::{loam, one_line_error};
use std::path::{Path, PathBuf};

use loam_render::{Frame, OrbitCamera};

fn dir(name: &str) -> PathBuf {
    common::dir("render", name)
}

struct Image {
    width: u32,
    height: u32,
    rgba: Vec<u8>,
}

impl Image {
    fn read(path: &Path) -> Self {
        let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
        let mut reader = decoder.read_info().unwrap();
        let mut rgba = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut rgba).unwrap();
        assert_eq!((info.color_type, info.bit_depth), (png::ColorType::Rgba, png::BitDepth::Eight));
        rgba.truncate(info.buffer_size());
        Self { width: info.width, height: info.height, rgba }
    }

    fn at(&self, x: u32, y: u32) -> [f32; 3] {
        let i = ((y * self.width + x) * 4) as usize;
        [self.rgba[i] as f32, self.rgba[i + 1] as f32, self.rgba[i + 2] as f32]
    }
}

/// Sand: warm, red above green above blue by a clear margin.
fn is_sand(c: [f32; 3]) -> bool {
    c[0] > c[1] + 8.0 && c[1] > c[2] + 8.0
}

/// Sky: blue above red, and bright.
fn is_sky(c: [f32; 3]) -> bool {
    c[2] > c[0] + 10.0 && c[2] > 120.0
}

fn luma(c: [f32; 3]) -> f32 {
    0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
}

/// Where the renderer puts world point `p` on a `w` x `h` frame, in pixels (y down).
fn project(frame: &Frame, w: u32, h: u32, p: glam::Vec3) -> (u32, u32) {
    let ndc = loam_render::view_proj(frame, w, h).project_point3(p);
    (((ndc.x + 1.0) * 0.5 * w as f32) as u32, ((1.0 - ndc.y) * 0.5 * h as f32) as u32)
}

#[test]
fn a_sand_column_renders_sand_over_sky_with_colour_rising_with_altitude() {
    if !gpu_or_skip(None) {
        return;
    }
    let d = dir("column");
    let scene = d.join("column.toml");
    // A 8 x 32 x 8 column of sand in a 24 x 40 x 24 grid, seen almost from the side.
    std::fs::write(
        &scene,
        "size = [24, 40, 24]\nsteps = 0\n[[shape]]\nkind = \"box\"\nmin = [8, 0, 8]\nmax = [15, 31, 15]\n",
    )
    .unwrap();
    let out_png = d.join("frame.png");
    let (w, h) = (320u32, 240u32);
    let out = loam()
        .args(["render", "--scene", scene.to_str().unwrap(), "--out", out_png.to_str().unwrap()])
        .args(["--size", "320x240", "--yaw", "0", "--pitch", "8", "--distance", "90"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let img = Image::read(&out_png);
    assert_eq!((img.width, img.height), (w, h));

    // Top corners: sky.
    for (x, y) in [(2, 2), (w - 3, 2)] {
        assert!(is_sky(img.at(x, y)), "pixel ({x}, {y}) = {:?} is not sky", img.at(x, y));
    }
    // Where the column's front face projects (z = 15.5), the picture is sand; beside it, not.
    let mut cam = OrbitCamera::framing([24, 40, 24]);
    cam.yaw = 0.0;
    cam.pitch = 8f32.to_radians();
    cam.distance = 90.0;
    let frame = Frame::new([24, 40, 24], cam);
    let (cx, low_y) = project(&frame, w, h, glam::Vec3::new(11.5, 2.0, 15.5));
    let (_, high_y) = project(&frame, w, h, glam::Vec3::new(11.5, 29.0, 15.5));
    assert!(low_y > high_y + 40, "column spans rows {high_y}..{low_y}");
    let (left_x, _) = project(&frame, w, h, glam::Vec3::new(2.0, 29.0, 15.5));
    assert!(!is_sand(img.at(left_x, high_y)), "beside the column at ({left_x}, {high_y}): {:?}", img.at(left_x, high_y));
    assert!(is_sky(img.at(left_x, high_y.saturating_sub(30))), "sky above the ground beside the column");

    // Down the scanline through the column's middle: all sand, and brightness rising with
    // altitude (the face's normal is constant, so only the altitude ramp changes the colour).
    let column: Vec<f32> = (high_y..=low_y)
        .map(|y| {
            let c = img.at(cx, y);
            assert!(is_sand(c), "pixel ({cx}, {y}) = {c:?} on the column is not sand");
            luma(c)
        })
        .collect();
    let (top, bottom) = (column[0], column[column.len() - 1]);
    assert!(top > bottom + 60.0, "top {top} should be much brighter than bottom {bottom}");
    // Monotone from bottom (last) to top (first), allowing one grey level of rounding.
    for pair in column.windows(2) {
        assert!(pair[0] + 1.5 >= pair[1], "brightness falls with altitude: {column:?}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_simulated_scene_and_a_density_file_render() {
    if !gpu_or_skip(None) {
        return;
    }
    let d = dir("drop");
    let out_png = d.join("drop.png");
    let out = loam()
        .args(["render", "--scene", "drop", "--steps", "5", "--out", out_png.to_str().unwrap(), "--size", "200x150"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let img = Image::read(&out_png);
    assert_eq!((img.width, img.height), (200, 150));
    // The default framing looks at the middle of the domain: the ball is there.
    let frame = Frame::new([48, 48, 48], OrbitCamera::framing([48, 48, 48]));
    let (bx, by) = project(&frame, 200, 150, glam::Vec3::new(23.5, 29.0, 23.5));
    assert!(is_sand(img.at(bx, by)), "ball at ({bx}, {by}) = {:?}", img.at(bx, by));
    assert!(is_sky(img.at(2, 2)) && is_sky(img.at(197, 2)));

    // A density .npy (X, Y, Z) with a slab: sand below, sky above.
    let (x, y, z) = (16usize, 12usize, 16usize);
    let mut density = vec![0f32; x * y * z];
    for i in 0..x {
        for k in 0..z {
            for j in 0..4 {
                density[(i * y + j) * z + k] = 1.0;
            }
        }
    }
    let npy = d.join("slab.npy");
    std::fs::write(&npy, loam_core::npy::encode_npy(&[x, y, z], &density)).unwrap();
    let out_png = d.join("slab.png");
    let out = loam()
        .args(["render", "--density", npy.to_str().unwrap(), "--steps", "0", "--out", out_png.to_str().unwrap()])
        .args(["--size", "160x100", "--pitch", "60"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let img = Image::read(&out_png);
    assert_eq!((img.width, img.height), (160, 100));
    let frame = Frame::new([16, 12, 16], {
        let mut c = OrbitCamera::framing([16, 12, 16]);
        c.pitch = 60f32.to_radians();
        c
    });
    let (sx, sy) = project(&frame, 160, 100, glam::Vec3::new(7.5, 3.5, 7.5));
    assert!(is_sand(img.at(sx, sy)), "slab top at ({sx}, {sy}) = {:?}", img.at(sx, sy));

    // A density without --steps is drawn as given: a slab floating at y = 8..12 stays there
    // (100 steps would have dropped it to the floor).
    let mut floating = vec![0f32; x * y * z];
    for i in 0..x {
        for k in 0..z {
            for j in 8..12 {
                floating[(i * y + j) * z + k] = 1.0;
            }
        }
    }
    let npy = d.join("floating.npy");
    std::fs::write(&npy, loam_core::npy::encode_npy(&[x, y, z], &floating)).unwrap();
    let out_png = d.join("floating.png");
    let out = loam()
        .args(["render", "--density", npy.to_str().unwrap(), "--out", out_png.to_str().unwrap()])
        .args(["--size", "160x100", "--pitch", "60"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("loam: 0 steps"), "no steps simulated: {err}");
    let img = Image::read(&out_png);
    let (fx, fy) = project(&frame, 160, 100, glam::Vec3::new(7.5, 11.5, 7.5));
    assert!(is_sand(img.at(fx, fy)), "floating slab top at ({fx}, {fy}) = {:?}", img.at(fx, fy));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn bad_input_exits_2_with_one_line_and_no_output() {
    let d = dir("bad");
    let out_png = d.join("never.png");
    let o = out_png.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["render", "--scene", "drop"], "--out"),
        (vec!["render", "--out", o], "--density IN.npy, --scene NAME|FILE or --world"),
        (vec!["render", "--scene", "no-such-scene", "--out", o], "no-such-scene"),
        (vec!["render", "--density", "/nonexistent/x.npy", "--out", o], "x.npy"),
        (vec!["render", "--scene", "drop", "--out", o, "--size", "0x10"], "--size"),
        (vec!["render", "--scene", "drop", "--out", o, "--size", "wide"], "--size"),
        (vec!["render", "--scene", "drop", "--out", o, "--pitch", "95"], "--pitch"),
        (vec!["render", "--scene", "drop", "--out", o, "--distance", "-3"], "--distance"),
        (vec!["render", "--scene", "drop", "--out", o, "--iso", "nan"], "--iso"),
        (vec!["render", "--scene", "drop", "--out", "/nonexistent/dir/f.png"], "does not exist"),
        (vec!["render", "--scene", "drop", "--density", "a.npy", "--out", o], "cannot be used with"),
    ];
    for (args, expect) in cases {
        let out = loam().args(&args).output().unwrap();
        one_line_error(&out, expect);
        assert!(!out_png.exists(), "{args:?} left an output");
    }
    let leftovers: Vec<_> = std::fs::read_dir(&d).unwrap().collect();
    assert!(leftovers.is_empty(), "partial files: {leftovers:?}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn the_sandbox_without_a_display_points_to_loam_render_in_one_line() {
    let out = loam().env_remove("DISPLAY").env_remove("WAYLAND_DISPLAY").output().unwrap();
    assert_eq!(out.status.code(), Some(1), "stderr: {}", String::from_utf8_lossy(&out.stderr));
    let err = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = err.lines().filter(|l| !l.contains("XDG_RUNTIME_DIR") && !l.contains("wgpu_hal")).collect();
    assert_eq!(lines.len(), 1, "one line: {err}");
    assert!(lines[0].starts_with("error: ") && lines[0].contains("loam render"), "{}", lines[0]);
    assert!(!err.contains("panicked"), "{err}");
}
