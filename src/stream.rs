//! What a coded stream is, as the header describes it (`spec/gim.md` §3, §6.6): its parameters and its segments.
//! The coder produces and consumes these; the container writes and reads them. Neither depends on the other.

use crate::error::Num;
use crate::wavelet;

// Owned segments are what the encoder makes and the writer takes; public to the benches only.
#[cfg(feature = "benchmarks")]
pub use segment::{chart_segment_file_bytes, segment_file_bytes, Segment};
#[cfg(not(feature = "benchmarks"))]
pub(crate) use segment::{chart_segment_file_bytes, segment_file_bytes, Segment};

mod segment {
    /// One coded segment: its decision count and its range-coded payload (the data of a `GDAT`/`nDAT` chunk).
    #[derive(Debug, Clone, PartialEq, Eq)]
    pub struct Segment {
        pub decisions: u32,
        pub payload: Vec<u8>,
    }

    /// Bytes a segment of `decisions` decisions and `payload` bytes takes in the file (`spec/gim.md` §2, §6.6): chunk
    /// type, varint length, varint decision count, payload and CRC-32.
    pub fn segment_file_bytes(decisions: u32, payload: usize) -> usize {
        chart_segment_file_bytes(None, decisions, payload)
    }

    /// `segment_file_bytes` of a `GDAT` that starts with a chart index (files of several charts, §2.1).
    pub fn chart_segment_file_bytes(chart: Option<usize>, decisions: u32, payload: usize) -> usize {
        let varint_len = |v: u64| (64 - v.max(1).leading_zeros() as usize).div_ceil(7);
        let index = chart.map_or(0, |k| varint_len(k as u64));
        let data = index + varint_len(u64::from(decisions)) + payload;
        1 + varint_len(data as u64) + data + 4
    }
}

/// The wavelet filter of a stream (the `filter` stream field of `HEAD`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Filter {
    /// CDF 9/7, irreversible, f64 lifting: the lossy filter.
    Cdf97 = 0,
    /// LeGall 5/3, reversible integer lifting: the lossless filter.
    LeGall53 = 1,
}

impl Filter {
    pub fn from_id(id: u8) -> Option<Filter> {
        match id {
            0 => Some(Filter::Cdf97),
            1 => Some(Filter::LeGall53),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Filter::Cdf97 => "CDF 9/7",
            Filter::LeGall53 => "LeGall 5/3 (reversible)",
        }
    }
}

/// Everything a decoder needs to know about a stream besides its bytes: the header fields of §3 that concern
/// the coefficients.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StreamParams {
    pub n: usize,
    pub bit_depth: u8,
    pub filter: Filter,
    pub levels: usize,
    pub planes: u8,
    pub step: f64,
    /// δ·256: where inside a quantizer bin a coefficient is reconstructed.
    pub recon_offset: u8,
    pub contexts: bool,
    /// How many of the finest levels are coded in local frames (§6.8); 0 with the 5/3 filter.
    pub frame_levels: u8,
    /// k: the tangential components of framed levels are weighted by w = (k + 1)/16 (0 ≤ k ≤ 15).
    pub tangent_weight: u8,
}

/// The largest number of bit planes a stream may have.
pub(crate) const MAX_PLANES: u8 = 32;

impl StreamParams {
    /// Samples a side of the low band after `levels` wavelet levels.
    pub fn low_band_size(&self) -> usize {
        wavelet::low_size(self.n, self.levels)
    }

    pub fn validate(&self) -> std::result::Result<(), String> {
        if self.n < 2 {
            return Err(format!("n = {} is below 2", self.n));
        }
        if !(1..=16).contains(&self.bit_depth) {
            return Err(format!("bit depth {} is not 1 to 16", self.bit_depth));
        }
        if self.levels > wavelet::max_levels(self.n) {
            return Err(format!(
                "{} wavelet levels is more than the {} an {}×{} image allows",
                self.levels,
                wavelet::max_levels(self.n),
                self.n,
                self.n
            ));
        }
        if self.planes > MAX_PLANES {
            return Err(format!(
                "{} bit planes is more than {MAX_PLANES}",
                self.planes
            ));
        }
        if !(self.step.is_finite() && self.step > 0.0) {
            return Err(format!(
                "quantizer step {} must be finite and positive",
                Num(self.step)
            ));
        }
        if self.filter == Filter::LeGall53 && self.step != 1.0 {
            return Err(format!(
                "the 5/3 filter needs step 1, not {}",
                Num(self.step)
            ));
        }
        if usize::from(self.frame_levels) > self.levels {
            return Err(format!(
                "{} framed levels is more than the {} levels",
                self.frame_levels, self.levels
            ));
        }
        if self.filter == Filter::LeGall53 && self.frame_levels != 0 {
            return Err("the 5/3 filter has no local frames".into());
        }
        if self.tangent_weight > 15 {
            return Err(format!(
                "tangent weight {} is above 15",
                self.tangent_weight
            ));
        }
        Ok(())
    }
}

/// A segment as the decoder sees it: complete (CRC checked) or the cut prefix at the end of a truncated file.
#[derive(Debug, Clone, Copy)]
pub struct SegmentRef<'a> {
    pub decisions: u32,
    pub payload: &'a [u8],
    pub complete: bool,
}
