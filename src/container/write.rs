//! Writing a file from its parts (`spec/gim.md` §2): signature, `HEAD`, `mETA`s, `GDAT`s, `nHDR` and `nDAT`s,
//! `END`.

use super::chunk::{write_chunk, write_varint, END, GDAT, HEAD, META, NDAT, NHDR, SIGNATURE};
use super::header::{self, AttributeKind, GeometryHeader};
use crate::stream::{Segment, StreamParams};

/// The parts of a file to write.
pub struct FileParts<'a> {
    pub header: GeometryHeader,
    pub metadata: &'a [(String, String)],
    /// Geometry segments with their chart index, in file order (each chart's in stream order). The index is
    /// written only when the header has more than one chart.
    pub geometry: &'a [(usize, Segment)],
    /// Attribute images, each written as its own group (§8), in this order.
    pub attributes: &'a [(AttributeKind, StreamParams, &'a [Segment])],
}

/// The bytes of a whole file.
pub fn write_file(parts: &FileParts<'_>) -> Vec<u8> {
    let mut out = Vec::new();
    out.extend_from_slice(&SIGNATURE);
    write_chunk(&mut out, HEAD, &parts.header.to_bytes());
    for (k, v) in parts.metadata {
        let mut d = k.as_bytes().to_vec();
        d.push(0);
        d.extend_from_slice(v.as_bytes());
        write_chunk(&mut out, META, &d);
    }
    let write_segment = |out: &mut Vec<u8>, ty, chart: Option<usize>, s: &Segment| {
        let mut d = Vec::with_capacity(8 + s.payload.len());
        if let Some(k) = chart {
            write_varint(&mut d, k as u64);
        }
        write_varint(&mut d, u64::from(s.decisions));
        d.extend_from_slice(&s.payload);
        write_chunk(out, ty, &d);
    };
    let multi = parts.header.chart_count() > 1;
    for (k, s) in parts.geometry {
        write_segment(&mut out, GDAT, multi.then_some(*k), s);
    }
    for (kind, p, segs) in parts.attributes {
        write_chunk(&mut out, NHDR, &header::attribute_header_bytes(*kind, p));
        for s in *segs {
            write_segment(&mut out, NDAT, None, s);
        }
    }
    out.push(END);
    out
}
