//! VTK output for ParaView and other volume tools: one ImageData file (`.vti`, XML with the
//! fields appended raw) per output step, and a `.pvd` collection that lists them with their
//! simulated time, so that ParaView opens a run as a time series.
//!
//! Point data at the voxel centres (origin 0.5, spacing one voxel, y up, x fastest as in the
//! state): `density` (Float32, fraction of capacity), `velocity` (Float32 × 3, voxels per
//! second) and `rock` (UInt8, 1 where rock).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use loam_core::State;

use crate::error::{AppError, AppResult};

/// Makes `dir` (its parent must exist) and returns it; fails in one line on a file there.
pub fn prepare_dir(dir: &Path) -> AppResult<PathBuf> {
    if dir.is_file() {
        return Err(AppError::input(format!("--out-vtk: {} is a file, not a folder", dir.display())));
    }
    let parent = dir.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if !parent.is_dir() {
        return Err(AppError::input(format!("--out-vtk: folder {} does not exist", parent.display())));
    }
    std::fs::create_dir_all(dir).map_err(|source| AppError::Write { path: dir.into(), source })?;
    Ok(dir.to_path_buf())
}

/// The `.vti` file of `state`.
pub fn image_data(state: &State) -> Vec<u8> {
    let [x, y, z] = state.size();
    let extent = format!("0 {} 0 {} 0 {}", x - 1, y - 1, z - 1);
    let density: Vec<u8> = state.densities().iter().flat_map(|d| d.to_le_bytes()).collect();
    let velocity: Vec<u8> = state.velocities().iter().flat_map(|v| v.iter().flat_map(|c| c.to_le_bytes())).collect();
    let rock: Vec<u8> = state.solid().flags().into_iter().map(u8::from).collect();
    let arrays = [("density", "Float32", 1, density), ("velocity", "Float32", 3, velocity), ("rock", "UInt8", 1, rock)];
    let mut xml = String::new();
    xml.push_str("<?xml version=\"1.0\"?>\n");
    xml.push_str("<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n");
    let _ = writeln!(xml, "  <ImageData WholeExtent=\"{extent}\" Origin=\"0.5 0.5 0.5\" Spacing=\"1 1 1\">");
    let _ = writeln!(xml, "    <Piece Extent=\"{extent}\">");
    xml.push_str("      <PointData Scalars=\"density\" Vectors=\"velocity\">\n");
    let mut offset = 0usize;
    for (name, kind, components, bytes) in &arrays {
        let _ = writeln!(xml, "        <DataArray type=\"{kind}\" Name=\"{name}\" NumberOfComponents=\"{components}\" format=\"appended\" offset=\"{offset}\"/>");
        offset += 8 + bytes.len();
    }
    xml.push_str("      </PointData>\n      <CellData/>\n    </Piece>\n  </ImageData>\n  <AppendedData encoding=\"raw\">\n   _");
    let mut out = xml.into_bytes();
    for (_, _, _, bytes) in &arrays {
        out.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
        out.extend_from_slice(bytes);
    }
    out.extend_from_slice(b"\n  </AppendedData>\n</VTKFile>\n");
    out
}

/// The `.pvd` collection of `series`: (step, simulated seconds, file name beside it).
pub fn collection(series: &[(u64, f64, String)]) -> Vec<u8> {
    let mut xml = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n  <Collection>\n");
    for (_, t, file) in series {
        let _ = writeln!(xml, "    <DataSet timestep=\"{t}\" group=\"\" part=\"0\" file=\"{file}\"/>");
    }
    xml.push_str("  </Collection>\n</VTKFile>\n");
    xml.into_bytes()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn image_data_declares_its_arrays_where_their_bytes_lie() {
        let mut s = State::new([3, 2, 2]).unwrap();
        s.add_box([0.0, 0.0, 0.0], [2.0, 0.0, 1.0], 0.5).unwrap();
        let bytes = image_data(&s);
        let text = String::from_utf8_lossy(&bytes);
        assert!(text.contains("WholeExtent=\"0 2 0 1 0 1\""), "{text}");
        let marker = b"encoding=\"raw\">\n   _";
        let start = bytes.windows(marker.len()).position(|w| w == marker).unwrap() + marker.len();
        let n = u64::from_le_bytes(bytes[start..start + 8].try_into().unwrap());
        assert_eq!(n, 12 * 4);
        let first = f32::from_le_bytes(bytes[start + 8..start + 12].try_into().unwrap());
        assert_eq!(first, 0.5);
        assert!(text.contains("offset=\"56\""), "velocity follows the 8-byte count and 48 bytes of density");
        let pvd = String::from_utf8(collection(&[(0, 0.0, "a.vti".into()), (10, 0.25, "b.vti".into())])).unwrap();
        assert!(pvd.contains("timestep=\"0.25\"") && pvd.contains("file=\"b.vti\""), "{pvd}");
    }
}
