//! The `.gim` container (`spec/gim.md` §2–§4, §10): writing a file from coded streams, and parsing a possibly cut,
//! possibly hostile file into its parts without decoding coefficients.

pub mod chunk;
pub mod header;

use crate::coder::{Segment, SegmentRef, StreamParams};
use crate::error::{Error, FormatError, Result};
use crate::sideband::Sideband;
use chunk::*;
pub use header::GeometryHeader;

/// Bounds a decoder checks before it allocates anything.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Largest grid size n (geometry) or m (normal map).
    pub max_n: usize,
    /// Largest total of the decoder's buffers, in bytes.
    pub max_alloc: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_n: 16385,
            max_alloc: 2 << 30,
        }
    }
}

/// Bytes the decoder allocates per sample of an n×n stream: coefficient state (flags, magnitude, last plane) and a
/// transform plane for three channels, plus the output samples.
const DECODE_BYTES_PER_SAMPLE: u64 = 3 * (1 + 4 + 1) + 8 + 6 + 24;

impl Limits {
    pub fn check(&self, n: usize, what: &str) -> Result<()> {
        if n > self.max_n {
            return Err(Error::LimitsExceeded(format!(
                "{what} size {n} is over the limit of {}",
                self.max_n
            )));
        }
        let bytes = (n as u64)
            .checked_mul(n as u64)
            .and_then(|s| s.checked_mul(DECODE_BYTES_PER_SAMPLE));
        match bytes {
            Some(b) if b <= self.max_alloc => Ok(()),
            _ => Err(Error::LimitsExceeded(format!(
                "decoding a {n}×{n} {what} needs more than the {} bytes allowed",
                self.max_alloc
            ))),
        }
    }
}

/// One chunk as `info` shows it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChunkInfo {
    pub ty: String,
    pub offset: usize,
    pub length: u32,
    pub complete: bool,
    pub crc_ok: bool,
}

/// A parsed file: every chunk checked, nothing decoded.
#[derive(Debug, Clone)]
pub struct GimFile<'a> {
    pub header: GeometryHeader,
    pub sideband: Option<Sideband>,
    pub metadata: Vec<(String, String)>,
    pub geometry: Vec<SegmentRef<'a>>,
    pub normal: Option<(StreamParams, Vec<SegmentRef<'a>>)>,
    pub chunks: Vec<ChunkInfo>,
    /// The file ends before `GEND`.
    pub truncated: bool,
    /// Ancillary chunks that were skipped, and why.
    pub warnings: Vec<String>,
}

#[derive(PartialEq, Eq, PartialOrd, Ord, Clone, Copy)]
enum Stage {
    Start,
    Header,
    Geometry,
    AfterGeometry,
    Normal,
    AfterNormal,
    End,
}

fn segment(data: &[u8], complete: bool) -> Option<SegmentRef<'_>> {
    if data.len() < 4 {
        return None;
    }
    let decisions = u32::from_le_bytes(data[..4].try_into().expect("4 bytes"));
    Some(SegmentRef {
        decisions,
        payload: &data[4..],
        complete,
    })
}

fn order(msg: impl Into<String>) -> Error {
    Error::Format(FormatError::ChunkOrder(msg.into()))
}

/// Parses a file. `strict` refuses cut files; otherwise a cut file parses with `truncated = true` and its last,
/// partial data segment (if any) as a prefix segment.
pub fn parse<'a>(bytes: &'a [u8], strict: bool, limits: &Limits) -> Result<GimFile<'a>> {
    let raw = split_chunks(bytes)?;
    let mut stage = Stage::Start;
    let mut header: Option<GeometryHeader> = None;
    let mut sideband = None;
    let mut metadata = Vec::new();
    let mut geometry = Vec::new();
    let mut normal: Option<(StreamParams, Vec<SegmentRef<'a>>)> = None;
    let mut warnings = Vec::new();
    let mut truncated = false;
    let chunks: Vec<ChunkInfo> = raw
        .iter()
        .map(|c| ChunkInfo {
            ty: type_name(c.ty),
            offset: c.offset,
            length: c.length,
            complete: c.complete,
            crc_ok: c.crc_ok,
        })
        .collect();
    let mut end = 8;
    for c in &raw {
        let name = type_name(c.ty);
        if stage == Stage::End {
            return Err(FormatError::TrailingData.into());
        }
        if !c.complete {
            truncated = true;
            if strict {
                return Err(FormatError::Truncated {
                    what: "a chunk (strict mode refuses cut files)",
                }
                .into());
            }
            match c.ty {
                GHDR => {
                    return Err(FormatError::Truncated {
                        what: "the GHDR header",
                    }
                    .into())
                }
                GDAT if matches!(stage, Stage::Header | Stage::Geometry) => {
                    geometry.extend(segment(c.data, false));
                }
                NDAT if stage == Stage::Normal => {
                    if let (Some((_, segs)), Some(s)) = (normal.as_mut(), segment(c.data, false)) {
                        segs.push(s);
                    }
                }
                _ => {}
            }
            end = bytes.len();
            break;
        }
        end = c.offset + CHUNK_OVERHEAD + c.data.len();
        let critical = is_critical(c.ty);
        if !c.crc_ok {
            if critical {
                return Err(FormatError::Crc { chunk: name }.into());
            }
            warnings.push(format!(
                "skipped ancillary chunk {name} at offset {}: CRC mismatch",
                c.offset
            ));
            continue;
        }
        if stage == Stage::Start && c.ty != GHDR {
            return Err(order(format!("the first chunk is {name}, not GHDR")));
        }
        // A data run ends at the first chunk of another type.
        if stage == Stage::Geometry && c.ty != GDAT {
            stage = Stage::AfterGeometry;
        }
        if stage == Stage::Normal && c.ty != NDAT {
            stage = Stage::AfterNormal;
        }
        match c.ty {
            GHDR => {
                if stage != Stage::Start {
                    return Err(order("a second GHDR chunk"));
                }
                let h = GeometryHeader::parse(c.data)?;
                limits.check(h.stream.n, "geometry image")?;
                header = Some(h);
                stage = Stage::Header;
            }
            SIDE => {
                if stage != Stage::Header {
                    return Err(order("SIDE after the geometry data"));
                }
                if sideband.is_some() {
                    return Err(order("a second SIDE chunk"));
                }
                let n = header.as_ref().expect("stage Header has a header").stream.n;
                sideband = Some(Sideband::unpack(c.data, n)?);
            }
            META => match parse_meta(c.data) {
                Some(kv) if stage == Stage::Header => metadata.push(kv),
                Some(_) => warnings.push(format!(
                    "skipped mETA at offset {}: after the geometry data",
                    c.offset
                )),
                None => warnings.push(format!("skipped malformed mETA at offset {}", c.offset)),
            },
            GDAT => {
                if !matches!(stage, Stage::Header | Stage::Geometry) {
                    return Err(order("GDAT chunks are not consecutive"));
                }
                let s = segment(c.data, true).ok_or_else(|| {
                    FormatError::Stream("a GDAT chunk is shorter than 4 bytes".into())
                })?;
                geometry.push(s);
                stage = Stage::Geometry;
            }
            NHDR => {
                if normal.is_some() || stage < Stage::AfterGeometry && stage != Stage::Header {
                    warnings.push(format!("skipped nHDR at offset {}: out of place", c.offset));
                    continue;
                }
                match header::parse_normal_header(c.data) {
                    Ok(p) => {
                        limits.check(p.n, "normal map")?;
                        normal = Some((p, Vec::new()));
                        stage = Stage::Normal;
                    }
                    Err(e) => warnings.push(format!("skipped nHDR at offset {}: {e}", c.offset)),
                }
            }
            NDAT => {
                let in_run = stage == Stage::Normal;
                match (normal.as_mut(), segment(c.data, true)) {
                    (Some((_, segs)), Some(s)) if in_run && s.decisions > 0 => segs.push(s),
                    _ => warnings.push(format!(
                        "skipped nDAT at offset {}: out of place or malformed",
                        c.offset
                    )),
                }
            }
            GEND => {
                if c.length != 0 {
                    return Err(order("GEND chunk is not empty"));
                }
                stage = Stage::End;
            }
            _ if critical => return Err(FormatError::UnknownCritical { chunk: name }.into()),
            _ => warnings.push(format!(
                "skipped unknown ancillary chunk {name} at offset {}",
                c.offset
            )),
        }
    }
    let header = match header {
        Some(h) => h,
        None if raw.is_empty() => {
            return Err(FormatError::Truncated {
                what: "the GHDR header",
            }
            .into())
        }
        None => return Err(order("no GHDR chunk")),
    };
    if stage == Stage::End && end != bytes.len() {
        return Err(FormatError::TrailingData.into());
    }
    if stage != Stage::End {
        truncated = true;
        if strict {
            return Err(FormatError::Truncated {
                what: "the chunk list (no GEND)",
            }
            .into());
        }
    }
    if let Some((p, segs)) = &normal {
        if segs.iter().any(|s| s.decisions == 0) {
            warnings.push("ignored the normal map: a segment holds zero decisions".into());
        }
        let _ = p;
    }
    Ok(GimFile {
        header,
        sideband,
        metadata,
        geometry,
        normal,
        chunks,
        truncated,
        warnings,
    })
}

fn parse_meta(d: &[u8]) -> Option<(String, String)> {
    let zero = d.iter().position(|&b| b == 0)?;
    let key = &d[..zero];
    if key.is_empty() || key.len() > 79 || !key.iter().all(|b| (0x21..=0x7E).contains(b)) {
        return None;
    }
    let value = std::str::from_utf8(&d[zero + 1..]).ok()?;
    Some((String::from_utf8(key.to_vec()).ok()?, value.to_string()))
}

/// The parts of a file to write.
pub struct FileParts<'a> {
    pub header: GeometryHeader,
    pub sideband: Option<&'a Sideband>,
    pub metadata: &'a [(String, String)],
    pub geometry: &'a [Segment],
    pub normal: Option<(StreamParams, &'a [Segment])>,
}

/// Bytes of everything but the data segments: signature, headers, sideband, metadata and `GEND`.
pub fn fixed_size(
    sideband: Option<&Sideband>,
    metadata: &[(String, String)],
    normal: bool,
) -> usize {
    let mut n = SIGNATURE.len() + CHUNK_OVERHEAD + header::GHDR_LEN + CHUNK_OVERHEAD;
    if let Some(s) = sideband {
        n += CHUNK_OVERHEAD + s.pack().len();
    }
    for (k, v) in metadata {
        n += CHUNK_OVERHEAD + k.len() + 1 + v.len();
    }
    if normal {
        n += CHUNK_OVERHEAD + header::NHDR_LEN;
    }
    n
}

pub fn validate_metadata(metadata: &[(String, String)]) -> Result<()> {
    for (k, _) in metadata {
        if k.is_empty() || k.len() > 79 || !k.bytes().all(|b| (0x21..=0x7E).contains(&b)) {
            return Err(Error::Parameter(format!(
                "metadata key {k:?} must be 1 to 79 printable ASCII characters"
            )));
        }
    }
    Ok(())
}

pub fn write_file(parts: &FileParts<'_>) -> Vec<u8> {
    let mut out = Vec::new();
    out.extend_from_slice(&SIGNATURE);
    write_chunk(&mut out, GHDR, &parts.header.to_bytes());
    if let Some(s) = parts.sideband {
        write_chunk(&mut out, SIDE, &s.pack());
    }
    for (k, v) in parts.metadata {
        let mut d = k.as_bytes().to_vec();
        d.push(0);
        d.extend_from_slice(v.as_bytes());
        write_chunk(&mut out, META, &d);
    }
    let write_segments = |out: &mut Vec<u8>, ty, segs: &[Segment]| {
        for s in segs {
            let mut d = Vec::with_capacity(4 + s.payload.len());
            d.extend_from_slice(&s.decisions.to_le_bytes());
            d.extend_from_slice(&s.payload);
            write_chunk(out, ty, &d);
        }
    };
    write_segments(&mut out, GDAT, parts.geometry);
    if let Some((p, segs)) = &parts.normal {
        write_chunk(&mut out, NHDR, &header::normal_header_bytes(p));
        write_segments(&mut out, NDAT, segs);
    }
    write_chunk(&mut out, GEND, &[]);
    out
}
