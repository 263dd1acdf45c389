//! The fixed-size headers `GHDR` (§3) and `nHDR` (§8).

use crate::coder::{Filter, StreamParams};
use crate::error::FormatError;
use crate::image::Frame;

pub const FORMAT_VERSION: u16 = 1;
pub const GHDR_LEN: usize = 56;
pub const NHDR_LEN: usize = 24;
/// The largest n the format allows.
pub const MAX_N: usize = 65537;

/// The geometry header: stream parameters plus the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeometryHeader {
    pub version: u16,
    pub stream: StreamParams,
    pub frame: Frame,
}

fn header_err(s: String) -> FormatError {
    FormatError::Header(s)
}

fn f64_at(d: &[u8], at: usize) -> f64 {
    f64::from_le_bytes(d[at..at + 8].try_into().expect("8 bytes"))
}

fn flags_byte(contexts: bool) -> u8 {
    u8::from(contexts)
}

fn parse_flags(b: u8) -> Result<bool, FormatError> {
    if b & !1 != 0 {
        return Err(header_err(format!("unknown coder flags {b:#04x}")));
    }
    Ok(b & 1 == 1)
}

impl GeometryHeader {
    pub fn to_bytes(&self) -> Vec<u8> {
        let s = &self.stream;
        let mut d = Vec::with_capacity(GHDR_LEN);
        d.extend_from_slice(&self.version.to_le_bytes());
        d.push(s.filter as u8);
        d.push(s.levels as u8);
        d.extend_from_slice(&(s.n as u32).to_le_bytes());
        d.push(s.bit_depth);
        d.push(3);
        d.push(0);
        d.push(flags_byte(s.contexts));
        d.push(s.planes);
        d.push(s.recon_offset);
        d.extend_from_slice(&[0, 0]);
        d.extend_from_slice(&s.step.to_le_bytes());
        for v in self.frame.origin {
            d.extend_from_slice(&v.to_le_bytes());
        }
        d.extend_from_slice(&self.frame.scale.to_le_bytes());
        debug_assert_eq!(d.len(), GHDR_LEN);
        d
    }

    pub fn parse(d: &[u8]) -> Result<Self, FormatError> {
        if d.len() != GHDR_LEN {
            return Err(header_err(format!(
                "GHDR has {} bytes, not {GHDR_LEN}",
                d.len()
            )));
        }
        let version = u16::from_le_bytes([d[0], d[1]]);
        if version != FORMAT_VERSION {
            return Err(header_err(format!(
                "format version {version} (this decoder reads version {FORMAT_VERSION})"
            )));
        }
        let filter = Filter::from_id(d[2])
            .ok_or_else(|| header_err(format!("unknown filter id {}", d[2])))?;
        let n = u32::from_le_bytes(d[4..8].try_into().expect("4 bytes")) as usize;
        if !(2..=MAX_N).contains(&n) {
            return Err(header_err(format!(
                "grid size n = {n} is outside 2…{MAX_N}"
            )));
        }
        if d[9] != 3 {
            return Err(header_err(format!("{} channels (geometry has 3)", d[9])));
        }
        if d[10] != 0 {
            return Err(header_err(format!("unknown channel layout {}", d[10])));
        }
        if d[14] != 0 || d[15] != 0 {
            return Err(header_err("reserved header bytes are not zero".into()));
        }
        let stream = StreamParams {
            n,
            bit_depth: d[8],
            filter,
            levels: usize::from(d[3]),
            planes: d[12],
            step: f64_at(d, 16),
            recon_offset: d[13],
            contexts: parse_flags(d[11])?,
        };
        stream.validate().map_err(header_err)?;
        let frame = Frame {
            origin: [f64_at(d, 24), f64_at(d, 32), f64_at(d, 40)],
            scale: f64_at(d, 48),
        };
        frame.validate().map_err(header_err)?;
        Ok(GeometryHeader {
            version,
            stream,
            frame,
        })
    }
}

/// The normal-map header: the stream parameters of an m×m, 3-channel attribute image.
pub fn normal_header_bytes(s: &StreamParams) -> Vec<u8> {
    let mut d = Vec::with_capacity(NHDR_LEN);
    d.extend_from_slice(&(s.n as u32).to_le_bytes());
    d.push(s.bit_depth);
    d.push(s.filter as u8);
    d.push(s.levels as u8);
    d.push(flags_byte(s.contexts));
    d.push(s.planes);
    d.push(s.recon_offset);
    d.extend_from_slice(&[0, 0]);
    d.extend_from_slice(&s.step.to_le_bytes());
    d.extend_from_slice(&[0; 4]);
    debug_assert_eq!(d.len(), NHDR_LEN);
    d
}

pub fn parse_normal_header(d: &[u8]) -> Result<StreamParams, FormatError> {
    if d.len() != NHDR_LEN {
        return Err(header_err(format!(
            "nHDR has {} bytes, not {NHDR_LEN}",
            d.len()
        )));
    }
    let m = u32::from_le_bytes(d[0..4].try_into().expect("4 bytes")) as usize;
    if !(2..=MAX_N).contains(&m) {
        return Err(header_err(format!(
            "normal-map size {m} is outside 2…{MAX_N}"
        )));
    }
    if !(8..=16).contains(&d[4]) {
        return Err(header_err(format!(
            "normal-map bit depth {} is not 8 to 16",
            d[4]
        )));
    }
    let filter = Filter::from_id(d[5])
        .ok_or_else(|| header_err(format!("unknown normal-map filter id {}", d[5])))?;
    let s = StreamParams {
        n: m,
        bit_depth: d[4],
        filter,
        levels: usize::from(d[6]),
        planes: d[8],
        step: f64_at(d, 12),
        recon_offset: d[9],
        contexts: parse_flags(d[7])?,
    };
    if d[10..12] != [0, 0] || d[20..24] != [0; 4] {
        return Err(header_err(
            "reserved normal-map header bytes are not zero".into(),
        ));
    }
    s.validate().map_err(header_err)?;
    Ok(s)
}
