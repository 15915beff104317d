//! Bad input, fuzzed (`proptest`, a fixed case budget): the `.npy` reader and the scene parser
//! get arbitrary and mutated bytes, headers and sizes that lie, and must answer with an error or
//! a valid state, never a panic. An allocation the size of a lie would abort the process (the
//! lies here run to petabytes) or show as an array longer than the bytes that hold it, which
//! the checks below rule out. (A counting allocator would need `unsafe`, which the workspace
//! forbids.)

use std::path::Path;

use loam_core::npy::{density_from_npy, encode_npy, parse_npy, velocity_from_npy};
use loam_core::State;
use proptest::prelude::*;

use crate::scene::parse;

fn config() -> ProptestConfig {
    ProptestConfig { cases: 384, failure_persistence: None, ..ProptestConfig::default() }
}

/// What the app does with a `.npy` density, checked: an array never holds more values than
/// the bytes it came from.
fn check_npy(bytes: &[u8]) {
    let p = Path::new("fuzz.npy");
    let Ok(a) = parse_npy(p, bytes) else { return };
    let count: usize = a.shape.iter().product();
    assert_eq!(a.data.len(), count, "data matches the shape");
    // A value takes at least a byte (bool and uint8 arrays, for rock; four or eight for floats).
    assert!(a.data.len() <= bytes.len(), "{} values from {} bytes", a.data.len(), bytes.len());
    if let Ok((size, density)) = density_from_npy(p, &a) {
        assert_eq!(density.len(), count);
        if let Ok(state) = State::from_densities(size, &density) {
            assert_eq!(state.mass.len(), count);
        }
        let _ = velocity_from_npy(p, &a, size);
    }
}

/// A `.npy` header with the given fields, then `data` bytes.
fn npy_with(version: u8, descr: &str, fortran: &str, shape: &str, data: &[u8]) -> Vec<u8> {
    let header = format!("{{'descr': '{descr}', 'fortran_order': {fortran}, 'shape': {shape}, }}\n");
    let mut b = b"\x93NUMPY".to_vec();
    b.extend_from_slice(&[version, 0]);
    if version == 1 {
        b.extend_from_slice(&(header.len() as u16).to_le_bytes());
    } else {
        b.extend_from_slice(&(header.len() as u32).to_le_bytes());
    }
    b.extend_from_slice(header.as_bytes());
    b.extend_from_slice(data);
    b
}

/// Dimensions that mostly lie: small, zero, and far beyond any file.
fn dim() -> impl Strategy<Value = String> {
    prop_oneof![
        (0u64..6).prop_map(|d| d.to_string()),
        Just("100000".to_string()),
        Just((1u64 << 40).to_string()),
        Just(u64::MAX.to_string()),
        Just("18446744073709551616".to_string()),
        Just("-3".to_string()),
        "[0-9a-z ]{0,4}",
    ]
}

/// Edits (position, byte, kind) applied to a valid file or text.
fn edits() -> impl Strategy<Value = Vec<(usize, u8, u8)>> {
    prop::collection::vec((any::<usize>(), any::<u8>(), 0u8..3), 1..5)
}

fn mutate(mut b: Vec<u8>, edits: &[(usize, u8, u8)]) -> Vec<u8> {
    for &(at, byte, kind) in edits {
        let i = at % (b.len() + 1);
        match kind {
            0 if i < b.len() => b[i] = byte,
            1 => b.insert(i, byte),
            _ => b.truncate(i),
        }
    }
    b
}

/// A scene that uses every field, on a small grid, to mutate.
const SCENE: &str = "name = \"f\"\nsize = [12, 10, 12]\nsteps = 3\n[params]\ndt = 0.02\ngravity = 9.81\nk = 2\nheuristic = \"2,1\"\npasses = 4\nwind = [1.0, 0.0, 0.0]\n[[shape]]\nkind = \"sphere\"\ncentre = [6, 6, 6]\nradius = 3\nvelocity = [0.0, 1.0, 0.0]\n[[shape]]\nkind = \"box\"\nmin = [0, 0, 0]\nmax = [11, 1, 11]\ndensity = 0.5\n[[shape]]\nkind = \"height_field\"\nbase = 2.0\namplitude = 1.0\nwavelength = 3.0\n";

/// What a parsed scene must be: within the voxel cap, valid parameters, soil within capacity.
fn check_scene(text: &str) {
    let Ok(s) = parse("fuzz", text) else { return };
    let n: u64 = s.state.size().iter().map(|&d| d as u64).product();
    // Loam's own voxel limit; a grid the host cannot hold is refused before any allocation.
    assert!(n <= 1 << 30);
    assert_eq!(s.state.mass.len() as u64, n);
    s.params.validate().expect("a parsed scene has valid parameters");
}

fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        (-100i64..100).prop_map(|v| v.to_string()),
        any::<f32>().prop_map(|v| format!("{v:?}").replace("NaN", "nan")),
        Just("1e30".to_string()),
        Just("-inf".to_string()),
        Just("4294967296".to_string()),
        Just("\"2,x\"".to_string()),
    ]
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn npy_arbitrary_bytes(bytes in prop::collection::vec(any::<u8>(), 0..256), magic in any::<bool>()) {
        let mut b = if magic { b"\x93NUMPY\x01\x00".to_vec() } else { Vec::new() };
        b.extend_from_slice(&bytes);
        check_npy(&b);
    }

    #[test]
    fn npy_mutated_files(shape in prop::collection::vec(1usize..5, 0..5), edits in edits()) {
        let n: usize = shape.iter().product();
        let valid = encode_npy(&shape, &vec![0.5; n]);
        check_npy(&mutate(valid, &edits));
    }

    #[test]
    fn npy_lying_headers(
        version in prop_oneof![Just(1u8), Just(2), Just(3), any::<u8>()],
        descr in prop_oneof![Just("<f4"), Just("<f8"), Just("=f4"), Just("<i4"), Just(">f4"), Just("|u1"), Just(""), Just("'")],
        fortran in prop_oneof![Just("False"), Just("True"), Just("nope")],
        dims in prop::collection::vec(dim(), 0..5),
        data in prop::collection::vec(any::<u8>(), 0..300),
    ) {
        let shape = format!("({})", dims.join(", "));
        check_npy(&npy_with(version, descr, fortran, &shape, &data));
    }

    #[test]
    fn scene_arbitrary_text(text in "\\PC{0,200}") {
        check_scene(&text);
    }

    #[test]
    fn scene_mutated_text(edits in edits()) {
        let b = mutate(SCENE.as_bytes().to_vec(), &edits);
        check_scene(&String::from_utf8_lossy(&b));
    }

    #[test]
    fn scene_lying_sizes_and_values(
        size in prop::collection::vec(prop_oneof![0u64..20, Just(100_000), Just(1 << 31), Just(u32::MAX as u64), Just(1 << 40)], 3),
        k in number(), passes in number(), dt in number(), radius in number(), centre in number(), heuristic in number(),
    ) {
        let text = format!(
            "size = [{}, {}, {}]\n[params]\nk = {k}\npasses = {passes}\ndt = {dt}\nheuristic = {heuristic}\n[[shape]]\nkind = \"sphere\"\ncentre = [{centre}, 4, 4]\nradius = {radius}\n",
            size[0], size[1], size[2]
        );
        check_scene(&text);
    }
}

#[test]
fn the_lies_are_clean_errors() {
    let p = Path::new("x.npy");
    let e = parse_npy(p, &npy_with(1, "<f4", "False", "(100000, 100000, 100000)", &[0; 16])).unwrap_err().to_string();
    assert!(e.contains("needs"), "{e}");
    let e = parse_npy(p, &npy_with(1, "<f8", "False", &format!("({}, 4)", u64::MAX), &[])).unwrap_err().to_string();
    assert!(e.contains("overflows"), "{e}");
    let e = parse("t", "size = [100000, 100000, 100000]").unwrap_err().to_string();
    assert!(e.contains("exceeds Loam's largest dimension"), "{e}");
}
