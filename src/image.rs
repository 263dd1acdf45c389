//! Sample grids: the n×n, three-channel integer images that the coder works on, and the frame that maps geometry
//! samples to world coordinates.

use crate::error::{param, Result};

/// An n×n grid of three-channel unsigned samples of `bit_depth` bits, in raster order (index j·n + i).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SampleGrid {
    n: usize,
    bit_depth: u8,
    samples: Vec<[u16; 3]>,
}

/// Offset of the chroma channels of a coded base colour image: Co and Cg of 8-bit RGB lie in −255…255.
const CHROMA_OFFSET: i32 = 256;

impl SampleGrid {
    /// 8-bit sRGB as coded in a base colour stream (`spec/gim.md` §8): YCoCg-R, the reversible integer lifting of
    /// RGB into luma and two chroma channels, at 9 bits (Y, Co + 256, Cg + 256). Decorrelating the channels lets
    /// the coder spend its bits on luma, where the eye and the texture's detail are.
    pub(crate) fn rgb_to_ycocg(&self) -> SampleGrid {
        let samples = self
            .samples
            .iter()
            .map(|&[r, g, b]| {
                let (r, g, b) = (i32::from(r), i32::from(g), i32::from(b));
                let co = r - b;
                let t = b + (co >> 1);
                let cg = g - t;
                let y = t + (cg >> 1);
                [y, co + CHROMA_OFFSET, cg + CHROMA_OFFSET].map(|v| v as u16)
            })
            .collect();
        SampleGrid {
            n: self.n,
            bit_depth: 9,
            samples,
        }
    }

    /// The inverse of `rgb_to_ycocg`, exact on what it produced; decoded (lossy) values are clamped to 8-bit RGB.
    pub(crate) fn ycocg_to_rgb(&self) -> SampleGrid {
        let samples = self
            .samples
            .iter()
            .map(|&[y, co, cg]| {
                let (y, co, cg) = (
                    i32::from(y),
                    i32::from(co) - CHROMA_OFFSET,
                    i32::from(cg) - CHROMA_OFFSET,
                );
                let t = y - (cg >> 1);
                let g = cg + t;
                let b = t - (co >> 1);
                let r = b + co;
                [r, g, b].map(|v| v.clamp(0, 255) as u16)
            })
            .collect();
        SampleGrid {
            n: self.n,
            bit_depth: 8,
            samples,
        }
    }

    pub fn new(n: usize, bit_depth: u8, samples: Vec<[u16; 3]>) -> Result<Self> {
        if n < 2 {
            return param(format!("grid size n = {n}: must be at least 2"));
        }
        if !(1..=16).contains(&bit_depth) {
            return param(format!("bit depth {bit_depth}: must be 1 to 16"));
        }
        if samples.len() != n * n {
            return param(format!(
                "{} samples given for a {n}×{n} grid",
                samples.len()
            ));
        }
        let max = max_sample(bit_depth);
        if let Some(bad) = samples.iter().flatten().find(|&&v| v > max) {
            return param(format!(
                "sample value {bad} does not fit in {bit_depth} bits"
            ));
        }
        Ok(SampleGrid {
            n,
            bit_depth,
            samples,
        })
    }

    /// Samples a side.
    pub fn n(&self) -> usize {
        self.n
    }

    pub fn bit_depth(&self) -> u8 {
        self.bit_depth
    }

    /// The samples in raster order (index j·n + i), each below 2^bit_depth.
    pub fn samples(&self) -> &[[u16; 3]] {
        &self.samples
    }

    pub fn into_samples(self) -> Vec<[u16; 3]> {
        self.samples
    }

    /// Moves the grid out, leaving an empty one (n = 0) that only a value about to be dropped may hold.
    pub(crate) fn take(&mut self) -> SampleGrid {
        let empty = SampleGrid {
            n: 0,
            bit_depth: self.bit_depth,
            samples: Vec::new(),
        };
        std::mem::replace(self, empty)
    }

    pub fn get(&self, i: usize, j: usize) -> [u16; 3] {
        self.samples[j * self.n + i]
    }

    /// CRC-32 of the samples in raster order, channels in order, each as u16 little-endian: the conformance hash
    /// of `spec/gim.md` §6.5.
    pub fn conformance_hash(&self) -> u32 {
        conformance_hash(&[self])
    }
}

/// The conformance hash of several grids (the charts of one file, §6.5): CRC-32 of their samples one grid after
/// another, each in raster order, channels x, y, z, as u16 little-endian.
pub fn conformance_hash(grids: &[&SampleGrid]) -> u32 {
    let mut h = crate::crc::Crc32::new();
    for g in grids {
        for s in &g.samples {
            for v in s {
                h.update(&v.to_le_bytes());
            }
        }
    }
    h.finalize()
}

/// The smallest value ≥ `v` of the compact scale form: an f32 whose low 8 mantissa bits are zero.
fn compact_scale_up(v: f64) -> f64 {
    let mut b = (v as f32).to_bits();
    if f64::from(f32::from_bits(b)) < v {
        b += 1;
    }
    if b & 0xFF != 0 {
        b = (b | 0xFF) + 1;
    }
    f64::from(f32::from_bits(b))
}

pub(crate) fn max_sample(bit_depth: u8) -> u16 {
    ((1u32 << bit_depth) - 1) as u16
}

/// `x.round().clamp(0, max) as u16` (round half away from zero, NaN to 0) without the libm call that `round` is on
/// the baseline x86-64 target and without a float-to-integer conversion, whose saturation fix-ups kept the loops over
/// samples one lane at a time: adding 2^52 puts the nearest integer in the low bits of the mantissa, and every step is
/// exact for 0 ≤ x ≤ max < 2^16. (x + 0.5 truncated is not: 0.5 − 2^−54 gives 1.)
#[inline]
pub(crate) fn round_sample(x: f64, max: u16) -> u16 {
    const TWO_52: f64 = 4_503_599_627_370_496.0;
    let x = x.max(0.0).min(f64::from(max));
    let nearest = (x + TWO_52) - TWO_52;
    let floor = nearest - if nearest > x { 1.0 } else { 0.0 };
    let rounded = floor + if x - floor >= 0.5 { 1.0 } else { 0.0 };
    (rounded + TWO_52).to_bits() as u16
}

/// Maps integer samples to world coordinates: `origin + scale · sample`, one scale for all three axes so that
/// image-domain squared error is proportional to 3-D squared error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    pub origin: [f64; 3],
    pub scale: f64,
}

impl Frame {
    /// The frame that spans the bounding box of `points` with the full range of `bit_depth`-bit samples along the
    /// longest axis.
    pub fn fit(points: &[[f64; 3]], bit_depth: u8) -> Result<Frame> {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in points {
            for a in 0..3 {
                if !p[a].is_finite() {
                    return param(format!("non-finite coordinate {} in geometry", p[a]));
                }
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
        if points.is_empty() {
            return param("no points to fit a frame to");
        }
        let extent = (0..3).map(|a| hi[a] - lo[a]).fold(0.0, f64::max);
        let max = f64::from(max_sample(bit_depth));
        // One step of slack, so that the box still fits after the origin is moved onto the scale's grid; the scale
        // rounded up to the `HEAD`'s compact form (§3), so the frame costs a few bytes instead of 32.
        let scale = if extent > 0.0 && max > 1.0 {
            compact_scale_up(extent / (max - 1.0))
        } else {
            1.0
        };
        // The box centred in the sample range, the origin a whole number of steps: centred meshes get origins that
        // code in a few bits.
        let origin = [0, 1, 2].map(|a| {
            let centre = 0.5 * (lo[a] + hi[a]);
            (centre / scale - 0.5 * max + 0.5).floor() * scale
        });
        Ok(Frame { origin, scale })
    }

    /// The compact form of §3, when the frame has one: the scale's top 24 bits as an f32 and each origin as a whole
    /// number e of steps from −2^(bit_depth−1)·scale.
    pub fn compact(&self, bit_depth: u8) -> Option<(u32, [i64; 3])> {
        let s32 = self.scale as f32;
        if f64::from(s32) != self.scale || s32.to_bits() & 0xFF != 0 || s32.to_bits() >> 31 != 0 {
            return None;
        }
        let half = f64::from(1u32 << (bit_depth - 1));
        let mut e = [0i64; 3];
        for a in 0..3 {
            let steps = self.origin[a] / self.scale;
            if steps.fract() != 0.0
                || steps.abs() >= (1u64 << 52) as f64
                || steps * self.scale != self.origin[a]
            {
                return None;
            }
            e[a] = (steps + half) as i64;
        }
        Some((s32.to_bits() >> 8, e))
    }

    /// The frame a compact form stands for.
    pub fn from_compact(scale_hi: u32, e: [i64; 3], bit_depth: u8) -> Frame {
        let scale = f64::from(f32::from_bits(scale_hi << 8));
        let half = i64::from(1u32 << (bit_depth - 1));
        Frame {
            origin: e.map(|v| (v - half) as f64 * scale),
            scale,
        }
    }

    pub fn validate(&self) -> std::result::Result<(), String> {
        if !self.origin.iter().all(|v| v.is_finite()) {
            return Err("frame origin is not finite".into());
        }
        if !(self.scale.is_finite() && self.scale > 0.0) {
            return Err(format!(
                "frame scale {} must be finite and positive",
                crate::error::Num(self.scale)
            ));
        }
        Ok(())
    }

    pub fn to_world(&self, s: [u16; 3]) -> [f64; 3] {
        [0, 1, 2].map(|a| self.origin[a] + self.scale * f64::from(s[a]))
    }

    /// Nearest sample value of a world point, clamped to the representable range.
    pub fn quantize(&self, p: [f64; 3], bit_depth: u8) -> [u16; 3] {
        let max = max_sample(bit_depth);
        [0, 1, 2].map(|a| round_sample((p[a] - self.origin[a]) / self.scale, max))
    }
}

/// A geometry image: 12-bit [x, y, z] samples and the frame that places them in the world.
#[derive(Debug, Clone, PartialEq)]
pub struct GeometryImage {
    pub grid: SampleGrid,
    pub frame: Frame,
    /// A decoded lossy image's values before rounding to samples, in sixteenths of a sample (`spec/gim.md` §9:
    /// 16·v rounded, clamped to 0…16·max), which `positions` then uses: rounding adds up to half a sample of
    /// error the decoded coefficients do not have, most of the error near lossless (+1.1 … +1.3 dB of mesh PSNR at
    /// 2 bits per sample on a 513² image). `None` for images that are exactly their samples.
    pub fine: Option<Vec<[u16; 3]>>,
}

impl GeometryImage {
    /// Quantizes world positions (raster order, n×n) to `bit_depth` bits in the frame of their bounding box.
    pub fn from_positions(n: usize, positions: &[[f64; 3]], bit_depth: u8) -> Result<Self> {
        if positions.len() != n * n {
            return param(format!(
                "{} positions given for a {n}×{n} grid",
                positions.len()
            ));
        }
        let frame = Frame::fit(positions, bit_depth)?;
        Self::in_frame(n, positions, frame, bit_depth)
    }

    /// The image of `positions` in a given frame (positions outside it are clamped to the sample range).
    pub fn in_frame(n: usize, positions: &[[f64; 3]], frame: Frame, bit_depth: u8) -> Result<Self> {
        if positions.len() != n * n {
            return param(format!(
                "{} positions given for a {n}×{n} grid",
                positions.len()
            ));
        }
        frame.validate().map_err(crate::Error::Parameter)?;
        let samples = positions
            .iter()
            .map(|&p| frame.quantize(p, bit_depth))
            .collect();
        Ok(GeometryImage {
            grid: SampleGrid::new(n, bit_depth, samples)?,
            frame,
            fine: None,
        })
    }

    pub fn n(&self) -> usize {
        self.grid.n
    }

    /// World positions in raster order: from the fine values where there are some, else from the samples.
    pub fn positions(&self) -> Vec<[f64; 3]> {
        if let Some(fine) = self
            .fine
            .as_ref()
            .filter(|f| f.len() == self.grid.samples.len())
        {
            let frame = Frame {
                origin: self.frame.origin,
                scale: self.frame.scale / 16.0,
            };
            return fine.iter().map(|&f| frame.to_world(f)).collect();
        }
        self.grid
            .samples
            .iter()
            .map(|&s| self.frame.to_world(s))
            .collect()
    }
}

/// Image-domain PSNR between two grids of the same shape: 20·log10(peak / rmse) over all 3n² samples, with peak
/// the largest sample value. `f64::INFINITY` when they are equal.
pub fn image_psnr(a: &SampleGrid, b: &SampleGrid) -> f64 {
    assert_eq!(
        a.samples.len(),
        b.samples.len(),
        "image_psnr needs grids of the same size"
    );
    let mut se = 0.0f64;
    for (x, y) in a.samples.iter().zip(&b.samples) {
        for c in 0..3 {
            let d = f64::from(x[c]) - f64::from(y[c]);
            se += d * d;
        }
    }
    let mse = se / (3 * a.samples.len()) as f64;
    if mse == 0.0 {
        return f64::INFINITY;
    }
    20.0 * (f64::from(max_sample(a.bit_depth)) / mse.sqrt()).log10()
}

#[cfg(test)]
mod tests {
    use super::round_sample;

    /// The branch-free rounding is `round` clamped, on halves, near halves, powers of two and out of range.
    #[test]
    fn round_sample_rounds_half_away_from_zero() {
        let reference = |x: f64, max: u16| {
            if x.is_nan() {
                0
            } else {
                x.round().clamp(0.0, f64::from(max)) as u16
            }
        };
        let mut xs = vec![
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            -0.0,
            -0.5,
            -1e9,
            1e9,
        ];
        for k in 0..70_000u32 {
            let k = f64::from(k);
            for d in [0.0, 0.5, -0.5, 0.25, 0.75] {
                let x = k + d;
                xs.extend([x, x.next_up(), x.next_down()]);
            }
        }
        let mut seed = 1u64;
        for _ in 0..200_000 {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            xs.push((seed >> 11) as f64 / (1u64 << 53) as f64 * 70_000.0 - 10.0);
        }
        for &x in &xs {
            for max in [4095, 65520, 65535, 255] {
                assert_eq!(round_sample(x, max), reference(x, max), "{x:e} {max}");
            }
        }
    }
}
