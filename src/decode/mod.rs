//! Decoding for applications: a [`Decoder`] that takes a file as bytes arrive (or all at once, from a slice or any
//! [`Read`]), shows its header before any coefficient is decoded, and gives the best [`Surface`] so far at any
//! point; [`decode`] does it all at once.
//!
//! ```
//! use gimcodec::analytic::Shape;
//! use gimcodec::encode::{encode, EncodeInput, EncodeOptions, Rate};
//! use gimcodec::decode::{Decoder, Status};
//!
//! let (image, sideband) = Shape::Torus.geometry_image(65)?;
//! let input = EncodeInput { sideband: Some(&sideband), ..EncodeInput::new(&image) };
//! let mut opts = EncodeOptions::at(Rate::Bytes(3000));
//! opts.coder.segment_bytes = 256; // a better image every 256 bytes
//! let file = encode(&input, &opts)?;
//!
//! let mut decoder = Decoder::new(Default::default());
//! let mut refinements = 0;
//! for piece in file.chunks(100) {
//!     match decoder.feed(piece)? {
//!         Status::HeaderReady => assert_eq!(decoder.header().unwrap().stream.n, 65),
//!         Status::BetterImage => refinements += 1,
//!         Status::NeedMoreData | Status::Complete => {}
//!     }
//! }
//! assert!(decoder.is_complete() && refinements > 5);
//! let surface = decoder.current()?.expect("the header arrived");
//! let mesh = surface.level(0)?.mesh();
//! assert!(mesh.topology().is_watertight());
//! # Ok::<(), gimcodec::Error>(())
//! ```

pub use crate::coder::StreamStats;

use crate::coder::StreamDecoder;
use crate::container::chunk::{check_signature, chunk_at, type_name, RawChunk, SIGNATURE};
use crate::container::{AttributeKind, ChunkInfo, ChunkRules, GeometryHeader, Part};
use crate::error::{Error, FormatError, Result};
use crate::image::{GeometryImage, SampleGrid};
use crate::limits::Limits;
use crate::reconstruct::Surface;
use crate::sideband::Sideband;
use crate::stream::{SegmentRef, StreamParams};
use std::collections::VecDeque;
use std::io::Read;

/// What a call to [`Decoder::feed`] achieved, the most advanced first.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// The whole file, up to `END`, has been read and decoded.
    Complete,
    /// A new segment was decoded: [`Decoder::current`] is better than before.
    BetterImage,
    /// Everything before the coefficients (header, sideband, metadata) has just become readable. A call that also
    /// completes a segment says `BetterImage` instead, so code that acts once on the header should look at
    /// [`Decoder::header`] after each call.
    HeaderReady,
    /// Nothing new to show yet.
    NeedMoreData,
}

/// What waits in the decoder's queue, in file order.
#[derive(Debug, Clone)]
enum Step {
    Segment(Queued),
    /// A damaged `nDAT` of this attribute image came after the segments queued before it: the image is dropped
    /// here, in file order, so that a whole-file decode meets an earlier segment's error (a warning) just as an
    /// incremental decoder, which decoded that segment before the damaged chunk arrived, does.
    Drop(AttributeKind),
}

/// A segment waiting to be decoded, its bytes copied out of the input.
#[derive(Debug, Clone)]
struct Queued {
    /// `None`: geometry.
    attribute: Option<AttributeKind>,
    /// The geometry chart (0 for attributes).
    chart: usize,
    decisions: u32,
    payload: Vec<u8>,
    complete: bool,
}

impl Queued {
    fn new(attribute: Option<AttributeKind>, chart: usize, s: &SegmentRef<'_>) -> Self {
        Queued {
            attribute,
            chart,
            decisions: s.decisions,
            payload: s.payload.to_vec(),
            complete: s.complete,
        }
    }

    fn segment(&self) -> SegmentRef<'_> {
        SegmentRef {
            decisions: self.decisions,
            payload: &self.payload,
            complete: self.complete,
        }
    }
}

/// A push-style decoder of one `.gim` file.
///
/// Bytes go in with [`feed`](Decoder::feed) as they arrive, in pieces of any size: the decoder checks each chunk as
/// soon as it is complete and decodes each data segment then, so the work is spread over the download.
/// [`current`](Decoder::current) gives the best surface the bytes so far allow, including the part of a segment
/// that has arrived. Feeding a file in one piece, in many, or a byte at a time gives exactly the same results.
///
/// [`Limits`] (in [`DecodeOptions`]) are checked before anything is allocated for a
/// header's sizes. Errors are sticky: after a fatal error every later call returns that error again.
#[derive(Debug, Clone)]
pub struct Decoder {
    opts: DecodeOptions,
    /// Input not yet consumed; it starts at a chunk boundary (or inside the signature).
    buf: Vec<u8>,
    /// File offset of `buf[0]`.
    base: usize,
    rules: ChunkRules,
    chunks: Vec<ChunkInfo>,
    /// Each chart's geometry decoder, once the header has arrived.
    geometry: Vec<StreamDecoder>,
    /// The attribute images' decoders, by `AttributeKind::index`.
    attributes: [Option<StreamDecoder>; 2],
    /// Segments accepted but not yet decoded (`from_bytes` and `from_reader` read the whole file first).
    queue: VecDeque<Step>,
    warnings: Vec<String>,
    error: Option<Error>,
    header_reported: bool,
    /// The caller said no more bytes will come.
    finished: bool,
}

impl Decoder {
    pub fn new(opts: DecodeOptions) -> Self {
        Decoder {
            opts,
            buf: Vec::new(),
            base: 0,
            rules: ChunkRules::new(opts.strict, opts.limits),
            chunks: Vec::new(),
            geometry: Vec::new(),
            attributes: [None, None],
            queue: VecDeque::new(),
            warnings: Vec::new(),
            error: None,
            header_reported: false,
            finished: false,
        }
    }

    /// Reads a whole file and checks its structure (chunk order, CRCs, header, sideband) without decoding any
    /// coefficient: header, sideband, metadata, chunk list and level count are then readable, and
    /// [`decode`](Decoder::decode) or [`current`](Decoder::current) does the rest.
    pub fn from_bytes(bytes: &[u8], opts: DecodeOptions) -> Result<Self> {
        let mut d = Decoder::new(opts);
        d.guard(|d| {
            d.push(bytes, true)
                .and_then(|_| d.end_input(true))
                .or_else(|e| d.earlier_error(e))
        })?;
        Ok(d)
    }

    /// A structural error was found after some segments were queued: a segment before it may be bad too, and an
    /// incremental decoder would have met that one first, so decode the queue and report whichever comes first.
    fn earlier_error(&mut self, structural: Error) -> Result<()> {
        self.drain()?;
        Err(structural)
    }

    /// [`from_bytes`](Decoder::from_bytes) for a file read from `reader` to its end; a file larger than
    /// `opts.limits.max_alloc` is refused as it is read.
    pub fn from_reader<R: Read>(mut reader: R, opts: DecodeOptions) -> Result<Self> {
        let mut d = Decoder::new(opts);
        let mut block = vec![0u8; 1 << 16];
        let mut total = 0u64;
        loop {
            let k = match reader.read(&mut block) {
                Ok(0) => break,
                Ok(k) => k,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(e.into()),
            };
            total += k as u64;
            if total > opts.limits.max_alloc {
                return Err(Error::LimitsExceeded(format!(
                    "the file is larger than the {} bytes allowed",
                    opts.limits.max_alloc
                )));
            }
            d.guard(|d| {
                d.push(&block[..k], true)
                    .map(|_| ())
                    .or_else(|e| d.earlier_error(e))
            })?;
        }
        d.guard(|d| d.end_input(true).or_else(|e| d.earlier_error(e)))?;
        Ok(d)
    }

    /// Takes the next bytes of the file. Returns what became available; the error of a malformed file as soon as
    /// the bytes show it.
    pub fn feed(&mut self, bytes: &[u8]) -> Result<Status> {
        if self.finished {
            return Err(Error::Parameter(
                "feed after finish: the decoder was told the file had ended".into(),
            ));
        }
        self.guard(|d| {
            let decoded = d.push(bytes, false)?;
            Ok(d.status(decoded))
        })
    }

    /// Says that no more bytes will come. A cut file then decodes as far as its bytes go (unless `strict`), and
    /// one that ends before its header is an error.
    pub fn finish(&mut self) -> Result<()> {
        self.guard(|d| {
            d.end_input(false)?;
            d.drain()
        })
    }

    /// Finishes and returns everything decoded: what [`decode`] returns for the same bytes.
    pub fn decode(mut self) -> Result<Decoded> {
        self.finish()?;
        Ok(self.snapshot()?.expect("finish checked the header"))
    }

    /// The best reconstruction so far, fused: `None` until the header has arrived.
    pub fn current(&mut self) -> Result<Option<Surface>> {
        Ok(self.snapshot()?.map(Surface::from))
    }

    /// The decoded samples so far, unfused, with the file's other parts: `None` until the header has arrived.
    pub fn snapshot(&mut self) -> Result<Option<Decoded>> {
        self.guard(|d| {
            d.drain()?;
            let Some(header) = d.rules.header.clone() else {
                return Ok(None);
            };
            let mut warnings = d.rules.warnings.clone();
            warnings.extend(d.warnings.iter().cloned());
            let cut = if d.finished || d.opts.strict {
                None
            } else {
                chunk_at(&d.buf, 0, d.base)
                    .ok()
                    .flatten()
                    .filter(|c| !c.complete)
            };
            let cut_part = cut.and_then(|c| d.rules.cut_segment(&c));
            let mut charts = Vec::with_capacity(d.geometry.len());
            for (k, geometry) in d.geometry.iter().enumerate() {
                charts.push(match cut_part {
                    Some(Part::Geometry(c, s)) if c == k => {
                        match geometry.reconstruction_with(&s) {
                            Ok(r) => r,
                            // The rest of the segment may still arrive; its error, if any, surfaces then.
                            Err(_) => (geometry.reconstruction()?, geometry.stats()),
                        }
                    }
                    _ => (geometry.reconstruction()?, geometry.stats()),
                });
            }
            let stats = StreamStats {
                decisions: charts.iter().map(|c| c.1.decisions).sum(),
                complete: charts.iter().all(|c| c.1.complete),
            };
            let mut charts = charts.into_iter();
            let (first, _) = charts.next().expect("a header has a chart");
            let [normal_map, colour_map] = AttributeKind::ALL.map(|kind| {
                let decoder = d.attributes[kind.index()].as_ref()?;
                let r = match cut_part {
                    Some(Part::Attribute(k, s)) if k == kind => decoder.grid_with(&s).map(|r| r.0),
                    _ => decoder.grid(),
                };
                r.map_err(|e| warnings.push(format!("ignored the {}: {e}", kind.name())))
                    .ok()
                    .map(|g| match kind {
                        AttributeKind::BaseColour => g.ycocg_to_rgb(),
                        AttributeKind::NormalMap => g,
                    })
            });
            let frame = header.frame;
            let extra_charts = charts
                .zip(&header.extra_charts)
                .map(|((r, stats), h)| DecodedChart {
                    image: GeometryImage {
                        grid: r.grid,
                        frame,
                        fine: r.fine,
                    },
                    sideband: h.sideband.clone(),
                    stats,
                })
                .collect();
            Ok(Some(Decoded {
                header,
                image: GeometryImage {
                    grid: first.grid,
                    frame,
                    fine: first.fine,
                },
                sideband: d.rules.sideband.clone(),
                metadata: d.rules.metadata.clone(),
                normal_map,
                colour_map,
                extra_charts,
                stats,
                truncated: !d.rules.ended(),
                warnings,
            }))
        })
    }

    /// The geometry header, once it has arrived.
    pub fn header(&self) -> Option<&GeometryHeader> {
        self.rules.header.as_ref()
    }

    pub fn sideband(&self) -> Option<&Sideband> {
        self.rules.sideband.as_ref()
    }

    pub fn metadata(&self) -> &[(String, String)] {
        &self.rules.metadata
    }

    /// The normal map's stream parameters, once its header has arrived.
    pub fn normal_header(&self) -> Option<&StreamParams> {
        self.attribute_header(AttributeKind::NormalMap)
    }

    /// An attribute image's stream parameters, once its header has arrived.
    pub fn attribute_header(&self, kind: AttributeKind) -> Option<&StreamParams> {
        self.rules.attributes[kind.index()].as_ref()
    }

    /// The complete chunks read so far, in file order.
    pub fn chunks(&self) -> &[ChunkInfo] {
        &self.chunks
    }

    /// How many mip levels the surface has (see [`Surface::level_count`]; with several charts, the most any
    /// chart has, `spec/gim.md` §9), once header and sideband are known.
    pub fn level_count(&self) -> Option<usize> {
        let header = self.rules.header.as_ref()?;
        (self.header_ready() || self.finished).then(|| {
            (0..header.chart_count())
                .map(|k| {
                    crate::reconstruct::level_count(
                        header.chart_stream(k).n,
                        header.chart_sideband(k),
                    )
                })
                .max()
                .unwrap_or(1)
        })
    }

    /// Decisions decoded so far (all charts together) and whether every chart's geometry stream is complete.
    pub fn stats(&self) -> Option<StreamStats> {
        (!self.geometry.is_empty()).then(|| StreamStats {
            decisions: self.geometry.iter().map(|g| g.stats().decisions).sum(),
            complete: self.geometry.iter().all(|g| g.stats().complete),
        })
    }

    /// `END` has been read: the file is complete.
    pub fn is_complete(&self) -> bool {
        self.rules.ended()
    }

    fn guard<T>(&mut self, f: impl FnOnce(&mut Self) -> Result<T>) -> Result<T> {
        if let Some(e) = &self.error {
            return Err(e.copy_without_io_message());
        }
        let r = f(self);
        if let Err(e) = &r {
            self.error = Some(e.copy_without_io_message());
        }
        r
    }

    fn status(&mut self, decoded: bool) -> Status {
        if self.rules.ended() {
            self.header_reported = true;
            Status::Complete
        } else if decoded {
            self.header_reported = true;
            Status::BetterImage
        } else if !self.header_reported && self.header_ready() {
            self.header_reported = true;
            Status::HeaderReady
        } else {
            Status::NeedMoreData
        }
    }

    fn header_ready(&self) -> bool {
        if self.rules.header.is_none() {
            return false;
        }
        self.rules.past_header()
            || !self.buf.is_empty() && self.rules.header_done_before(self.buf[0])
    }

    /// Takes bytes: checks every chunk they complete, then decodes the segments (unless `defer`). Returns whether a
    /// segment was decoded.
    fn push(&mut self, bytes: &[u8], defer: bool) -> Result<bool> {
        self.buf.extend_from_slice(bytes);
        if self.base == 0 {
            if !check_signature(&self.buf)? {
                return Ok(false);
            }
            self.rules.version = self.buf[3];
            self.buf.drain(..SIGNATURE.len());
            self.base = SIGNATURE.len();
        }
        let mut pos = 0;
        let mut result = Ok(());
        loop {
            // After `END` any byte is trailing data, whatever it would parse as.
            if self.rules.ended() {
                if pos < self.buf.len() {
                    result = Err(FormatError::TrailingData.into());
                }
                break;
            }
            let c = match chunk_at(&self.buf, pos, self.base) {
                Ok(Some(c)) => c,
                Ok(None) => break,
                Err(e) => {
                    result = Err(e.into());
                    break;
                }
            };
            if !c.complete {
                break;
            }
            self.chunks.push(ChunkInfo {
                ty: type_name(c.ty),
                offset: c.offset,
                length: c.length,
                complete: true,
                crc_ok: c.crc_ok,
            });
            pos += c.size;
            if let Err(e) = accept(
                &self.opts,
                &mut self.rules,
                &mut self.geometry,
                &mut self.attributes,
                &mut self.queue,
                &mut self.warnings,
                &c,
            ) {
                result = Err(e);
                break;
            }
        }
        self.buf.drain(..pos);
        self.base += pos;
        if let Err(e) = result {
            // Errors are reported in file order: a segment accepted before the bad chunk may be bad itself.
            if !defer {
                self.drain()?;
            }
            return Err(e);
        }
        if self.rules.ended() && !self.buf.is_empty() {
            if !defer {
                self.drain()?;
            }
            return Err(FormatError::TrailingData.into());
        }
        let decoded = self.queue.iter().any(|q| matches!(q, Step::Segment(_)));
        if !defer {
            self.drain()?;
        }
        Ok(decoded)
    }

    /// The input has ended: applies the rules for a cut file and queues its last, partial segment.
    fn end_input(&mut self, defer: bool) -> Result<()> {
        if self.finished {
            return Ok(());
        }
        self.finished = true;
        if self.base == 0 {
            return Err(FormatError::Truncated {
                what: "the signature",
            }
            .into());
        }
        let cut: Option<RawChunk<'_>> = chunk_at(&self.buf, 0, self.base)?.filter(|c| !c.complete);
        match self.rules.finish(cut.as_ref())? {
            Some(Part::Geometry(c, s)) => self
                .queue
                .push_back(Step::Segment(Queued::new(None, c, &s))),
            Some(Part::Attribute(k, s)) if self.attributes[k.index()].is_some() => self
                .queue
                .push_back(Step::Segment(Queued::new(Some(k), 0, &s))),
            _ => {}
        }
        if let Some(c) = cut {
            self.chunks.push(ChunkInfo {
                ty: type_name(c.ty),
                offset: c.offset,
                length: c.length,
                complete: false,
                crc_ok: false,
            });
        }
        if !defer {
            self.drain()?;
        }
        Ok(())
    }

    /// Decodes the queued segments. A geometry error is fatal; an attribute image's error drops that image.
    fn drain(&mut self) -> Result<()> {
        while let Some(step) = self.queue.pop_front() {
            let q = match step {
                Step::Drop(kind) => {
                    self.attributes[kind.index()] = None;
                    continue;
                }
                Step::Segment(q) => q,
            };
            if let Some(kind) = q.attribute {
                let slot = &mut self.attributes[kind.index()];
                if let Some(ad) = slot.as_mut() {
                    if let Err(e) = ad.push(&q.segment()) {
                        self.warnings
                            .push(format!("ignored the {}: {e}", kind.name()));
                        *slot = None;
                    }
                }
            } else {
                self.geometry
                    .get_mut(q.chart)
                    .expect("segments come after the header, for its charts")
                    .push(&q.segment())?;
            }
        }
        Ok(())
    }
}

/// One complete chunk through the rules; its segment, if any, to the queue.
fn accept(
    opts: &DecodeOptions,
    rules: &mut ChunkRules,
    geometry: &mut Vec<StreamDecoder>,
    attributes: &mut [Option<StreamDecoder>; 2],
    queue: &mut VecDeque<Step>,
    warnings: &mut Vec<String>,
    c: &RawChunk<'_>,
) -> Result<()> {
    match rules.accept(c)? {
        Part::Header => {
            let h = rules.header.as_ref().expect("Part::Header sets the header");
            *geometry = (0..h.chart_count())
                .map(|k| StreamDecoder::new(h.chart_stream(k)))
                .collect::<Result<_>>()?;
        }
        Part::AttributeHeader(kind) if opts.wants(kind) => {
            let p = rules.attributes[kind.index()].expect("Part::AttributeHeader sets it");
            match StreamDecoder::new(&p) {
                Ok(d) => attributes[kind.index()] = Some(d),
                Err(e) => warnings.push(format!("ignored the {}: {e}", kind.name())),
            }
        }
        Part::Geometry(c, s) => queue.push_back(Step::Segment(Queued::new(None, c, &s))),
        Part::Attribute(k, s) if attributes[k.index()].is_some() => {
            queue.push_back(Step::Segment(Queued::new(Some(k), 0, &s)))
        }
        // The rules take no more of this image's chunks (nor a second header of its kind), so the decoder stays
        // until `drain` reaches the drop.
        Part::AttributeDropped(k) => queue.push_back(Step::Drop(k)),
        _ => {}
    }
    Ok(())
}

/// Decoder options.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub struct DecodeOptions {
    /// Refuse cut files instead of decoding what arrived.
    pub strict: bool,
    /// Decode the normal map too, when the file has one.
    pub normal_map: bool,
    /// Decode the base colour image too, when the file has one.
    pub colour_map: bool,
    pub limits: Limits,
}

impl DecodeOptions {
    fn wants(&self, kind: AttributeKind) -> bool {
        match kind {
            AttributeKind::NormalMap => self.normal_map,
            AttributeKind::BaseColour => self.colour_map,
        }
    }
}

with_setters!(DecodeOptions {
    with_strict => strict: bool,
    with_normal_map => normal_map: bool,
    with_colour_map => colour_map: bool,
    with_limits => limits: Limits,
});

impl Default for DecodeOptions {
    fn default() -> Self {
        DecodeOptions {
            strict: false,
            normal_map: true,
            colour_map: true,
            limits: Limits::default(),
        }
    }
}

/// A decoded file.
#[derive(Debug, Clone)]
pub struct Decoded {
    pub header: GeometryHeader,
    pub image: GeometryImage,
    pub sideband: Option<Sideband>,
    pub metadata: Vec<(String, String)>,
    pub normal_map: Option<SampleGrid>,
    /// The 8-bit sRGB base colour image (§8), when the file has one and it was asked for.
    pub colour_map: Option<SampleGrid>,
    /// Charts 1 … C − 1 of a file of several charts (§2.1), in chart order; chart 0 is `image` and `sideband`.
    /// Empty for a one-chart file.
    pub extra_charts: Vec<DecodedChart>,
    /// Decisions of all charts together; complete when every chart's stream is.
    pub stats: StreamStats,
    /// The file was cut before its end.
    pub truncated: bool,
    pub warnings: Vec<String>,
}

/// A chart of a multi-chart file after the first: its samples, sideband and stream statistics.
#[derive(Debug, Clone)]
pub struct DecodedChart {
    pub image: GeometryImage,
    pub sideband: Option<Sideband>,
    pub stats: StreamStats,
}

/// The fused reconstruction, taking the decoded parts without copying them.
impl From<Decoded> for Surface {
    fn from(d: Decoded) -> Surface {
        Surface::new(d.image, d.sideband, d.normal_map)
    }
}

impl Decoded {
    /// The surface this file decodes to: the reference reconstruction of `spec/gim.md` §9 (the cut fused when the
    /// file has a sideband) with `fuse_cut`, the border samples as decoded (cracks along the cut) without.
    pub fn surface(&self, fuse_cut: bool) -> Surface {
        let (image, sideband, normal_map) = (
            self.image.clone(),
            self.sideband.clone(),
            self.normal_map.clone(),
        );
        if fuse_cut {
            Surface::new(image, sideband, normal_map)
        } else {
            Surface::unfused(image, sideband, normal_map)
        }
    }

    /// `surface` without copying the decoded parts.
    pub fn into_surface(self, fuse_cut: bool) -> Surface {
        if fuse_cut {
            Surface::new(self.image, self.sideband, self.normal_map)
        } else {
            Surface::unfused(self.image, self.sideband, self.normal_map)
        }
    }

    /// C, the number of charts.
    pub fn chart_count(&self) -> usize {
        1 + self.extra_charts.len()
    }

    /// Every chart's surface, in chart order (chart 0 is `surface`); fused with `fuse_cut` as `surface` is. The
    /// extra charts carry no attribute images (§2.1).
    pub fn chart_surfaces(&self, fuse_cut: bool) -> Vec<Surface> {
        std::iter::once(self.surface(fuse_cut))
            .chain(self.extra_charts.iter().map(|c| {
                if fuse_cut {
                    Surface::new(c.image.clone(), c.sideband.clone(), None)
                } else {
                    Surface::unfused(c.image.clone(), c.sideband.clone(), None)
                }
            }))
            .collect()
    }

    /// How many mip levels the file has: the most any chart has (§9, several charts).
    pub fn level_count(&self) -> usize {
        std::iter::once((self.image.n(), self.sideband.as_ref()))
            .chain(
                self.extra_charts
                    .iter()
                    .map(|c| (c.image.n(), c.sideband.as_ref())),
            )
            .map(|(n, s)| crate::reconstruct::level_count(n, s))
            .max()
            .unwrap_or(1)
    }

    /// The mesh of every chart at mip level `k` (each chart at its level min(k, L_c − 1), §9), charts' vertices
    /// and triangles one after another in chart order: for a one-chart file, `surface(fuse_cut).level(k)`'s mesh.
    pub fn mesh(&self, fuse_cut: bool, k: usize) -> Result<crate::Mesh> {
        if k >= self.level_count() {
            return Err(Error::Parameter(format!(
                "level {k} does not exist: the file has {} levels",
                self.level_count()
            )));
        }
        let mut parts = Vec::with_capacity(self.chart_count());
        for s in self.chart_surfaces(fuse_cut) {
            let k = k.min(s.level_count() - 1);
            parts.push(s.into_level(k)?.into_mesh());
        }
        Ok(crate::Mesh::concat(&parts))
    }

    /// Engine buffers of mip level `k`, fused: for a one-chart file `surface(true).level(k)`'s render buffers with
    /// the normal map; for several charts every chart's buffers one after another (each chart at its level
    /// min(k, L_c − 1)), indices offset past the charts before, and no normal map.
    pub fn render_buffers(self, k: usize) -> Result<crate::RenderBuffers> {
        if self.extra_charts.is_empty() {
            let map = self.normal_map.clone();
            return self
                .into_surface(true)
                .into_level(k)?
                .render_buffers(map.as_ref());
        }
        if k >= self.level_count() {
            return Err(Error::Parameter(format!(
                "level {k} does not exist: the file has {} levels",
                self.level_count()
            )));
        }
        let mut out = crate::RenderBuffers::default();
        for s in self.chart_surfaces(true) {
            let last = s.level_count() - 1;
            let b = s.into_level(k.min(last))?.render_buffers(None)?;
            let base = (out.positions.len() / 3) as u32;
            out.positions.extend_from_slice(&b.positions);
            out.normals.extend_from_slice(&b.normals);
            out.uvs.extend_from_slice(&b.uvs);
            out.indices.extend(b.indices.iter().map(|i| i + base));
        }
        Ok(out)
    }

    /// The conformance hash of the decoded geometry (§6.5): CRC-32 of every chart's samples, chart after chart, in
    /// raster order, channels x, y, z, each as u16 little-endian.
    pub fn conformance_hash(&self) -> u32 {
        let grids: Vec<&SampleGrid> = std::iter::once(&self.image.grid)
            .chain(self.extra_charts.iter().map(|c| &c.image.grid))
            .collect();
        crate::image::conformance_hash(&grids)
    }

    pub fn meta(&self, key: &str) -> Option<&str> {
        self.metadata
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }
}

/// Decodes a whole or cut file (all at once; [`Decoder`] takes it as it arrives).
pub fn decode(bytes: &[u8], opts: &DecodeOptions) -> Result<Decoded> {
    crate::decode::Decoder::from_bytes(bytes, *opts)?.decode()
}
