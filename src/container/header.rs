//! The bit-packed headers: `HEAD` (§3: frame, charts, stream fields and sideband) and `nHDR` (§8).

use crate::error::FormatError;
use crate::image::Frame;
use crate::sideband::{check_padding, read_gamma, write_gamma, Sideband};
use crate::stream::{Filter, StreamParams, MAX_PLANES};
use bitstream_io::{BigEndian, BitRead, BitReader, BitWrite, BitWriter};

/// The format version this crate writes (the byte after `GIM` in the signature).
pub const FORMAT_VERSION: u8 = 4;

/// The oldest version this crate reads: version 3 is version 4 without the sideband's Exp-Golomb lengths (§5),
/// so its files read as they are.
pub const OLDEST_READABLE_VERSION: u8 = 3;
/// The largest n the format allows.
pub const MAX_N: usize = 65537;
/// The most charts a `HEAD` may declare (§3).
pub(crate) const MAX_CHARTS: u64 = 65536;

/// The geometry header: the world frame, and the stream parameters and sideband of each chart. Chart 0 is in
/// `stream` and `sideband` (a one-chart file has no other); the others of a multi-chart file (§2.1) follow in
/// `extra_charts`, in chart order.
#[derive(Debug, Clone, PartialEq)]
pub struct GeometryHeader {
    pub version: u8,
    pub stream: StreamParams,
    pub frame: Frame,
    pub sideband: Option<Sideband>,
    /// Charts 1 … C − 1.
    pub extra_charts: Vec<ChartHeader>,
}

/// One chart's record of `HEAD` (§3): its stream and its sideband.
#[derive(Debug, Clone, PartialEq)]
pub struct ChartHeader {
    pub stream: StreamParams,
    pub sideband: Option<Sideband>,
}

impl GeometryHeader {
    /// C, the number of charts.
    pub fn chart_count(&self) -> usize {
        1 + self.extra_charts.len()
    }

    /// Chart `k`'s stream parameters (`k` < `chart_count()`).
    pub fn chart_stream(&self, k: usize) -> &StreamParams {
        match k {
            0 => &self.stream,
            _ => &self.extra_charts[k - 1].stream,
        }
    }

    /// Chart `k`'s sideband.
    pub fn chart_sideband(&self, k: usize) -> Option<&Sideband> {
        match k {
            0 => self.sideband.as_ref(),
            _ => self.extra_charts[k - 1].sideband.as_ref(),
        }
    }
}

fn header_err(s: impl Into<String>) -> FormatError {
    FormatError::Header(s.into())
}

fn eof(what: &'static str) -> impl Fn(std::io::Error) -> FormatError {
    move |_| header_err(format!("{what} ends in the middle of a field"))
}

/// A signed integer as a 6-bit length L, L magnitude bits (the top one set) and a sign bit when it is not zero.
fn write_signed<W: BitWrite>(w: &mut W, v: i64) -> std::io::Result<()> {
    let m = v.unsigned_abs();
    let len = 64 - m.leading_zeros();
    w.write_var::<u32>(6, len)?;
    if len > 0 {
        w.write_var::<u64>(len, m)?;
        w.write_bit(v < 0)?;
    }
    Ok(())
}

fn read_signed<R: BitRead>(r: &mut R) -> Result<i64, FormatError> {
    let len = r.read_var::<u32>(6).map_err(eof("HEAD"))?;
    if len == 0 {
        return Ok(0);
    }
    if len > 52 {
        return Err(header_err(format!(
            "a frame origin of {len} bits (at most 52)"
        )));
    }
    let m = r.read_var::<u64>(len).map_err(eof("HEAD"))?;
    if m >> (len - 1) != 1 {
        return Err(header_err(
            "a frame origin is not written in its fewest bits",
        ));
    }
    let neg = r.read_bit().map_err(eof("HEAD"))?;
    Ok(if neg { -(m as i64) } else { m as i64 })
}

/// n: 1 and k (5 bits) for n = 2^k + 1, else 0 and n − 2 (16 bits).
fn write_n<W: BitWrite>(w: &mut W, n: usize) -> std::io::Result<()> {
    let m = n - 1;
    if m.is_power_of_two() && (1..=16).contains(&m.trailing_zeros()) {
        w.write_bit(true)?;
        w.write_var::<u32>(5, m.trailing_zeros())
    } else {
        w.write_bit(false)?;
        w.write_var::<u32>(16, (n - 2) as u32)
    }
}

fn read_n<R: BitRead>(r: &mut R, what: &'static str) -> Result<usize, FormatError> {
    if r.read_bit().map_err(eof(what))? {
        let k = r.read_var::<u32>(5).map_err(eof(what))?;
        if !(1..=16).contains(&k) {
            return Err(header_err(format!(
                "grid size 2^{k} + 1 is outside 3…{MAX_N}"
            )));
        }
        Ok((1usize << k) + 1)
    } else {
        let v = r.read_var::<u32>(16).map_err(eof(what))? as usize + 2;
        let m = v - 1;
        if m.is_power_of_two() && (1..=16).contains(&m.trailing_zeros()) {
            return Err(header_err(format!(
                "grid size {v} must be written as 2^k + 1"
            )));
        }
        Ok(v)
    }
}

/// The coding fields of one stream (§3 "stream fields"), without n and bit depth.
fn write_stream_fields<W: BitWrite>(w: &mut W, s: &StreamParams) -> std::io::Result<()> {
    w.write_var::<u8>(2, s.filter as u8)?;
    w.write_bit(s.contexts)?;
    w.write_var::<u8>(5, s.levels as u8)?;
    w.write_var::<u8>(6, s.planes)?;
    w.write_var::<u8>(8, s.recon_offset)?;
    if s.filter == Filter::Cdf97 {
        match step_exponent(s.step) {
            Some(e) => {
                w.write_bit(true)?;
                w.write_signed_var::<i8>(7, e)?;
            }
            None => {
                w.write_bit(false)?;
                w.write_var::<u32>(32, (s.step as f32).to_bits())?;
            }
        }
        // Levels not in frames, usually none: one bit.
        write_gamma(w, (s.levels - usize::from(s.frame_levels)) as u64 + 1)?;
        if s.frame_levels > 0 {
            w.write_var::<u8>(4, s.tangent_weight)?;
        }
    }
    Ok(())
}

/// e with step = 2^e, −64 ≤ e ≤ 63, when the step is such a power of two.
fn step_exponent(step: f64) -> Option<i8> {
    (-64..=63)
        .map(|e: i32| e as i8)
        .find(|&e| 2f64.powi(i32::from(e)) == step)
}

/// Whether a step can be written (a power of two in range, or an f32).
pub(crate) fn step_representable(step: f64) -> bool {
    step_exponent(step).is_some() || f64::from(step as f32) == step
}

fn read_stream_fields<R: BitRead>(
    r: &mut R,
    n: usize,
    bit_depth: u8,
    what: &'static str,
) -> Result<StreamParams, FormatError> {
    let filter_id = r.read_var::<u8>(2).map_err(eof(what))?;
    let filter = Filter::from_id(filter_id)
        .ok_or_else(|| header_err(format!("unknown filter id {filter_id}")))?;
    let contexts = r.read_bit().map_err(eof(what))?;
    let levels = usize::from(r.read_var::<u8>(5).map_err(eof(what))?);
    let planes = r.read_var::<u8>(6).map_err(eof(what))?;
    if planes > MAX_PLANES {
        return Err(header_err(format!(
            "{planes} bit planes is more than {MAX_PLANES}"
        )));
    }
    let recon_offset = r.read_var::<u8>(8).map_err(eof(what))?;
    let step = if filter == Filter::Cdf97 {
        if r.read_bit().map_err(eof(what))? {
            2f64.powi(i32::from(r.read_signed_var::<i8>(7).map_err(eof(what))?))
        } else {
            let v = f64::from(f32::from_bits(r.read_var::<u32>(32).map_err(eof(what))?));
            if step_exponent(v).is_some() {
                return Err(header_err(format!(
                    "step {} must be written as a power of two",
                    crate::error::Num(v)
                )));
            }
            v
        }
    } else {
        1.0
    };
    let (frame_levels, tangent_weight) = if filter == Filter::Cdf97 {
        let unframed = read_gamma(r).map_err(eof(what))? - 1;
        if unframed > levels as u64 {
            return Err(header_err(format!(
                "{unframed} levels outside local frames is more than the {levels} levels"
            )));
        }
        let l = (levels as u64 - unframed) as u8;
        let w = if l > 0 {
            r.read_var::<u8>(4).map_err(eof(what))?
        } else {
            0
        };
        (l, w)
    } else {
        (0, 0)
    };
    let s = StreamParams {
        n,
        bit_depth,
        filter,
        levels,
        planes,
        step,
        recon_offset,
        contexts,
        frame_levels,
        tangent_weight,
    };
    s.validate().map_err(header_err)?;
    Ok(s)
}

impl GeometryHeader {
    pub fn to_bytes(&self) -> Vec<u8> {
        let s = &self.stream;
        let mut w = BitWriter::endian(Vec::new(), BigEndian);
        // Writes to a Vec cannot fail.
        let _ = (|| -> std::io::Result<()> {
            write_gamma(&mut w, self.chart_count() as u64)?;
            w.write_var::<u8>(4, s.bit_depth - 1)?;
            match self.frame.compact(s.bit_depth) {
                Some((scale_hi, e)) => {
                    w.write_bit(false)?;
                    w.write_var::<u32>(24, scale_hi)?;
                    for v in e {
                        write_signed(&mut w, v)?;
                    }
                }
                None => {
                    w.write_bit(true)?;
                    w.write_var::<u64>(64, self.frame.scale.to_bits())?;
                    for v in self.frame.origin {
                        w.write_var::<u64>(64, v.to_bits())?;
                    }
                }
            }
            for k in 0..self.chart_count() {
                let s = self.chart_stream(k);
                write_n(&mut w, s.n)?;
                write_stream_fields(&mut w, s)?;
                let sideband = self.chart_sideband(k);
                w.write_bit(sideband.is_some())?;
                if let Some(sb) = sideband {
                    sb.write_bits(&mut w)?;
                }
            }
            w.byte_align()
        })();
        w.into_writer()
    }

    pub fn parse(d: &[u8]) -> Result<Self, FormatError> {
        let mut r = BitReader::endian(d, BigEndian);
        let charts = read_gamma(&mut r).map_err(eof("HEAD"))?;
        if charts > MAX_CHARTS {
            return Err(header_err(format!(
                "{charts} charts (at most {MAX_CHARTS})"
            )));
        }
        let bit_depth = r.read_var::<u8>(4).map_err(eof("HEAD"))? + 1;
        let frame = if !r.read_bit().map_err(eof("HEAD"))? {
            let scale_hi = r.read_var::<u32>(24).map_err(eof("HEAD"))?;
            let e = [
                read_signed(&mut r)?,
                read_signed(&mut r)?,
                read_signed(&mut r)?,
            ];
            Frame::from_compact(scale_hi, e, bit_depth)
        } else {
            let mut f = [0f64; 4];
            for v in &mut f {
                *v = f64::from_bits(r.read_var::<u64>(64).map_err(eof("HEAD"))?);
            }
            let frame = Frame {
                origin: [f[1], f[2], f[3]],
                scale: f[0],
            };
            if frame.compact(bit_depth).is_some() {
                return Err(header_err("a frame with a compact form is written in full"));
            }
            frame
        };
        frame.validate().map_err(header_err)?;
        // Each chart record takes at least 26 bits, so a short chunk cannot make this loop long.
        let mut records = Vec::new();
        for _ in 0..charts {
            let n = read_n(&mut r, "HEAD")?;
            let stream = read_stream_fields(&mut r, n, bit_depth, "HEAD")?;
            let sideband = if r.read_bit().map_err(eof("HEAD"))? {
                Some(Sideband::read_bits(&mut r, n)?)
            } else {
                None
            };
            records.push(ChartHeader { stream, sideband });
        }
        check_padding(&mut r).map_err(|e| header_err(format!("HEAD: {e}")))?;
        let mut records = records.into_iter();
        let first = records.next().expect("at least one chart");
        Ok(GeometryHeader {
            version: FORMAT_VERSION,
            stream: first.stream,
            frame,
            sideband: first.sideband,
            extra_charts: records.collect(),
        })
    }
}

/// The kinds of attribute image an `nHDR` can start (§8).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum AttributeKind {
    /// Object-space unit normals, (n + 1)/2 per channel.
    NormalMap,
    /// sRGB red, green, blue (glTF's `baseColorTexture`), 8 bits, coded as YCoCg-R at 9 bits.
    BaseColour,
}

impl AttributeKind {
    /// Every kind this decoder reads, in the order of their indices.
    pub const ALL: [AttributeKind; 2] = [AttributeKind::NormalMap, AttributeKind::BaseColour];

    /// The kind byte of §8.
    pub fn byte(self) -> u8 {
        match self {
            AttributeKind::NormalMap => 1,
            AttributeKind::BaseColour => 2,
        }
    }

    /// Position in `ALL`, for per-kind tables.
    pub fn index(self) -> usize {
        match self {
            AttributeKind::NormalMap => 0,
            AttributeKind::BaseColour => 1,
        }
    }

    /// What messages call it.
    pub fn name(self) -> &'static str {
        match self {
            AttributeKind::NormalMap => "normal map",
            AttributeKind::BaseColour => "base colour image",
        }
    }
}

/// An attribute header: kind, then the stream parameters of an m×m, 3-channel attribute image.
pub(crate) fn attribute_header_bytes(kind: AttributeKind, s: &StreamParams) -> Vec<u8> {
    let mut w = BitWriter::endian(vec![kind.byte()], BigEndian);
    let _ = (|| -> std::io::Result<()> {
        write_n(&mut w, s.n)?;
        w.write_var::<u8>(4, s.bit_depth - 1)?;
        write_stream_fields(&mut w, s)?;
        w.byte_align()
    })();
    w.into_writer()
}

pub(crate) fn parse_attribute_header(
    d: &[u8],
) -> Result<(AttributeKind, StreamParams), FormatError> {
    let Some((&byte, rest)) = d.split_first() else {
        return Err(header_err("an empty nHDR"));
    };
    let Some(kind) = AttributeKind::ALL.into_iter().find(|k| k.byte() == byte) else {
        return Err(header_err(format!("unknown attribute kind {byte}")));
    };
    let mut r = BitReader::endian(rest, BigEndian);
    let m = read_n(&mut r, "nHDR")?;
    let bit_depth = r.read_var::<u8>(4).map_err(eof("nHDR"))? + 1;
    let depths = match kind {
        AttributeKind::NormalMap => 8..=16,
        // YCoCg-R of 8-bit RGB (§8).
        AttributeKind::BaseColour => 9..=9,
    };
    if !depths.contains(&bit_depth) {
        return Err(header_err(format!(
            "{} bit depth {bit_depth} is not {} to {}",
            kind.name(),
            depths.start(),
            depths.end()
        )));
    }
    let s = read_stream_fields(&mut r, m, bit_depth, "nHDR")?;
    check_padding(&mut r).map_err(|e| header_err(format!("nHDR: {e}")))?;
    Ok((kind, s))
}
