//! What a decoder may spend on one file (`spec/gim.md` §10): checked against the header's sizes before anything is
//! allocated.

use crate::error::{Error, Result};

/// Bounds a decoder checks before it allocates anything.
///
/// `max_alloc` bounds the memory of the whole decode of a file to a mesh — coefficient state, reconstruction, the
/// level-0 mesh and its export — counted per sample from the header's sizes (geometry and normal map together), so
/// no file, however small, can make the library or the CLI allocate more.
///
/// They also bound time: decoding does at most about 2·3·n²·planes binary decisions (planes ≤ 32), whatever the
/// file claims, so `max_n` caps the work a hostile file can cause. `cargo bench --features benchmarks --bench hostile` measures the
/// worst case (a zero payload claiming every decision): about 1.6 s at n = 1025 on a 2-core development machine,
/// growing with n²; an engine should set `max_n` to the largest grid it renders.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub struct Limits {
    /// Largest grid size n (geometry) or m (normal map).
    pub max_n: usize,
    /// Largest total of the buffers a decode to a mesh needs, in bytes (and the largest file
    /// `Decoder::from_reader` reads).
    pub max_alloc: u64,
}

with_setters!(Limits {
    with_max_n => max_n: usize,
    with_max_alloc => max_alloc: u64,
});

impl Default for Limits {
    /// n ≤ 4097 and at most 256 MiB in all: a 1025² file with a 1024² normal map fits (about 200 MB); a 2049² one
    /// needs `max_alloc` raised to about 800 MB.
    fn default() -> Self {
        Limits {
            max_n: 4097,
            max_alloc: 256 << 20,
        }
    }
}

/// Bytes a decode to a mesh allocates per sample of an n×n geometry stream. Decoding: coefficient state (flags,
/// magnitude, last plane, neighbour counts and signs) of three channels, one f64 transform plane (the channels are
/// reconstructed one after the other) and its half-size scratch, the list of framed positions to unrotate (16 bytes
/// each, at most one per sample), the output samples, their fine values (§9) and world positions, and local frames (§6.8: nine f32 and three
/// f64 approximation values per position of the finest level's ¼-size approximation, 15 bytes per sample).
/// Reconstruction of level 0: the fuse map (8), fold flags (1), two triangles (24) and the welding map (4). Export:
/// f32 positions (12), texture coordinates (8) and u32 indices (24) as engine buffers write them. The writers free
/// the coefficient state first or stream: `tests/limits.rs` measures PLY (145 B/sample), glTF with a normal-map
/// texture (about 152, the texture counted per texel) and EXR (about 91) under this bound.
pub(crate) const GEOMETRY_BYTES_PER_SAMPLE: u64 =
    3 * (1 + 4 + 1 + 2) + 8 + 4 + 16 + 6 + 6 + 24 + 15 + (8 + 1 + 24 + 4) + (12 + 8 + 24);

/// Bytes per texel of an m×m normal map: coefficient state (24), one transform plane and scratch (12), samples (6)
/// and an RGBA picture (4).
pub(crate) const NORMAL_BYTES_PER_SAMPLE: u64 = 24 + 12 + 6 + 4;

impl Limits {
    /// Grids up to `max_n` a side, decodes up to `max_alloc` bytes.
    pub const fn new(max_n: usize, max_alloc: u64) -> Self {
        Limits { max_n, max_alloc }
    }

    /// Checks a stream of size n (`what` names it in the error) costing `per_sample` bytes per sample, on top of
    /// `already` bytes of other streams of the same file; returns the new total.
    pub(crate) fn check_stream(
        &self,
        n: usize,
        per_sample: u64,
        already: u64,
        what: &str,
    ) -> Result<u64> {
        if n > self.max_n {
            return Err(Error::LimitsExceeded(format!(
                "{what} size {n} is over the limit of {}",
                self.max_n
            )));
        }
        let bytes = (n as u64)
            .checked_mul(n as u64)
            .and_then(|s| s.checked_mul(per_sample))
            .and_then(|b| b.checked_add(already));
        match bytes {
            Some(b) if b <= self.max_alloc => Ok(b),
            _ => Err(Error::LimitsExceeded(format!(
                "decoding a {n}×{n} {what} needs more than the {} bytes allowed (max_alloc)",
                self.max_alloc
            ))),
        }
    }

    /// Bytes a decode to a mesh of an n×n file, with an m×m normal map if it has one, is counted as needing
    /// (what `max_alloc` is compared with).
    pub fn decode_bytes(n: usize, normal_map: Option<usize>) -> u64 {
        let sq = |k: usize| (k as u64).saturating_mul(k as u64);
        sq(n)
            .saturating_mul(GEOMETRY_BYTES_PER_SAMPLE)
            .saturating_add(normal_map.map_or(0, |m| sq(m).saturating_mul(NORMAL_BYTES_PER_SAMPLE)))
    }
}
