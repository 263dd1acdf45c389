//! Encoding whole files: a geometry image (with its sideband, an optional normal map and metadata) to `.gim` bytes
//! at a rate.

pub use crate::coder::CoderOptions;

use crate::coder;
use crate::container::{self, AttributeKind, FileParts, GeometryHeader};
use crate::error::{param, Error, Result};
use crate::image::{GeometryImage, SampleGrid};
use crate::sideband::Sideband;
use crate::stream::{Filter, StreamParams};

/// How large the file may be.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rate {
    /// LeGall 5/3: the decoded samples equal the input exactly.
    Lossless,
    /// The whole file (headers, sideband and metadata included) in at most this many bytes, filled to within a few
    /// bytes unless the complete stream is shorter.
    Bytes(usize),
    /// Bits per grid sample (n² samples): `Bytes(⌊R·n²/8⌋)`.
    Bpp(f64),
    /// Every bit plane of the lossy stream, no budget.
    Full,
}

/// Encoder options, one field per `gimcodec encode` flag; `Default` is the CLI's default (contexts on, CDF 9/7,
/// every bit plane).
///
/// | field | CLI |
/// |---|---|
/// | `rate` | `--bytes N`, `--bpp R`, `--lossless` (none of them: `Rate::Full`) |
/// | `coder.levels` | `--levels L` |
/// | `coder.contexts` | `--no-contexts` sets it false |
/// | `coder.recon_offset` | `--recon-offset F` (F·256) |
/// | `coder.segment_bytes` | (library only) how often a streaming decoder gets a better image |
/// | `normal_share` | `--normal-share F` |
/// | `colour_share` | `--colour-share F` |
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct EncodeOptions {
    pub rate: Rate,
    pub coder: CoderOptions,
    /// Share of the data budget given to the normal map when there is one and a byte budget applies (0 to 0.9).
    pub normal_share: f64,
    /// Share of the data budget given to the base colour image when there is one and a byte budget applies
    /// (0 to 0.9, and at most 0.9 with `normal_share`).
    pub colour_share: f64,
}

impl EncodeOptions {
    /// The default options at another rate.
    pub fn at(rate: Rate) -> Self {
        EncodeOptions {
            rate,
            ..Default::default()
        }
    }

    /// Checks every field, so that a bad option fails before any work.
    pub fn validate(&self) -> Result<()> {
        match self.rate {
            Rate::Bpp(r) if !(r.is_finite() && r > 0.0) => {
                return param(format!("bits per sample {r} must be positive"))
            }
            Rate::Bytes(0) => return param("a budget of 0 bytes"),
            _ => {}
        }
        if !(0.0..=0.9).contains(&self.normal_share) {
            return param(format!(
                "normal-map share {} must be between 0 and 0.9",
                self.normal_share
            ));
        }
        if !(0.0..=0.9).contains(&self.colour_share) {
            return param(format!(
                "base colour share {} must be between 0 and 0.9",
                self.colour_share
            ));
        }
        if self.normal_share + self.colour_share > 0.9 {
            return param(format!(
                "the normal-map and base colour shares {} + {} leave the geometry less than 0.1 of the budget",
                self.normal_share, self.colour_share
            ));
        }
        let c = &self.coder;
        if !(c.step.is_finite() && c.step > 0.0) {
            return param(format!(
                "quantizer step {} must be finite and positive",
                c.step
            ));
        }
        if c.levels.is_some_and(|l| l > 32) {
            return param(format!(
                "{} wavelet levels is too many",
                c.levels.unwrap_or(0)
            ));
        }
        Ok(())
    }
}

with_setters!(EncodeOptions {
    with_rate => rate: Rate,
    with_coder => coder: CoderOptions,
    with_normal_share => normal_share: f64,
    with_colour_share => colour_share: f64,
});

/// An encoder with fixed options, for encoding many surfaces alike.
///
/// ```
/// use gimcodec::analytic::Shape;
/// use gimcodec::{EncodeInput, EncodeOptions, Encoder, Rate};
///
/// let mut opts = EncodeOptions::at(Rate::Bpp(0.5));
/// opts.coder.contexts = false; // `--no-contexts`
/// let encoder = Encoder::new(opts)?;
/// for s in [Shape::Torus, Shape::Sphere] {
///     let (image, sideband) = s.geometry_image(65)?;
///     let file = encoder.encode(&EncodeInput { sideband: Some(&sideband), ..EncodeInput::new(&image) })?;
///     assert!(file.len() <= 65 * 65 / 16);
/// }
/// assert!(Encoder::new(EncodeOptions::at(Rate::Bpp(-1.0))).is_err());
/// # Ok::<(), gimcodec::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct Encoder {
    opts: EncodeOptions,
}

impl Encoder {
    pub fn new(opts: EncodeOptions) -> Result<Self> {
        opts.validate()?;
        Ok(Encoder { opts })
    }

    pub fn options(&self) -> &EncodeOptions {
        &self.opts
    }

    /// The `.gim` bytes of `input`.
    pub fn encode(&self, input: &EncodeInput<'_>) -> Result<Vec<u8>> {
        encode(input, &self.opts)
    }

    /// The `.gim` bytes of `input` and the geometry samples they decode to (`encode_and_reconstruct`).
    pub fn encode_and_reconstruct(&self, input: &EncodeInput<'_>) -> Result<EncodedFile> {
        encode_and_reconstruct(input, &self.opts)
    }

    /// Encodes `input` into `out`, returning the number of bytes written. The file is encoded completely before
    /// the first byte is written, so an error never leaves a partial file in `out`.
    pub fn encode_to<W: std::io::Write>(
        &self,
        input: &EncodeInput<'_>,
        mut out: W,
    ) -> Result<usize> {
        let bytes = self.encode(input)?;
        out.write_all(&bytes)?;
        Ok(bytes.len())
    }
}

impl Default for EncodeOptions {
    fn default() -> Self {
        EncodeOptions {
            rate: Rate::Full,
            coder: CoderOptions::default(),
            normal_share: 0.25,
            colour_share: 0.25,
        }
    }
}

/// What to encode.
#[derive(Debug, Clone, Copy)]
pub struct EncodeInput<'a> {
    pub image: &'a GeometryImage,
    pub sideband: Option<&'a Sideband>,
    pub normal_map: Option<&'a SampleGrid>,
    /// An 8-bit sRGB base colour image on the same parametrization (§8).
    pub colour_map: Option<&'a SampleGrid>,
    pub metadata: &'a [(String, String)],
    /// Charts 1 … C − 1 of a multi-chart file (one per further part of a mesh, §2.1): each an image in the same
    /// frame and bit depth as `image`, with its own sideband. Such a file carries no attribute images, and a byte
    /// budget is shared among all charts by rate-distortion (§9).
    pub extra_charts: &'a [ChartInput<'a>],
}

/// A further chart to encode.
#[derive(Debug, Clone, Copy)]
pub struct ChartInput<'a> {
    pub image: &'a GeometryImage,
    pub sideband: Option<&'a Sideband>,
}

impl<'a> EncodeInput<'a> {
    pub fn new(image: &'a GeometryImage) -> Self {
        EncodeInput {
            image,
            sideband: None,
            normal_map: None,
            colour_map: None,
            metadata: &[],
            extra_charts: &[],
        }
    }

    /// Every chart: `image` and `sideband` first, then `extra_charts`.
    fn charts(&self) -> Vec<ChartInput<'a>> {
        std::iter::once(ChartInput {
            image: self.image,
            sideband: self.sideband,
        })
        .chain(self.extra_charts.iter().copied())
        .collect()
    }
}

/// Encodes a file. Errors name the problem: a sideband for another size, a budget below the fixed overhead, ...
pub fn encode(input: &EncodeInput<'_>, opts: &EncodeOptions) -> Result<Vec<u8>> {
    Ok(encode_file(input, opts, false)?.bytes)
}

/// A file with the geometry samples it decodes to.
#[derive(Debug, Clone)]
pub struct EncodedFile {
    pub bytes: Vec<u8>,
    /// Chart 0's 12-bit samples as a decoder reconstructs them from `bytes` (`decode(&bytes)?.image.grid`), or
    /// None for a file of several charts.
    pub decoded: Option<SampleGrid>,
}

/// `encode`, and what the geometry decodes to, found from the encoder's own state at the end of the stream: an
/// inverse transform instead of a whole decode, for a caller that reports the image's quality.
pub fn encode_and_reconstruct(
    input: &EncodeInput<'_>,
    opts: &EncodeOptions,
) -> Result<EncodedFile> {
    encode_file(input, opts, true)
}

fn encode_file(
    input: &EncodeInput<'_>,
    opts: &EncodeOptions,
    want_decoded: bool,
) -> Result<EncodedFile> {
    let n = input.image.n();
    if n > container::header::MAX_N {
        return param(format!(
            "grid size {n} is over the format's limit of {}",
            container::header::MAX_N
        ));
    }
    input.image.frame.validate().map_err(Error::Parameter)?;
    let charts = input.charts();
    if charts.len() as u64 > container::header::MAX_CHARTS {
        return param(format!(
            "{} charts is over the format's limit of {}",
            charts.len(),
            container::header::MAX_CHARTS
        ));
    }
    for (k, c) in charts.iter().enumerate() {
        let what = if charts.len() > 1 {
            format!("chart {k}: ")
        } else {
            String::new()
        };
        let cn = c.image.n();
        if cn > container::header::MAX_N {
            return param(format!(
                "{what}grid size {cn} is over the format's limit of {}",
                container::header::MAX_N
            ));
        }
        if c.image.frame != input.image.frame
            || c.image.grid.bit_depth() != input.image.grid.bit_depth()
        {
            return param(format!(
                "{what}the charts of one file share one frame and bit depth (§3)"
            ));
        }
        if let Some(s) = c.sideband {
            if s.n() != cn {
                return param(format!(
                    "{what}the sideband is for a {0}×{0} image, the image is {cn}×{cn}",
                    s.n()
                ));
            }
        }
    }
    if charts.len() > 1 && (input.normal_map.is_some() || input.colour_map.is_some()) {
        return param(
            "a file of several charts carries no normal map or base colour image in this version (§2.1)",
        );
    }
    if let Some(nm) = input.normal_map {
        if nm.bit_depth() < 8 {
            return param(format!(
                "normal maps need 8 or more bits, not {}",
                nm.bit_depth()
            ));
        }
    }
    if let Some(c) = input.colour_map {
        if c.bit_depth() != 8 {
            return param(format!(
                "base colour images are 8-bit, not {}",
                c.bit_depth()
            ));
        }
    }
    opts.validate()?;
    container::validate_metadata(input.metadata)?;
    let mut copts = opts.coder;
    let budget = match opts.rate {
        Rate::Lossless => {
            copts.filter = Filter::LeGall53;
            None
        }
        Rate::Full => None,
        Rate::Bytes(b) => Some(b),
        Rate::Bpp(r) => {
            if !(r.is_finite() && r > 0.0) {
                return param(format!("bits per sample {r} must be positive"));
            }
            let samples: usize = charts.iter().map(|c| c.image.n().pow(2)).sum();
            Some((r * samples as f64 / 8.0).floor() as usize)
        }
    };
    let mut copts_check = copts;
    if copts_check.filter == Filter::LeGall53 {
        copts_check.step = 1.0;
    }
    if !container::header::step_representable(copts_check.step) {
        return param(format!(
            "quantizer step {} must be a power of two or an f32",
            copts.step
        ));
    }
    // The header as it will be written, but for the bit-plane count (a fixed-width field): its size is known now.
    let provisional = |n: usize, filter, levels: Option<usize>, bit_depth| StreamParams {
        n,
        bit_depth,
        filter,
        levels: levels.unwrap_or_else(|| crate::wavelet::default_levels(n)),
        planes: 0,
        step: if filter == Filter::LeGall53 {
            1.0
        } else {
            copts.step
        },
        // Fixed-width fields too.
        recon_offset: copts.recon_offset.unwrap_or(160),
        contexts: copts.contexts,
        frame_levels: 0,
        // The weight's field has a fixed width: any value gives the header's size.
        tangent_weight: copts.tangent_weight.unwrap_or(7).min(15),
    };
    let chart_params = |n: usize| StreamParams {
        frame_levels: if copts.filter == Filter::Cdf97 {
            copts.frame_levels.min(
                copts
                    .levels
                    .unwrap_or_else(|| crate::wavelet::default_levels(n)),
            ) as u8
        } else {
            0
        },
        ..provisional(n, copts.filter, copts.levels, input.image.grid.bit_depth())
    };
    let header = GeometryHeader {
        version: container::header::FORMAT_VERSION,
        stream: chart_params(n),
        frame: input.image.frame,
        sideband: input.sideband.cloned(),
        extra_charts: input
            .extra_charts
            .iter()
            .map(|c| container::ChartHeader {
                stream: chart_params(c.image.n()),
                sideband: c.sideband.cloned(),
            })
            .collect(),
    };
    // Under a byte budget each attribute image gets its share, or is left out when that share cannot hold a
    // segment (the colour first, then the normal map).
    let mut attributes: Vec<(AttributeKind, &SampleGrid, f64)> = [
        (
            AttributeKind::NormalMap,
            input.normal_map,
            opts.normal_share,
        ),
        (
            AttributeKind::BaseColour,
            input.colour_map,
            opts.colour_share,
        ),
    ]
    .into_iter()
    .filter_map(|(k, g, share)| g.map(|g| (k, g, share)))
    .collect();
    let split = |attributes: &[(AttributeKind, &SampleGrid, f64)]| -> Result<(Option<usize>, Vec<Option<usize>>)> {
        let params: Vec<(AttributeKind, StreamParams)> = attributes
            .iter()
            .map(|(k, g, _)| {
                let depth = match k {
                    AttributeKind::BaseColour => 9,
                    AttributeKind::NormalMap => g.bit_depth(),
                };
                (*k, provisional(g.n(), copts.filter, None, depth))
            })
            .collect();
        let refs: Vec<(AttributeKind, &StreamParams)> = params.iter().map(|(k, p)| (*k, p)).collect();
        let fixed = container::fixed_size(&header, input.metadata, &refs);
        let Some(b) = budget else {
            return Ok((None, vec![None; attributes.len()]));
        };
        // The smallest useful stream: one segment with a few bytes of payload.
        let min = fixed + crate::stream::segment_file_bytes(1, 4);
        if b < min {
            return Err(Error::BudgetTooSmall { budget: b, min });
        }
        let data = b - fixed;
        let shares: Vec<Option<usize>> = attributes
            .iter()
            .map(|(_, _, share)| Some((data as f64 * share.clamp(0.0, 0.9)) as usize))
            .collect();
        let taken: usize = shares.iter().flatten().sum();
        Ok((Some(data - taken), shares))
    };
    let (geo_budget, attribute_budgets) = loop {
        let (geo, budgets) = split(&attributes)?;
        match budgets
            .iter()
            .rposition(|b| b.is_some_and(|b| b < crate::stream::segment_file_bytes(1, 8)))
        {
            Some(i) => {
                attributes.remove(i);
            }
            None => break (geo, budgets),
        }
    };
    let (streams, segments, decoded) = encode_charts(&charts, &copts, geo_budget, want_decoded)?;
    let mut coded = Vec::with_capacity(attributes.len());
    for ((kind, grid, _), budget) in attributes.iter().zip(attribute_budgets) {
        let mut aopts = copts;
        aopts.levels = None;
        // Normals and colours are not a surface: no local frames.
        aopts.frame_levels = 0;
        let (p, segs) = match kind {
            AttributeKind::BaseColour => coder::encode_grid(&grid.rgb_to_ycocg(), &aopts, budget)?,
            AttributeKind::NormalMap => coder::encode_grid(grid, &aopts, budget)?,
        };
        coded.push((*kind, p, segs));
    }
    let attribute_parts: Vec<(AttributeKind, StreamParams, &[crate::stream::Segment])> = coded
        .iter()
        .map(|(k, p, s)| (*k, *p, s.as_slice()))
        .collect();
    let mut streams = streams.into_iter();
    let header = GeometryHeader {
        stream: streams.next().expect("at least one chart"),
        extra_charts: header
            .extra_charts
            .into_iter()
            .zip(streams)
            .map(|(c, stream)| container::ChartHeader { stream, ..c })
            .collect(),
        ..header
    };
    let bytes = container::write_file(&FileParts {
        header,
        metadata: input.metadata,
        geometry: &segments,
        attributes: &attribute_parts,
    });
    if let Some(b) = budget {
        debug_assert!(
            bytes.len() <= b,
            "{} bytes over a budget of {b}",
            bytes.len()
        );
    }
    Ok(EncodedFile { bytes, decoded })
}

/// A geometry segment with the index of its chart.
type ChartSegment = (usize, crate::stream::Segment);

/// Codes every chart's geometry within `budget` file bytes of segments together (§9, rate allocation across
/// charts): each chart's whole stream is coded once to see what each of its planes costs, the lowest plane that
/// every chart can finish within the budget is found, and what is left is shared in proportion to the cost of each
/// chart's next plane. Returns each chart's stream parameters and all segments in file order (by the plane each
/// starts in, highest first, then by chart).
/// With `want_decoded`, also the samples a single chart's stream decodes to (None for several charts).
fn encode_charts(
    charts: &[ChartInput<'_>],
    copts: &CoderOptions,
    budget: Option<usize>,
    want_decoded: bool,
) -> Result<(Vec<StreamParams>, Vec<ChartSegment>, Option<SampleGrid>)> {
    if charts.len() == 1 {
        let c =
            coder::encode_grid_traced(&charts[0].image.grid, copts, budget, None, want_decoded)?;
        let segments = c.segments.into_iter().map(|s| (0, s)).collect();
        return Ok((vec![c.params], segments, c.decoded));
    }
    // One weight and one offset for every chart, from the whole budget: the charts are first coded whole, and the budget is split
    // by what those streams cost.
    let samples = charts.iter().map(|c| c.image.n() * c.image.n()).sum();
    let copts = &CoderOptions {
        tangent_weight: Some(
            copts
                .tangent_weight
                .unwrap_or_else(|| coder::default_tangent_weight(budget, samples)),
        ),
        recon_offset: Some(copts.recon_offset.unwrap_or_else(|| {
            let n = charts.iter().map(|c| c.image.n()).max().unwrap_or(0);
            coder::default_recon_offset(budget, samples, n)
        })),
        ..*copts
    };
    let code = |k: usize, b: Option<usize>| {
        coder::encode_grid_traced(&charts[k].image.grid, copts, b, Some(k), false)
    };
    let mut coded: Vec<coder::TracedStream> = (0..charts.len())
        .map(|k| code(k, None))
        .collect::<Result<_>>()?;
    let whole: usize = coded
        .iter()
        .enumerate()
        .flat_map(|(k, c)| {
            c.segments.iter().map(move |s| {
                crate::stream::chart_segment_file_bytes(Some(k), s.decisions, s.payload.len())
            })
        })
        .sum();
    if let Some(b) = budget.filter(|&b| whole > b) {
        // File bytes of chart c's stream once plane p is done (0 above its top plane).
        let at = |c: &coder::TracedStream, p: usize| -> usize {
            c.plane_ends
                .iter()
                .find(|&&(q, _)| q == p)
                .map_or(0, |&(_, bytes)| bytes)
        };
        let top = coded
            .iter()
            .map(|c| usize::from(c.params.planes))
            .max()
            .unwrap_or(0);
        // The lowest plane every chart finishes within the budget; `top` when not even the highest fits.
        let mut done = top;
        for p in (0..top).rev() {
            if coded.iter().map(|c| at(c, p)).sum::<usize>() > b {
                break;
            }
            done = p;
        }
        let base: Vec<usize> = coded
            .iter()
            .map(|c| if done < top { at(c, done) } else { 0 })
            .collect();
        let next_plane = if done < top {
            done.checked_sub(1)
        } else {
            top.checked_sub(1)
        };
        let next: Vec<usize> = match next_plane {
            Some(p) => coded
                .iter()
                .zip(&base)
                .map(|(c, &b0)| at(c, p).saturating_sub(b0))
                .collect(),
            None => vec![0; coded.len()],
        };
        let left = b.saturating_sub(base.iter().sum());
        let next_total: usize = next.iter().sum();
        let shares: Vec<usize> = base
            .iter()
            .zip(&next)
            .map(|(&b0, &nx)| {
                b0 + if next_total > 0 {
                    (left as u128 * nx as u128 / next_total as u128) as usize
                } else {
                    0
                }
            })
            .collect();
        coded = shares
            .iter()
            .enumerate()
            .map(|(k, &share)| code(k, Some(share)))
            .collect::<Result<_>>()?;
    }
    let params = coded.iter().map(|c| c.params).collect();
    let mut segments: Vec<(usize, usize, crate::stream::Segment)> = coded
        .into_iter()
        .enumerate()
        .flat_map(|(k, c)| {
            c.segment_planes
                .into_iter()
                .zip(c.segments)
                .map(move |(p, s)| (p, k, s))
        })
        .collect();
    // Stable: each chart's segments keep their stream order (their planes never rise).
    segments.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
    Ok((
        params,
        segments.into_iter().map(|(_, k, s)| (k, s)).collect(),
        None,
    ))
}
