//! The `.gim` container (`spec/gim.md` §2–§4, §10): writing a file from coded streams, and parsing a possibly cut,
//! possibly hostile file into its parts without decoding coefficients.

pub mod chunk;
pub(crate) mod header;
mod write;

// The writer is the encoder's; the benches use it to build hostile files.
#[cfg(feature = "benchmarks")]
pub use write::{write_file, FileParts};
#[cfg(not(feature = "benchmarks"))]
pub(crate) use write::{write_file, FileParts};

use crate::error::{Error, FormatError, Result};
use crate::limits::{Limits, GEOMETRY_BYTES_PER_SAMPLE, NORMAL_BYTES_PER_SAMPLE};
use crate::sideband::Sideband;
use crate::stream::{SegmentRef, StreamParams};
use chunk::*;
pub use header::{AttributeKind, ChartHeader, GeometryHeader, FORMAT_VERSION};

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
    /// Each chart's geometry segments, in stream order, by chart index.
    pub geometry: Vec<Vec<SegmentRef<'a>>>,
    pub normal: Option<(StreamParams, Vec<SegmentRef<'a>>)>,
    /// The base colour image's stream (§8), when the file has one.
    pub colour: Option<(StreamParams, Vec<SegmentRef<'a>>)>,
    /// File bytes of the normal map's and the base colour's groups (their `nHDR` and `nDAT` chunks, whole).
    pub attribute_bytes: [usize; 2],
    pub chunks: Vec<ChunkInfo>,
    /// The file ends before `END`.
    pub truncated: bool,
    /// Ancillary chunks that were skipped, and why.
    pub warnings: Vec<String>,
}

#[derive(Debug, PartialEq, Eq, PartialOrd, Ord, Clone, Copy)]
enum Stage {
    Start,
    /// After `HEAD` (and any `mETA`), before the first data chunk.
    Header,
    Geometry,
    /// Inside an attribute group that is read.
    Attribute(AttributeKind),
    /// Inside an attribute group that was skipped or dropped: its `nDAT`s are skipped with it.
    SkippedGroup,
    End,
}

/// A data chunk's segment: its decision count (a varint) and payload. `None` when a cut chunk does not yet hold the
/// whole count.
fn segment(data: &[u8], complete: bool) -> Result<Option<SegmentRef<'_>>> {
    match read_varint(data, 5, "a segment's decision count")? {
        Varint::Cut if !complete => Ok(None),
        Varint::Cut => {
            Err(FormatError::Stream("a data chunk ends inside its decision count".into()).into())
        }
        Varint::Value(d, k) => {
            let decisions = u32::try_from(d)
                .map_err(|_| FormatError::Stream(format!("a segment claims {d} decisions")))?;
            Ok(Some(SegmentRef {
                decisions,
                payload: &data[k..],
                complete,
            }))
        }
    }
}

/// A `GDAT`'s chart index (only when the file has more than one chart, §2.1) and segment. `None` when a cut chunk
/// does not yet hold them.
fn geometry_segment(
    data: &[u8],
    complete: bool,
    charts: usize,
) -> Result<Option<(usize, SegmentRef<'_>)>> {
    if charts == 1 {
        return Ok(segment(data, complete)?.map(|s| (0, s)));
    }
    match read_varint(data, 3, "a GDAT's chart index")? {
        Varint::Cut if !complete => Ok(None),
        Varint::Cut => Err(FormatError::Stream("a GDAT ends inside its chart index".into()).into()),
        Varint::Value(k, _) if k >= charts as u64 => Err(FormatError::Stream(format!(
            "a GDAT for chart {k} of a file of {charts} charts"
        ))
        .into()),
        Varint::Value(k, len) => Ok(segment(&data[len..], complete)?.map(|s| (k as usize, s))),
    }
}

fn order(msg: impl Into<String>) -> Error {
    Error::Format(FormatError::ChunkOrder(msg.into()))
}

/// What a chunk turned out to be, once the rules of §4 accepted it.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Part<'a> {
    Header,
    Metadata,
    /// A segment of the chart with this index.
    Geometry(usize, SegmentRef<'a>),
    AttributeHeader(AttributeKind),
    Attribute(AttributeKind, SegmentRef<'a>),
    End,
    /// An ancillary chunk that was skipped (the reason is in `warnings`).
    Skipped,
    /// A damaged `nDAT`: that attribute image is dropped, segments already accepted included (§10).
    AttributeDropped(AttributeKind),
}

/// The chunk-order rules of §4, applied one chunk at a time, so that a whole-file parse and an incremental decoder
/// fed a byte at a time accept and refuse exactly the same files.
#[derive(Debug, Clone)]
pub(crate) struct ChunkRules {
    strict: bool,
    limits: Limits,
    /// Bytes the streams accepted so far will need (`Limits::check_stream`).
    accounted: u64,
    stage: Stage,
    pub header: Option<GeometryHeader>,
    pub sideband: Option<Sideband>,
    pub metadata: Vec<(String, String)>,
    /// The attribute images' stream parameters, by `AttributeKind::index`.
    pub attributes: [Option<StreamParams>; 2],
    /// A group of that kind was read (even if it was dropped later): any later group of the kind is skipped.
    taken: [bool; 2],
    /// Ancillary chunks that were skipped, and why.
    pub warnings: Vec<String>,
    /// The signature's version byte (one this crate reads), which the header reports.
    pub version: u8,
}

impl ChunkRules {
    pub fn new(strict: bool, limits: Limits) -> Self {
        ChunkRules {
            strict,
            limits,
            accounted: 0,
            stage: Stage::Start,
            header: None,
            sideband: None,
            metadata: Vec::new(),
            attributes: [None; 2],
            taken: [false; 2],
            warnings: Vec::new(),
            version: header::FORMAT_VERSION,
        }
    }

    /// `END` has been accepted: nothing may follow.
    pub fn ended(&self) -> bool {
        self.stage == Stage::End
    }

    /// Everything before the geometry data (header, sideband, metadata) has been read.
    pub fn past_header(&self) -> bool {
        self.stage > Stage::Header
    }

    /// Everything before the geometry data has been read, judging by the type of the chunk that comes next.
    pub fn header_done_before(&self, next: u8) -> bool {
        self.past_header() || self.stage == Stage::Header && next != META
    }

    /// The prefix segment a cut chunk holds, when it is a data chunk in its place.
    pub fn cut_segment<'a>(&self, c: &RawChunk<'a>) -> Option<Part<'a>> {
        match c.ty {
            GDAT if matches!(self.stage, Stage::Header | Stage::Geometry) => {
                geometry_segment(c.data, false, self.charts())
                    .ok()
                    .flatten()
                    .map(|(k, s)| Part::Geometry(k, s))
            }
            NDAT => match self.stage {
                Stage::Attribute(k) => segment(c.data, false)
                    .ok()
                    .flatten()
                    .map(|s| Part::Attribute(k, s)),
                _ => None,
            },
            _ => None,
        }
    }

    /// Applies the rules to one complete chunk (§2.1, §10). Critical chunks out of place are errors; ancillary ones
    /// that are unknown, damaged or out of place are skipped and do not end a run of data chunks; a damaged `nDAT`
    /// drops its attribute image, and every `nHDR` starts an attribute group whose `nDAT`s share its fate.
    pub fn accept<'a>(&mut self, c: &RawChunk<'a>) -> Result<Part<'a>> {
        debug_assert!(c.complete);
        let name = type_name(c.ty);
        if self.stage == Stage::End {
            return Err(FormatError::TrailingData.into());
        }
        let critical = is_critical(c.ty);
        if !c.crc_ok {
            if critical {
                return Err(FormatError::Crc { chunk: name }.into());
            }
            if let (NDAT, Stage::Attribute(k)) = (c.ty, self.stage) {
                return Ok(
                    self.drop_attribute(k, format!("nDAT at offset {} has a bad CRC", c.offset))
                );
            }
            return Ok(self.skip(format!(
                "skipped ancillary chunk {name} at offset {}: CRC mismatch",
                c.offset
            )));
        }
        if self.stage == Stage::Start && c.ty != HEAD {
            return Err(order(format!("the first chunk is {name}, not HEAD")));
        }
        Ok(match c.ty {
            HEAD => {
                if self.stage != Stage::Start {
                    return Err(order("a second HEAD chunk"));
                }
                let mut h = GeometryHeader::parse(c.data)?;
                h.version = self.version;
                self.accounted = 0;
                for k in 0..h.chart_count() {
                    self.accounted = self.limits.check_stream(
                        h.chart_stream(k).n,
                        GEOMETRY_BYTES_PER_SAMPLE,
                        self.accounted,
                        if k == 0 {
                            "geometry image"
                        } else {
                            "geometry image (with the charts before it)"
                        },
                    )?;
                }
                self.sideband = h.sideband.clone();
                self.header = Some(h);
                self.stage = Stage::Header;
                Part::Header
            }
            META => match parse_meta(c.data) {
                Some(kv) if self.stage == Stage::Header => {
                    self.metadata.push(kv);
                    Part::Metadata
                }
                Some(_) => self.skip(format!(
                    "skipped mETA at offset {}: after the first data chunk",
                    c.offset
                )),
                None => self.skip(format!("skipped malformed mETA at offset {}", c.offset)),
            },
            GDAT => {
                if !matches!(self.stage, Stage::Header | Stage::Geometry) {
                    return Err(order("a GDAT chunk after the attribute groups"));
                }
                let (k, s) =
                    geometry_segment(c.data, true, self.charts())?.expect("a complete chunk");
                self.stage = Stage::Geometry;
                Part::Geometry(k, s)
            }
            NHDR => {
                // A new group: whatever it holds, the previous group and the geometry run are over.
                self.stage = Stage::SkippedGroup;
                if self.charts() > 1 {
                    return Ok(self.skip(format!(
                        "skipped the attribute group at offset {}: attribute images of multi-chart files are not read by this version",
                        c.offset
                    )));
                }
                match header::parse_attribute_header(c.data) {
                    Ok((kind, _)) if self.taken[kind.index()] => self.skip(format!(
                        "skipped the attribute group at offset {}: the file's {} came earlier",
                        c.offset,
                        kind.name()
                    )),
                    Ok((kind, p)) => match self.limits.check_stream(
                        p.n,
                        NORMAL_BYTES_PER_SAMPLE,
                        self.accounted,
                        &format!("{} (with the geometry image)", kind.name()),
                    ) {
                        Ok(total) => {
                            self.accounted = total;
                            self.attributes[kind.index()] = Some(p);
                            self.taken[kind.index()] = true;
                            self.stage = Stage::Attribute(kind);
                            Part::AttributeHeader(kind)
                        }
                        Err(e) => self.skip(format!(
                            "skipped the {} at offset {}: {e}",
                            kind.name(),
                            c.offset
                        )),
                    },
                    Err(e) => self.skip(format!(
                        "skipped the attribute group at offset {}: {e}",
                        c.offset
                    )),
                }
            }
            NDAT => match (self.stage, segment(c.data, true)) {
                (Stage::Attribute(k), Ok(Some(s))) if s.decisions > 0 => Part::Attribute(k, s),
                (Stage::Attribute(k), _) => {
                    self.drop_attribute(k, format!("nDAT at offset {} is malformed", c.offset))
                }
                // The group's nHDR was skipped, with a warning.
                (Stage::SkippedGroup, _) => Part::Skipped,
                _ => self.skip(format!(
                    "skipped nDAT at offset {}: outside an attribute group",
                    c.offset
                )),
            },
            END => {
                self.stage = Stage::End;
                Part::End
            }
            _ if critical => return Err(FormatError::UnknownCritical { chunk: name }.into()),
            _ => self.skip(format!(
                "skipped unknown ancillary chunk {name} at offset {}",
                c.offset
            )),
        })
    }

    /// C, once the header is known (1 before).
    fn charts(&self) -> usize {
        self.header.as_ref().map_or(1, GeometryHeader::chart_count)
    }

    /// A damaged `nDAT`: its attribute image goes, and the rest of its group is skipped.
    fn drop_attribute<'a>(&mut self, kind: AttributeKind, why: String) -> Part<'a> {
        self.attributes[kind.index()] = None;
        self.stage = Stage::SkippedGroup;
        self.skip(format!("dropped the {}: {why}", kind.name()));
        Part::AttributeDropped(kind)
    }

    fn skip<'a>(&mut self, warning: String) -> Part<'a> {
        self.warnings.push(warning);
        Part::Skipped
    }

    /// The file ended here, inside chunk `cut` if it is given (the partial chunk at the end of a cut file). Returns
    /// the prefix segment that chunk holds, if any, or the error a cut at this point is.
    pub fn finish<'a>(&self, cut: Option<&RawChunk<'a>>) -> Result<Option<Part<'a>>> {
        let mut part = None;
        if let Some(c) = cut {
            if self.stage == Stage::End {
                return Err(FormatError::TrailingData.into());
            }
            if self.strict {
                return Err(FormatError::Truncated {
                    what: "a chunk (strict mode refuses cut files)",
                }
                .into());
            }
            if c.ty == HEAD {
                return Err(FormatError::Truncated {
                    what: "the HEAD header",
                }
                .into());
            }
            part = self.cut_segment(c);
        }
        if self.header.is_none() {
            return Err(if self.stage == Stage::Start && cut.is_none() {
                FormatError::Truncated {
                    what: "the HEAD header",
                }
                .into()
            } else {
                order("no HEAD chunk")
            });
        }
        if self.stage != Stage::End && self.strict {
            return Err(FormatError::Truncated {
                what: "the chunk list (no END)",
            }
            .into());
        }
        Ok(part)
    }
}

/// Parses a file. `strict` refuses cut files; otherwise a cut file parses with `truncated = true` and its last,
/// partial data segment (if any) as a prefix segment.
pub fn parse<'a>(bytes: &'a [u8], strict: bool, limits: &Limits) -> Result<GimFile<'a>> {
    let raw = split_chunks(bytes)?;
    let mut rules = ChunkRules::new(strict, *limits);
    // `split_chunks` checked the signature: its version byte is one this crate reads.
    rules.version = bytes[3];
    let mut geometry = Vec::new();
    let mut attribute_segments: [Vec<SegmentRef<'a>>; 2] = Default::default();
    let mut attribute_bytes = [0; 2];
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
    let mut cut = None;
    for c in &raw {
        if !c.complete {
            cut = Some(c);
            break;
        }
        match rules.accept(c)? {
            Part::Geometry(k, s) => {
                geometry.resize_with(geometry.len().max(k + 1), Vec::new);
                geometry[k].push(s)
            }
            Part::AttributeHeader(k) => attribute_bytes[k.index()] += c.size,
            Part::Attribute(k, s) => {
                attribute_bytes[k.index()] += c.size;
                attribute_segments[k.index()].push(s)
            }
            Part::AttributeDropped(k) => attribute_segments[k.index()].clear(),
            _ => {}
        }
        end = c.offset + c.size;
    }
    if cut.is_none() && end != bytes.len() && rules.ended() {
        return Err(FormatError::TrailingData.into());
    }
    match rules.finish(cut)? {
        Some(Part::Geometry(k, s)) => {
            geometry.resize_with(geometry.len().max(k + 1), Vec::new);
            geometry[k].push(s)
        }
        Some(Part::Attribute(k, s)) => {
            attribute_bytes[k.index()] += cut.map_or(0, |c| c.size);
            attribute_segments[k.index()].push(s)
        }
        _ => {}
    }
    let truncated = !rules.ended();
    let ChunkRules {
        header,
        sideband,
        metadata,
        attributes: [normal, colour],
        warnings,
        ..
    } = rules;
    let [normal_segments, colour_segments] = attribute_segments;
    let header = header.expect("finish checked the header");
    geometry.resize_with(header.chart_count(), Vec::new);
    Ok(GimFile {
        header,
        sideband,
        metadata,
        geometry,
        normal: normal.map(|p| (p, normal_segments)),
        colour: colour.map(|p| (p, colour_segments)),
        attribute_bytes,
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

/// Bytes of everything but the data segments: signature, headers (with the sideband), metadata and `END`.
pub(crate) fn fixed_size(
    header: &GeometryHeader,
    metadata: &[(String, String)],
    attributes: &[(AttributeKind, &StreamParams)],
) -> usize {
    let chunk = |len: usize| chunk_overhead(len) + len;
    let mut n = SIGNATURE.len() + chunk(header.to_bytes().len()) + 1;
    for (k, v) in metadata {
        n += chunk(k.len() + 1 + v.len());
    }
    for (kind, p) in attributes {
        n += chunk(header::attribute_header_bytes(*kind, p).len());
    }
    n
}

pub(crate) fn validate_metadata(metadata: &[(String, String)]) -> Result<()> {
    for (k, _) in metadata {
        if k.is_empty() || k.len() > 79 || !k.bytes().all(|b| (0x21..=0x7E).contains(&b)) {
            return Err(Error::Parameter(format!(
                "metadata key {k:?} must be 1 to 79 printable ASCII characters"
            )));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analytic::Shape;
    use crate::encode::{encode, EncodeInput, EncodeOptions, Rate};
    use crate::stream::Filter;

    /// A normal map over the limits is skipped, not fatal: the geometry still decodes (§10).
    #[test]
    fn a_normal_map_over_the_limits_is_skipped() {
        let (image, sideband) = Shape::Torus.geometry_image(33).unwrap();
        let input = EncodeInput {
            sideband: Some(&sideband),
            ..EncodeInput::new(&image)
        };
        let good = encode(&input, &EncodeOptions::at(Rate::Bytes(1500))).unwrap();
        let huge = StreamParams {
            n: 8193,
            bit_depth: 8,
            filter: Filter::Cdf97,
            levels: crate::wavelet::default_levels(8193),
            planes: 8,
            step: 1.0 / 16.0,
            recon_offset: 160,
            contexts: true,
            frame_levels: 0,
            tangent_weight: 7,
        };
        let mut group = Vec::new();
        write_chunk(
            &mut group,
            NHDR,
            &header::attribute_header_bytes(AttributeKind::NormalMap, &huge),
        );
        write_chunk(&mut group, NDAT, &[1, 0, 0, 0, 0]);
        let end = good.len() - 1;
        let mut file = good[..end].to_vec();
        file.extend_from_slice(&group);
        file.push(END);
        let d = crate::decode(&file, &Default::default()).unwrap();
        assert!(d.normal_map.is_none());
        assert_eq!(
            d.image,
            crate::decode(&good, &Default::default()).unwrap().image
        );
        assert!(
            d.warnings
                .iter()
                .any(|w| w.contains("skipped the normal map") && w.contains("limit")),
            "{:?}",
            d.warnings
        );
        let f = parse(&file, false, &Limits::default()).unwrap();
        assert!(f.normal.is_none());
    }
}
