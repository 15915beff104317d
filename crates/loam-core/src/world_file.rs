//! The world file (`.loam`): one file that holds a whole world — the state (mass and velocity
//! exactly, in their fixed-point units), the rock, the bodies, the sources and sinks with what
//! they moved so far, the parameters and the step count — so that a world saved after 50 steps
//! and loaded again runs the same bits as one that never stopped.
//!
//! Layout (all integers little-endian):
//!
//! | bytes | what |
//! |---|---|
//! | 8 | magic `LOAMWRLD` |
//! | 4 | format version ([`WORLD_FILE_VERSION`]) |
//! | 4 | length H of the header |
//! | H | the header: UTF-8 JSON (size, steps, parameters, bodies, sources, sinks, counters, total mass) |
//! | 8 | length P of the fields |
//! | P | the fields, zlib-compressed: mass (u32 × N), velocity (i32 × 4 × N), rock (one bit a voxel, N / 8 bytes rounded up), x fastest |
//! | 4 | CRC-32 of every byte before it |
//!
//! The header is plain text so that `head -c 1200 world.loam` shows what a file holds. Reading
//! refuses, in one line, a file that is not a world, one of another version, one that is
//! truncated or damaged (its CRC), and one whose contents a world would refuse.

use std::io::{Read as _, Write as _};

mod header;

use header::Header;

use crate::body::Body;
use crate::exchange::{Exchange, Exchanged};
use crate::{Error, Result, SimParams, Solid, State};

/// The first bytes of every world file.
pub const WORLD_FILE_MAGIC: &[u8; 8] = b"LOAMWRLD";
/// The format version this Loam writes and reads.
pub const WORLD_FILE_VERSION: u32 = 1;
/// The extension world files take.
pub const WORLD_FILE_EXTENSION: &str = "loam";
/// Most sources and sinks a world file holds (each is checked against the whole grid on loading).
pub const MAX_EXCHANGES: usize = 4096;
/// Largest poured or drained count a world file holds: room to count on for 2^62 units.
pub(crate) const MAX_COUNTED: u64 = 1 << 62;

/// Everything a world file holds.
#[derive(Clone, Debug, PartialEq)]
pub struct WorldFile {
    /// Mass, velocity and rock.
    pub state: State,
    /// The parameters of its steps.
    pub params: SimParams,
    /// Steps taken so far.
    pub steps: u64,
    /// The bodies, as the next step will place them.
    pub bodies: Vec<Body>,
    /// Its sources and sinks.
    pub exchange: Exchange,
    /// What the sources poured and the sinks drained so far.
    pub exchanged: Exchanged,
}

/// How compressed the fields are: fast (an undo snapshot of 64³ takes milliseconds) and, on sand
/// worlds, already small (most voxels are empty or full and at rest).
const COMPRESSION: u32 = 1;

impl WorldFile {
    /// The file's bytes.
    pub fn to_bytes(&self) -> Vec<u8> {
        let header = Header::of(self);
        let header = serde_json::to_vec_pretty(&header).expect("a header always serialises");
        let n = self.state.len();
        let mut fields = Vec::with_capacity(n * 20 + n.div_ceil(8));
        fields.extend(self.state.mass.iter().flat_map(|m| m.to_le_bytes()));
        fields.extend(self.state.velocity.iter().flat_map(|v| v.iter().flat_map(|c| c.to_le_bytes())));
        let mut bits = vec![0u8; n.div_ceil(8)];
        if !self.state.solid().is_empty() {
            for (i, b) in bits.iter_mut().enumerate() {
                *b = (0..8).filter(|k| self.state.solid().contains(i * 8 + k)).fold(0, |a, k| a | 1 << k);
            }
        }
        fields.extend(bits);
        let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::new(COMPRESSION));
        z.write_all(&fields).expect("writing to memory cannot fail");
        let fields = z.finish().expect("writing to memory cannot fail");
        let mut out = Vec::with_capacity(24 + header.len() + fields.len());
        out.extend_from_slice(WORLD_FILE_MAGIC);
        out.extend_from_slice(&WORLD_FILE_VERSION.to_le_bytes());
        out.extend_from_slice(&(header.len() as u32).to_le_bytes());
        out.extend_from_slice(&header);
        out.extend_from_slice(&(fields.len() as u64).to_le_bytes());
        out.extend_from_slice(&fields);
        let crc = crc32fast::hash(&out);
        out.extend_from_slice(&crc.to_le_bytes());
        out
    }

    /// A world from a file's bytes. Fails, in one line, on anything but a whole world file of
    /// this version whose contents a world accepts.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self> {
        let bad = |m: String| Error::WorldFile(m);
        if bytes.len() < 8 || &bytes[..8] != WORLD_FILE_MAGIC {
            return Err(bad("not a Loam world file (it does not start with LOAMWRLD)".into()));
        }
        let mut at: usize = 8;
        let mut take = |len: usize, what: &str| -> Result<&[u8]> {
            let end = at.checked_add(len).filter(|&e| e <= bytes.len()).ok_or_else(|| bad(format!("truncated: it ends inside its {what} ({} bytes)", bytes.len())))?;
            let s = &bytes[at..end];
            at = end;
            Ok(s)
        };
        let version = u32::from_le_bytes(take(4, "version")?.try_into().expect("4 bytes"));
        if version != WORLD_FILE_VERSION {
            return Err(bad(format!("world file version {version}, but this Loam reads version {WORLD_FILE_VERSION} only")));
        }
        let header_len = u32::from_le_bytes(take(4, "header length")?.try_into().expect("4 bytes")) as usize;
        let header = take(header_len, "header")?;
        let fields_len = u64::from_le_bytes(take(8, "fields length")?.try_into().expect("8 bytes"));
        let fields = take(usize::try_from(fields_len).unwrap_or(usize::MAX), "fields")?;
        let crc = u32::from_le_bytes(take(4, "checksum")?.try_into().expect("4 bytes"));
        if at != bytes.len() {
            return Err(bad(format!("{} bytes after its end", bytes.len() - at)));
        }
        if crc32fast::hash(&bytes[..at - 4]) != crc {
            return Err(bad("damaged: its checksum does not match its contents".into()));
        }
        let header: Header = serde_json::from_slice(header).map_err(|e| bad(format!("its header is not valid: {e}")))?;
        crate::state::check_size(header.size)?;
        if header.exchanges() > MAX_EXCHANGES {
            return Err(bad(format!("{} sources and sinks: a world file holds at most {MAX_EXCHANGES}", header.exchanges())));
        }
        let n = crate::state::voxel_count(header.size);
        let expected = n as u64 * 20 + n.div_ceil(8) as u64;
        // The fields and the state made of them are held together for a moment: refused before
        // inflating when the host cannot hold both (a small file can inflate a thousandfold).
        if let Some(available) = crate::memory::available_host_memory().filter(|&a| 2 * expected > a) {
            return Err(Error::HostMemory { what: "the world file's grid", bytes: 2 * expected, available: Some(available) });
        }
        let mut raw = Vec::new();
        raw.try_reserve_exact(expected as usize).map_err(|_| Error::HostMemory { what: "the world file's fields", bytes: expected, available: None })?;
        flate2::read::ZlibDecoder::new(fields)
            .take(expected + 1)
            .read_to_end(&mut raw)
            .map_err(|e| bad(format!("its fields cannot be decompressed: {e}")))?;
        if raw.len() as u64 != expected {
            return Err(bad(format!("its fields hold {} bytes, but a {:?} grid needs {expected}", raw.len(), header.size)));
        }
        let (mass, rest) = raw.split_at(n * 4);
        let (velocity, bits) = rest.split_at(n * 16);
        let mass: Vec<u32> = mass.chunks_exact(4).map(|c| u32::from_le_bytes(c.try_into().expect("4 bytes"))).collect();
        let velocity: Vec<[i32; 4]> = velocity
            .chunks_exact(16)
            .map(|c| [0, 1, 2, 3].map(|k| i32::from_le_bytes(c[4 * k..4 * k + 4].try_into().expect("4 bytes"))))
            .collect();
        let mut state = State::from_fields(header.size, mass, velocity)?;
        let flags: Vec<bool> = (0..n).map(|i| bits[i / 8] >> (i % 8) & 1 != 0).collect();
        if flags.iter().any(|&f| f) {
            state.set_solid(Solid::from_flags(header.size, &flags)?)?;
        }
        if state.total_mass() != header.mass_units {
            return Err(bad(format!("its fields hold {} mass units, but its header says {}", state.total_mass(), header.mass_units)));
        }
        let file = header.into_world(state)?;
        file.check()?;
        Ok(file)
    }

    /// Reads a world file.
    pub fn read(path: &std::path::Path) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|source| Error::Io { path: path.into(), action: "read", source })?;
        Self::from_bytes(&bytes).map_err(|e| match e {
            Error::WorldFile(m) => Error::WorldFile(format!("{}: {m}", path.display())),
            e => Error::WorldFile(format!("{}: {e}", path.display())),
        })
    }

    /// Checks what a world would refuse: the parameters, the bodies, the sources and sinks.
    pub fn check(&self) -> Result<()> {
        self.params.validate()?;
        let mut bodies = crate::body::Bodies::default();
        bodies.set(self.state.size(), &self.bodies)?;
        self.exchange.strokes(self.state.size(), self.state.solid(), &self.params)?;
        Ok(())
    }

    /// A CPU world that goes on from this one: its state, parameters, bodies, sources and sinks
    /// with their counters, and its step count.
    pub fn cpu_world(&self) -> Result<crate::CpuWorld> {
        let mut w = crate::CpuWorld::new(self.state.clone(), self.params.clone())?;
        w.resume_exchange(self.exchange.clone(), self.exchanged)?;
        w.set_bodies(&self.bodies)?;
        w.set_steps(self.steps);
        Ok(w)
    }

    /// A GPU world on `device` that goes on from this one (as [`WorldFile::cpu_world`]).
    pub fn gpu_world(&self, device: &wgpu::Device, queue: &wgpu::Queue, pipelines: std::sync::Arc<crate::SimPipelines>) -> Result<crate::World> {
        let mut w = crate::World::new(device, queue, pipelines, &self.state, self.params.clone())?;
        w.resume_exchange(device, self.exchange.clone(), self.exchanged)?;
        w.set_bodies(device, queue, &self.bodies)?;
        w.set_steps(self.steps);
        Ok(w)
    }

    /// The world file of a CPU world as it stands.
    pub fn of_cpu_world(world: &crate::CpuWorld) -> Self {
        Self {
            state: world.state().clone(),
            params: world.params().clone(),
            steps: world.steps(),
            bodies: world.bodies().to_vec(),
            exchange: world.exchange().clone(),
            exchanged: world.exchanged(),
        }
    }

    /// The world file of a GPU world as it stands (reads its state back: waits for the GPU).
    pub fn of_gpu_world(world: &crate::World, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Self> {
        Ok(Self::of_gpu_world_with(world, world.read_state(device, queue)?, world.exchanged(device, queue)?))
    }

    /// The world file of a GPU world whose `state` and `exchanged` the caller read back already
    /// (without blocking, in a browser: [`crate::World::read_state_async`]).
    pub fn of_gpu_world_with(world: &crate::World, state: State, exchanged: Exchanged) -> Self {
        Self {
            state,
            params: world.params().clone(),
            steps: world.steps(),
            bodies: world.bodies().to_vec(),
            exchange: world.exchange().cloned().unwrap_or_default(),
            exchanged,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::BodyShape;
    use crate::exchange::{Sink, Source};
    use crate::{Heuristic, Shape};

    fn world() -> WorldFile {
        let mut state = State::new([12, 10, 9]).unwrap();
        state.add_sphere([6.0, 5.0, 4.0], 3.0, 0.7).unwrap();
        state.add_rock(&Shape::Box { min: [0.0, 0.0, 0.0], max: [11.0, 0.0, 8.0] }).unwrap();
        for (i, v) in state.velocity.iter_mut().enumerate() {
            *v = [i as i32 * 7 - 300, -(i as i32), 3, 0];
        }
        WorldFile {
            state,
            params: SimParams { flow: true, repose: 31.5, wind: [0.5, 0.0, -0.25], heuristics: vec![Heuristic::Spread, Heuristic::PushUp], ..SimParams::default() },
            steps: 1234,
            bodies: vec![Body::new(BodyShape::Capsule { radius: 1.5, half_height: 1.0 }, [3.3, 7.1, 4.9]).moving([0.1, -2.0, 0.3])],
            exchange: Exchange {
                sources: vec![Source { region: Shape::Sphere { centre: [8.0, 8.0, 4.0], radius: 1.5 }, rate: 12.5, velocity: [0.0, -1.0, 0.0] }],
                sinks: vec![Sink { min: [0, 1, 0], max: [1, 2, 1] }],
            },
            exchanged: Exchanged { poured: 987_654_321_012, drained: 42 },
        }
    }

    #[test]
    fn a_world_comes_back_from_its_bytes_bit_for_bit() {
        let w = world();
        let bytes = w.to_bytes();
        assert_eq!(&bytes[..8], WORLD_FILE_MAGIC);
        assert_eq!(WorldFile::from_bytes(&bytes).unwrap(), w);
    }

    #[test]
    fn files_that_are_not_whole_worlds_of_this_version_are_refused_in_one_line() {
        let bytes = world().to_bytes();
        let refuse = |b: &[u8], says: &str| {
            let e = WorldFile::from_bytes(b).unwrap_err().to_string();
            assert!(e.contains(says) && !e.contains('\n'), "{e:?} should say {says:?}");
        };
        refuse(b"P6 not a world", "not a Loam world file");
        refuse(b"", "not a Loam world file");
        let mut other = bytes.clone();
        other[8..12].copy_from_slice(&2u32.to_le_bytes());
        refuse(&other, "version 2");
        for cut in [10, 20, bytes.len() / 2, bytes.len() - 1] {
            refuse(&bytes[..cut], "truncated");
        }
        let mut flipped = bytes.clone();
        let mid = bytes.len() - 10;
        flipped[mid] ^= 0x40;
        refuse(&flipped, "checksum");
        let mut longer = bytes.clone();
        longer.push(0);
        refuse(&longer, "after its end");
    }

    /// The file with its header's text edited (lengths and checksum made right again).
    fn reheader(bytes: &[u8], edit: impl Fn(String) -> String) -> Vec<u8> {
        let len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
        let header = edit(String::from_utf8(bytes[16..16 + len].to_vec()).unwrap());
        let mut out = bytes[..12].to_vec();
        out.extend_from_slice(&(header.len() as u32).to_le_bytes());
        out.extend_from_slice(header.as_bytes());
        out.extend_from_slice(&bytes[16 + len..bytes.len() - 4]);
        let crc = crc32fast::hash(&out);
        out.extend_from_slice(&crc.to_le_bytes());
        out
    }

    #[test]
    fn a_header_that_lies_is_refused_before_anything_is_allocated_for_it() {
        let bytes = world().to_bytes();
        let size = |h: String| h.replacen("\"size\": [\n    12,\n    10,\n    9\n  ]", "\"size\": [1024, 1024, 1024]", 1);
        assert!(reheader(&bytes, size) != bytes);
        let e = WorldFile::from_bytes(&reheader(&bytes, size)).unwrap_err();
        // Either the host cannot hold it (refused before inflating) or it can, and the fields are
        // too short for the grid.
        assert!(matches!(e, Error::HostMemory { .. }) || e.to_string().contains("needs"), "{e}");
        let counted = |h: String| h.replace("\"poured_units\": 987654321012", "\"poured_units\": 18446744073709551615");
        assert!(WorldFile::from_bytes(&reheader(&bytes, counted)).unwrap_err().to_string().contains("beyond"));
        let model = |h: String| h.replace("\"model\": \"sand\"", "\"model\": \"water\"");
        assert!(WorldFile::from_bytes(&reheader(&bytes, model)).unwrap_err().to_string().contains("water"));
        assert_eq!(WorldFile::from_bytes(&reheader(&bytes, |h| h)).unwrap(), world(), "an unedited header reads back");
    }

    #[test]
    fn a_header_a_world_would_refuse_is_refused() {
        let mut w = world();
        w.params.dt = -1.0;
        let e = WorldFile::from_bytes(&w.to_bytes()).unwrap_err().to_string();
        assert!(e.contains("dt"), "{e}");
        let mut w = world();
        w.bodies[0].centre = [100.0, 1.0, 1.0];
        let e = WorldFile::from_bytes(&w.to_bytes()).unwrap_err().to_string();
        assert!(e.contains("outside"), "{e}");
    }
}
