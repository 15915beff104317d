//! Host allocations of grid fields: fallible, so that a grid too large for the host is an error
//! naming what it needed, never an abort.

use crate::{Error, Result};

/// `n` copies of `value` in a vector allocated fallibly: a grid too large for the host is an
/// error naming what it needed, never an abort.
pub(crate) fn filled<T: Clone>(n: usize, value: T, what: &'static str) -> Result<Vec<T>> {
    let mut v = Vec::new();
    reserve(&mut v, n, what)?;
    v.resize(n, value);
    Ok(v)
}

fn reserve<T>(v: &mut Vec<T>, n: usize, what: &'static str) -> Result<()> {
    v.try_reserve_exact(n).map_err(|_| Error::HostMemory {
        what,
        bytes: (n as u64).saturating_mul(std::mem::size_of::<T>() as u64),
        available: available_host_memory(),
    })
}

/// Free host memory, or the process's address-space limit when lower (Linux; None elsewhere).
pub(crate) fn available_host_memory() -> Option<u64> {
    let kib_field = |text: &str, key: &str| -> Option<u64> {
        let line = text.lines().find(|l| l.starts_with(key))?;
        line[key.len()..].split_whitespace().next()?.parse::<u64>().ok()
    };
    let free = std::fs::read_to_string("/proc/meminfo").ok().and_then(|t| kib_field(&t, "MemAvailable:")).map(|k| k * 1024);
    let limit = std::fs::read_to_string("/proc/self/limits").ok().and_then(|t| kib_field(&t, "Max address space"));
    match (free, limit) {
        (Some(f), Some(l)) => Some(f.min(l)),
        (f, l) => f.or(l),
    }
}

pub(crate) fn voxel_count(size: [u32; 3]) -> usize {
    size.iter().map(|&d| d as usize).product()
}
