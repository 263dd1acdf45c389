//! The embedded coder (`spec/gim.md` §6–§7): centring, wavelet transform, dead-zone bit-plane quantization and
//! context-modelled binary range coding of a three-channel sample grid, split into independently checksummed
//! segments. One scan routine drives both the encoder and the decoder, so the two cannot drift apart.

pub mod bands;
pub mod context;
mod frames;

use crate::entropy::{BitModel, RangeDecoder, RangeEncoder};
use crate::error::{param, Error, FormatError, Result};
use crate::image::{max_sample, round_sample, SampleGrid};
use crate::stream::{chart_segment_file_bytes, Filter, Segment, SegmentRef, StreamParams};
use crate::wavelet;
use bands::{band_layout, Band};
use context::{ContextLayout, Neighbourhood};
use frames::{Frames, LevelFrames};

/// The most levels a stream can have, so "every level" for `CoderOptions::frame_levels`.
pub const MAX_FRAME_LEVELS: usize = 31;

/// Options of the coefficient coder.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct CoderOptions {
    pub filter: Filter,
    /// `None`: `wavelet::default_levels(n)`.
    pub levels: Option<usize>,
    /// Finest quantizer step for 9/7, in coefficient units (sample units, the transform being near-orthonormal).
    pub step: f64,
    /// Reconstruction point δ·256 inside a quantizer bin; `None`: chosen by the budget and size, 0.625, and on grids
    /// of 257² and smaller from half a bit per grid sample of geometry up, 1/16 more per doubling of the rate, to
    /// 0.875 at 8; with a budget on larger grids 0.5625.
    pub recon_offset: Option<u8>,
    pub contexts: bool,
    /// Finest levels coded in local frames (§6.8; clamped to the level count, ignored by 5/3).
    pub frame_levels: usize,
    /// Tangential weight (k + 1)/16 of framed levels; `None`: chosen by the budget, 0.5 (k = 7) below 3/4 bit per
    /// grid sample of geometry and without a budget, 0.375 (k = 5) from there up.
    pub tangent_weight: Option<u8>,
    /// Target payload bytes of one segment; segments are cut at decision boundaries once this is reached.
    pub segment_bytes: usize,
}

with_setters!(CoderOptions {
    with_filter => filter: Filter,
    with_levels => levels: Option<usize>,
    with_step => step: f64,
    with_recon_offset => recon_offset: Option<u8>,
    with_contexts => contexts: bool,
    with_frame_levels => frame_levels: usize,
    with_tangent_weight => tangent_weight: Option<u8>,
    with_segment_bytes => segment_bytes: usize,
});

impl Default for CoderOptions {
    fn default() -> Self {
        CoderOptions {
            filter: Filter::Cdf97,
            levels: None,
            // 1/16 of a sample step: fine enough that the full 9/7 stream is longer than the lossless one, so any
            // byte budget below the lossless size is filled.
            step: 1.0 / 16.0,
            recon_offset: None,
            contexts: true,
            // Every level in local frames: +0.9 dB of mesh PSNR on the corpus at 0.05 to 1 bit per sample
            // (`examples/coder_ablation`).
            frame_levels: MAX_FRAME_LEVELS,
            tangent_weight: None,
            segment_bytes: 8192,
        }
    }
}

/// The tangential weight k ((k + 1)/16) for `budget` bytes of geometry over `samples` grid samples: 0.5 below 3/4
/// bit per sample (and without a budget), 0.375 from there up, where the normal components' precision is worth more
/// than the tangents'. On the corpus (`examples/coder_ablation`, 257²) 0.375 gains 0.12 dB on average at 1 bit per
/// sample and 0.09 at 2 (−0.06 … +0.43), and loses 0.05 at 0.5 and 0.2 at 0.1; the threshold lies between.
pub(crate) fn default_tangent_weight(budget: Option<usize>, samples: usize) -> u8 {
    match budget {
        Some(b) if b.saturating_mul(32) >= samples.saturating_mul(3) => 5,
        _ => 7,
    }
}

/// The reconstruction offset δ·256 for `budget` bytes of geometry over `samples` grid samples, the largest image
/// being n×n: 0.625, and on grids of 257² and smaller, from half a bit per sample up, 1/16 more per doubling of the
/// rate, to 0.875 at 8; 0.5625 on larger grids. A coarse grid's triangles cut across the curved surface, and once
/// the coefficients are fine enough for that to be most of the error, reconstructing them further out (larger
/// detail) brings the triangles closer to it. Measured on the corpus (mesh PSNR, the paper's metric;
/// `reports/recon-offset.md`): over a fixed 0.625 the schedule gains −0.01 … +0.30 dB at 257² and 2 bits per sample,
/// +0.15 … +0.28 at 4, and +0.34 … +0.55 at 129² and 4 (its worst: −0.23, the horse at 129² and 2); at 513², whose
/// triangles lie closer to the surface, 0.5625 gains −0.11 … +0.20 dB over 0.625 at 0.05 to 4 bits per sample (on
/// average +0.02; the horse +0.12 … +0.20 from 0.05 to 0.25). Below half a bit per sample at 257² the best offset
/// differs from mesh to mesh around 0.625. Without a budget (a full stream) it is 0.625 at any size.
pub(crate) fn default_recon_offset(budget: Option<usize>, samples: usize, n: usize) -> u8 {
    let Some(b) = budget else {
        return 160;
    };
    if n > 257 {
        return 144;
    }
    let bps = b as f64 * 8.0 / samples.max(1) as f64;
    if bps <= 0.5 {
        return 160;
    }
    (160.0 + 16.0 * (2.0 * bps).log2()).round().min(224.0) as u8
}

const SIG: u8 = 1;
const NEG: u8 = 2;
const REFINED: u8 = 4;

/// Decoder-side coefficient state of one channel (also kept by the encoder, which must see what the decoder sees).
#[derive(Debug, Clone)]
struct Coefs {
    flags: Vec<u8>,
    mag: Vec<u32>,
    lsb: Vec<u8>,
    /// Significant neighbours inside the band, kept up to date as coefficients become significant so that a
    /// context costs one load: bits 0–1 horizontal (0–2), 2–3 vertical (0–2), 4–6 diagonal (0–4).
    nb: Vec<u8>,
    /// Sums of the neighbours' signs (+1 positive, −1 negative), plus 2: bits 0–2 horizontal, 3–5 vertical.
    nb_sign: Vec<u8>,
    /// Per block (indexed like `ScanState::block_active`), bit 8·y + x of block position (x, y): the coefficient
    /// has a significant neighbour (`nb` ≠ 0), so that the significance propagation pass visits only those.
    near: Vec<u64>,
    /// Per block, the same bits of the significant coefficients, for the refinement pass.
    sig: Vec<u64>,
    /// Per block, the same bits of the coefficients the significance propagation pass of this plane coded (and
    /// left insignificant), which the cleanup pass skips; cleared as the cleanup pass leaves the block.
    seen: Vec<u64>,
}

impl Coefs {
    fn new(len: usize, blocks: usize) -> Self {
        Coefs {
            flags: vec![0; len],
            mag: vec![0; len],
            lsb: vec![0; len],
            nb: vec![0; len],
            nb_sign: vec![2 | 2 << 3; len],
            near: vec![0; blocks],
            sig: vec![0; blocks],
            seen: vec![0; blocks],
        }
    }

    #[inline]
    fn is_significant(&self, i: usize) -> bool {
        self.flags[i] & SIG != 0
    }

    /// Coefficient `i` became significant at `plane`, with its sign: q̂ = 2^plane.
    #[inline]
    fn set_significant(&mut self, i: usize, plane: usize, neg: bool) {
        self.flags[i] = SIG | if neg { NEG } else { 0 };
        self.mag[i] = 1 << plane;
        self.lsb[i] = plane as u8;
    }

    /// Bit `plane` of significant coefficient `i` is `r`.
    #[inline]
    fn refine(&mut self, i: usize, plane: usize, r: bool) {
        if r {
            self.mag[i] |= 1 << plane;
        }
        self.flags[i] |= REFINED;
        self.lsb[i] = plane as u8;
    }

    /// The coefficient at (x, y) of `band` (file index `idx`) has just become significant: its neighbours inside
    /// the band learn it.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn mark_significant(
        &mut self,
        idx: usize,
        x: usize,
        y: usize,
        band: &Band,
        block_start: usize,
        n: usize,
        neg: bool,
    ) {
        let bw = band.w.div_ceil(BLOCK);
        let (slot, bit) = block_bit(block_start, bw, x, y);
        self.sig[slot] |= bit;
        let (bx_in, by_in) = (x % BLOCK, y % BLOCK);
        if (1..BLOCK - 1).contains(&bx_in) && (1..BLOCK - 1).contains(&by_in) {
            // Inside its block: the 3×3 stencil in one shift. Bits past the band's edge name no coefficient, and
            // the pass that reads `near` masks them with the block's area.
            const STENCIL: u64 = 0b111 | 0b101 << BLOCK | 0b111 << (2 * BLOCK);
            self.near[slot] |= STENCIL << ((by_in - 1) * BLOCK + bx_in - 1);
        } else {
            for (dx, dy) in [
                (-1, -1),
                (0, -1),
                (1, -1),
                (-1, 0),
                (1, 0),
                (-1, 1),
                (0, 1),
                (1, 1),
            ] {
                let (nx, ny) = (x as isize + dx, y as isize + dy);
                if nx >= 0 && ny >= 0 && (nx as usize) < band.w && (ny as usize) < band.h {
                    let (slot, bit) = block_bit(block_start, bw, nx as usize, ny as usize);
                    self.near[slot] |= bit;
                }
            }
        }
        let (left, right, up, down) = (x > 0, x + 1 < band.w, y > 0, y + 1 < band.h);
        // Each biased sign sum stays in 0..=4, so adding ±1 never carries into the other field.
        let bump = |v: &mut u8, shift: u8| {
            if neg {
                *v -= 1 << shift;
            } else {
                *v += 1 << shift;
            }
        };
        if left {
            self.nb[idx - 1] += 1;
            bump(&mut self.nb_sign[idx - 1], 0);
        }
        if right {
            self.nb[idx + 1] += 1;
            bump(&mut self.nb_sign[idx + 1], 0);
        }
        for (row, present) in [(idx.wrapping_sub(n), up), (idx + n, down)] {
            if !present {
                continue;
            }
            self.nb[row] += 1 << 2;
            bump(&mut self.nb_sign[row], 3);
            if left {
                self.nb[row - 1] += 1 << 4;
            }
            if right {
                self.nb[row + 1] += 1 << 4;
            }
        }
    }
}

/// The block slot and the bit of band position (x, y) in the per-block masks (`Coefs::near`, `Coefs::sig`).
#[inline]
fn block_bit(block_start: usize, bw: usize, x: usize, y: usize) -> (usize, u64) {
    (
        block_start + (y / BLOCK) * bw + x / BLOCK,
        1 << ((y % BLOCK) * BLOCK + x % BLOCK),
    )
}

/// The bits (8·y + x) of a w×h block.
#[inline]
fn block_area(w: usize, h: usize) -> u64 {
    let row = (1u64 << w) - 1;
    (0..h).fold(0, |m, y| m | row << (y * BLOCK))
}

/// What only the encoder knows: the true magnitudes and signs.
struct Truth {
    q: [Vec<u32>; 3],
    neg: [Vec<bool>; 3],
    band_max: Vec<[u32; 3]>,
    /// Largest q of each block (indexed like `ScanState::block_active`), per channel.
    block_max: [Vec<u32>; 3],
    /// The transformed coefficients over Δ, kept only when levels are framed (rotated when their frames are fixed).
    coef: [Vec<f64>; 3],
    /// Per level: ⌊largest |c|/Δ of its detail vectors⌋, which bounds every rotated q.
    norm_q: Vec<u32>,
}

impl Truth {
    /// Rotates the coefficients of every band of `level` into its frames `lf`, once, when they are fixed, and
    /// recomputes the bands' and blocks' maxima.
    fn frame_level(
        &mut self,
        params: &StreamParams,
        bands: &[Band],
        block_start: &[usize],
        level: usize,
        lf: &LevelFrames,
    ) {
        let n = params.n;
        let w = frames::tangent_weight(params);
        for (bi, b) in bands.iter().enumerate() {
            if b.level != level || b.orient == bands::Orientation::LL {
                continue;
            }
            let bw = b.w.div_ceil(BLOCK);
            let nblocks = bw * b.h.div_ceil(BLOCK);
            for c in 0..3 {
                self.band_max[bi][c] = 0;
                self.block_max[c][block_start[bi]..block_start[bi] + nblocks].fill(0);
            }
            for y in 0..b.h {
                for x in 0..b.w {
                    let i = (b.y0 + y) * n + b.x0 + x;
                    let r = frames::rotate(
                        &lf.at(x, y),
                        w,
                        [self.coef[0][i], self.coef[1][i], self.coef[2][i]],
                    );
                    let slot = block_start[bi] + (y / BLOCK) * bw + x / BLOCK;
                    for c in 0..3 {
                        // Truncation is floor here (|r| ≥ 0), without a libm call.
                        let q = r[c].abs() as u32;
                        self.q[c][i] = q;
                        self.neg[c][i] = r[c] < 0.0;
                        self.band_max[bi][c] = self.band_max[bi][c].max(q);
                        self.block_max[c][slot] = self.block_max[c][slot].max(q);
                    }
                }
            }
        }
    }
}

/// A source or sink of binary decisions. `None` ends the scan: the budget is spent or the data ran out.
trait Decisions {
    fn code(&mut self, model: &mut BitModel, truth: impl FnOnce() -> bool) -> Option<bool>;
    /// Plane `p` has been coded whole.
    fn plane_done(&mut self, _p: usize) {}
}

/// Side of the square blocks whose activation flags let the scan skip insignificant regions (§6.7).
pub const BLOCK: usize = 8;

/// Where the scan of §6.7 stands between two decisions, so that a decoder can stop when a segment runs out and go
/// on when the next one arrives. The encoder starts from `ScanState::new` and never resumes.
#[derive(Debug, Clone)]
struct ScanState {
    /// Planes not yet finished; the current plane is `planes_left − 1`. Zero: the scan is complete.
    planes_left: usize,
    /// Pass of the current plane (§6.7): 0 significance propagation, 1 refinement, 2 cleanup.
    pass: u8,
    band: usize,
    /// Next channel whose band activation flag is to be coded (3: activation of this band is done).
    activation: usize,
    /// Block of the band, in raster order of blocks.
    block: usize,
    /// Next channel whose block activation flag is to be coded (3: done for this block).
    block_flag: usize,
    /// Position inside the block, raster order.
    pos: usize,
    c: usize,
    /// The significance decision at (pos, c) came out 1 and its sign is still to be coded.
    sign_pending: bool,
    /// Channels (bit c) whose block flag came out 1 at this block in this plane and that have not yet found the
    /// coefficient that made it 1: the decoder knows one of the remaining ones is significant.
    searching: u8,
    /// Band activation flags, kept across planes.
    active: Vec<[bool; 3]>,
    /// Block activation flags of every band (bit c for channel c), kept across planes; band b's blocks start at
    /// `block_start[b]`.
    block_active: Vec<u8>,
    block_start: Vec<usize>,
    /// The frames of the framed levels, fixed when a level's frame flag comes out 1.
    frames: Frames,
    /// Where the decoder's frames are computed.
    frames_worker: frames::FramesWorker,
}

impl ScanState {
    fn new(planes: u8, bands: &[Band], levels: usize) -> Self {
        let mut block_start = Vec::with_capacity(bands.len() + 1);
        let mut total = 0;
        for b in bands {
            block_start.push(total);
            total += b.w.div_ceil(BLOCK) * b.h.div_ceil(BLOCK);
        }
        block_start.push(total);
        ScanState {
            planes_left: usize::from(planes),
            pass: 0,
            band: 0,
            activation: 0,
            block: 0,
            block_flag: 0,
            pos: 0,
            c: 0,
            sign_pending: false,
            searching: 0,
            active: vec![[false; 3]; bands.len()],
            block_active: vec![0; total],
            block_start,
            frames: Frames::new(levels),
            frames_worker: frames::FramesWorker::default(),
        }
    }

    fn done(&self) -> bool {
        self.planes_left == 0
    }
}

/// The context of a block activation flag: active edge neighbours among the blocks of the same band (0, 1, 2+),
/// whether the parent block (same orientation, one level coarser) is active, and how many earlier channels have
/// this block active.
#[allow(clippy::too_many_arguments)]
#[inline]
fn block_context(
    state: &ScanState,
    bands: &[Band],
    bi: usize,
    bx: usize,
    by: usize,
    bw: usize,
    c: usize,
) -> (usize, usize, usize) {
    let band = &bands[bi];
    let bh = band.h.div_ceil(BLOCK);
    let base = state.block_start[bi];
    let act = |x: usize, y: usize| state.block_active[base + y * bw + x] >> c & 1 == 1;
    let mut nb = 0;
    if bx > 0 && act(bx - 1, by) {
        nb += 1;
    }
    if bx + 1 < bw && act(bx + 1, by) {
        nb += 1;
    }
    if by > 0 && act(bx, by - 1) {
        nb += 1;
    }
    if by + 1 < bh && act(bx, by + 1) {
        nb += 1;
    }
    let parent = match band.coarser.filter(|_| band.has_parent) {
        Some(pb) => {
            let p = &bands[pb];
            let (pw, ph) = (p.w.div_ceil(BLOCK), p.h.div_ceil(BLOCK));
            let (px, py) = ((bx / 2).min(pw - 1), (by / 2).min(ph - 1));
            usize::from(state.block_active[state.block_start[pb] + py * pw + px] >> c & 1 == 1)
        }
        None => 0,
    };
    let here = state.block_active[base + by * bw + bx];
    let cross = (0..c).filter(|&k| here >> k & 1 == 1).count();
    (nb.min(2), parent, cross)
}

/// The scan of `spec/gim.md` §6.7, from where `state` stands. Returns `Some(())` when every plane was coded;
/// `None` leaves `state` at the decision that could not be coded.
#[allow(clippy::too_many_arguments)]
fn scan<D: Decisions>(
    params: &StreamParams,
    bands: &[Band],
    layout: &ContextLayout,
    models: &mut [BitModel],
    coefs: &mut [Coefs; 3],
    mut truth: Option<&mut Truth>,
    io: &mut D,
    state: &mut ScanState,
) -> Option<()> {
    let n = params.n;
    let framed_levels = usize::from(params.frame_levels);
    while state.planes_left > 0 {
        let plane = state.planes_left - 1;
        let bit_of = |v: u32| (v >> plane) & 1 == 1;
        let passes = layout.contexts;
        while passes && state.pass < 2 {
            early_pass(
                params,
                bands,
                layout,
                models,
                coefs,
                truth.as_deref(),
                io,
                state,
                plane,
            )?;
            state.pass += 1;
        }
        while state.band < bands.len() {
            let bi = state.band;
            let band = &bands[bi];
            if band.is_empty() {
                state.band += 1;
                continue;
            }
            let level = band.level;
            if level > 0 && level <= framed_levels && !state.frames.is_framed(level) {
                // The frame flag F, once per plane at the level's first band: 1 when some detail vector of the
                // level has |c|/Δ ≥ 2^p. Until then every band of the level is all zero; from then on its
                // coefficients are coded in frames fixed now, and each rotated q is below 2^(p+1).
                let first = bands[..bi].iter().all(|b| b.level != level || b.is_empty());
                let on = first
                    && io.code(&mut models[layout.frame(level)], || {
                        truth.as_deref().unwrap().norm_q[level] >> plane != 0
                    })?;
                if !on {
                    state.band += 1;
                    continue;
                }
                // The encoder rotates with the frames at once; the decoder's scan goes on while they are made.
                let worker = if truth.is_none() {
                    Some(&mut state.frames_worker)
                } else {
                    None
                };
                let slot = frames::level_frames(params, bands, coefs, &state.frames, level, worker);
                if let Some(t) = truth.as_deref_mut() {
                    t.frame_level(params, bands, &state.block_start, level, slot.get());
                }
                state.frames.by_level[level] = Some(slot);
            }
            while state.activation < 3 {
                let c = state.activation;
                if !state.active[bi][c] {
                    let coarser = band.coarser.is_some_and(|cb| state.active[cb][c]);
                    let ctx = layout.activation(bi, c, coarser);
                    state.active[bi][c] = io.code(&mut models[ctx], || {
                        truth.as_deref().unwrap().band_max[bi][c] >> plane != 0
                    })?;
                }
                state.activation += 1;
            }
            let act = state.active[bi];
            if act.iter().any(|&a| a) {
                let parent_band = if band.has_parent {
                    band.coarser.map(|b| bands[b])
                } else {
                    None
                };
                let base_nb = Neighbourhood::for_band(band.level, band.orient);
                let bw = band.w.div_ceil(BLOCK);
                let nblocks = bw * band.h.div_ceil(BLOCK);
                while state.block < nblocks {
                    let (bx, by) = (state.block % bw, state.block / bw);
                    let bslot = state.block_start[bi] + state.block;
                    while state.block_flag < 3 {
                        let c = state.block_flag;
                        if act[c] && state.block_active[bslot] >> c & 1 == 0 {
                            let ctx = if layout.contexts {
                                let (nb, parent, cross) =
                                    block_context(state, bands, bi, bx, by, bw, c);
                                layout.block(band.level, c, nb, parent, cross)
                            } else {
                                layout.block_plain(bi, c, plane)
                            };
                            let on = io.code(&mut models[ctx], || {
                                truth.as_deref().unwrap().block_max[c][bslot] >> plane != 0
                            })?;
                            state.block_active[bslot] |= u8::from(on) << c;
                            state.searching |= u8::from(on) << c;
                        }
                        state.block_flag += 1;
                    }
                    let bact = state.block_active[bslot];
                    if bact != 0 {
                        let (x0, y0) = (bx * BLOCK, by * BLOCK);
                        let (w, h) = (BLOCK.min(band.w - x0), BLOCK.min(band.h - y0));
                        let (mut pos, mut c0, mut sign_pending) =
                            (state.pos, state.c, state.sign_pending);
                        macro_rules! pause {
                            ($c:expr, $sign:expr) => {{
                                (state.pos, state.c, state.sign_pending) = (pos, $c, $sign);
                                return None;
                            }};
                        }
                        // Block coordinates kept as counters: a division per position was a tenth of the scan.
                        let (mut bx_in, mut by_in) = (pos % w, pos / w);
                        // Per channel, the positions still to code here (bits 8·y + x): with passes, those neither
                        // significant (they were refined) nor coded by the propagation pass. Neither set changes
                        // while the block is visited except at the position being coded, so the masks hold for the
                        // whole block and a resumed one.
                        let area = block_area(w, h);
                        let chan_todo: [u64; 3] = std::array::from_fn(|c| {
                            if bact >> c & 1 == 0 {
                                0
                            } else if passes {
                                !(coefs[c].sig[bslot] | coefs[c].seen[bslot]) & area
                            } else {
                                u64::MAX
                            }
                        });
                        let todo = chan_todo[0] | chan_todo[1] | chan_todo[2];
                        while pos < w * h {
                            if passes {
                                let from = by_in * BLOCK + bx_in;
                                let rest = todo & u64::MAX << from;
                                if rest == 0 {
                                    break;
                                }
                                let b = rest.trailing_zeros() as usize;
                                (bx_in, by_in) = (b % BLOCK, b / BLOCK);
                                pos = by_in * w + bx_in;
                            }
                            let (x, y) = (x0 + bx_in, y0 + by_in);
                            let idx = (band.y0 + y) * n + band.x0 + x;
                            let pidx = parent_band.map(|pb| {
                                (pb.y0 + (y / 2).min(pb.h - 1)) * n + pb.x0 + (x / 2).min(pb.w - 1)
                            });
                            let bit = by_in * BLOCK + bx_in;
                            for c in c0..3 {
                                if chan_todo[c] >> bit & 1 == 0 {
                                    // Not active, refined, or coded in the significance propagation pass.
                                    continue;
                                }
                                // Each kind of decision reads only the parts of the context it uses.
                                let mut nb = base_nb;
                                if layout.contexts {
                                    nb.set_counts(coefs[c].nb[idx]);
                                }
                                // With passes every position left here is insignificant.
                                let f = if passes { 0 } else { coefs[c].flags[idx] };
                                if f & SIG == 0 {
                                    let searching = state.searching >> c & 1 == 1;
                                    let s = if sign_pending {
                                        sign_pending = false;
                                        true
                                    } else if searching && pos + 1 == w * h {
                                        // The block's flag said some coefficient here reaches this plane, and
                                        // none before this last one did.
                                        true
                                    } else {
                                        if layout.contexts {
                                            parent_and_cross(&mut nb, coefs, c, idx, pidx, plane);
                                        }
                                        let ctx = layout.significance(&nb, searching, bi, c, plane);
                                        match io.code(&mut models[ctx], || {
                                            bit_of(truth.as_deref().unwrap().q[c][idx])
                                        }) {
                                            Some(s) => s,
                                            None => pause!(c, false),
                                        }
                                    };
                                    if s {
                                        state.searching &= !(1 << c);
                                        if layout.contexts {
                                            signs(&mut nb, coefs, c, idx);
                                        }
                                        let ctx = layout.sign(&nb, bi, c, plane);
                                        let Some(neg) = io.code(&mut models[ctx], || {
                                            truth.as_deref().unwrap().neg[c][idx]
                                        }) else {
                                            pause!(c, true)
                                        };
                                        let st = &mut coefs[c];
                                        st.set_significant(idx, plane, neg);
                                        if layout.contexts {
                                            st.mark_significant(
                                                idx,
                                                x,
                                                y,
                                                band,
                                                state.block_start[bi],
                                                n,
                                                neg,
                                            );
                                        }
                                    }
                                } else {
                                    let ctx =
                                        layout.refinement(&nb, f & REFINED != 0, bi, c, plane);
                                    let Some(r) = io.code(&mut models[ctx], || {
                                        bit_of(truth.as_deref().unwrap().q[c][idx])
                                    }) else {
                                        pause!(c, false)
                                    };
                                    coefs[c].refine(idx, plane, r);
                                }
                            }
                            c0 = 0;
                            pos += 1;
                            bx_in += 1;
                            if bx_in == w {
                                (bx_in, by_in) = (0, by_in + 1);
                            }
                        }
                    }
                    if passes {
                        for st in coefs.iter_mut() {
                            st.seen[bslot] = 0;
                        }
                    }
                    (state.pos, state.c, state.sign_pending) = (0, 0, false);
                    state.searching = 0;
                    state.block_flag = 0;
                    state.block += 1;
                }
            }
            state.block = 0;
            state.activation = 0;
            state.band += 1;
        }
        state.band = 0;
        state.pass = 0;
        state.planes_left -= 1;
        io.plane_done(plane);
    }
    Some(())
}

/// Pass `state.pass` (0: significance propagation, 1: refinement) of `plane` over the blocks already active: the
/// insignificant coefficients with a significant neighbour, or the coefficients significant before this plane.
#[allow(clippy::too_many_arguments)]
fn early_pass<D: Decisions>(
    params: &StreamParams,
    bands: &[Band],
    layout: &ContextLayout,
    models: &mut [BitModel],
    coefs: &mut [Coefs; 3],
    truth: Option<&Truth>,
    io: &mut D,
    state: &mut ScanState,
    plane: usize,
) -> Option<()> {
    let n = params.n;
    let bit_of = |v: u32| (v >> plane) & 1 == 1;
    let propagation = state.pass == 0;
    while state.band < bands.len() {
        let bi = state.band;
        let band = &bands[bi];
        if band.is_empty() || !state.active[bi].iter().any(|&a| a) {
            state.band += 1;
            continue;
        }
        let parent_band = if band.has_parent {
            band.coarser.map(|b| bands[b])
        } else {
            None
        };
        let base_nb = Neighbourhood::for_band(band.level, band.orient);
        let bw = band.w.div_ceil(BLOCK);
        let nblocks = bw * band.h.div_ceil(BLOCK);
        while state.block < nblocks {
            let (bx, by) = (state.block % bw, state.block / bw);
            let slot = state.block_start[bi] + state.block;
            let bact = state.block_active[slot];
            if bact != 0 {
                let (x0, y0) = (bx * BLOCK, by * BLOCK);
                let area = block_area(BLOCK.min(band.w - x0), BLOCK.min(band.h - y0));
                // `pos` counts bits of the block masks (8·y + x): only the positions some channel's mask holds are
                // visited, in raster order, the masks read again after each (a coefficient that becomes
                // significant makes its later neighbours candidates of this pass).
                let (mut pos, mut c0, mut sign_pending) = (state.pos, state.c, state.sign_pending);
                macro_rules! pause {
                    ($c:expr, $sign:expr) => {{
                        (state.pos, state.c, state.sign_pending) = (pos, $c, $sign);
                        return None;
                    }};
                }
                // Refinement: per channel, the coefficients significant before this plane (not those the
                // propagation pass just made significant, which it marked seen); refining changes neither set.
                let refine: [u64; 3] = std::array::from_fn(|c| {
                    if propagation || bact >> c & 1 == 0 {
                        0
                    } else {
                        coefs[c].sig[slot] & !coefs[c].seen[slot]
                    }
                });
                loop {
                    // Propagation: per channel, the insignificant coefficients with a significant neighbour, read
                    // again after each position (one that became significant makes its later neighbours
                    // candidates).
                    let cand: [u64; 3] = if propagation {
                        std::array::from_fn(|c| {
                            if bact >> c & 1 == 1 {
                                coefs[c].near[slot] & !coefs[c].sig[slot]
                            } else {
                                0
                            }
                        })
                    } else {
                        refine
                    };
                    let mut m = cand[0] | cand[1] | cand[2];
                    // A resumed position stays whatever the masks now say: its own decision is still to come.
                    m &= u64::MAX.checked_shl(pos as u32).unwrap_or(0) & area;
                    if sign_pending {
                        m |= 1 << pos;
                    }
                    if m == 0 {
                        break;
                    }
                    pos = m.trailing_zeros() as usize;
                    let (x, y) = (x0 + pos % BLOCK, y0 + pos / BLOCK);
                    let idx = (band.y0 + y) * n + band.x0 + x;
                    for c in c0..3 {
                        if !(sign_pending || cand[c] >> pos & 1 == 1) {
                            continue;
                        }
                        let mut nb = base_nb;
                        nb.set_counts(coefs[c].nb[idx]);
                        if propagation {
                            let s = if sign_pending {
                                sign_pending = false;
                                true
                            } else {
                                let pidx = parent_band.map(|pb| {
                                    (pb.y0 + (y / 2).min(pb.h - 1)) * n
                                        + pb.x0
                                        + (x / 2).min(pb.w - 1)
                                });
                                parent_and_cross(&mut nb, coefs, c, idx, pidx, plane);
                                let ctx = layout.significance(&nb, false, bi, c, plane);
                                match io.code(&mut models[ctx], || bit_of(truth.unwrap().q[c][idx]))
                                {
                                    Some(s) => s,
                                    None => pause!(c, false),
                                }
                            };
                            if s {
                                signs(&mut nb, coefs, c, idx);
                                let ctx = layout.sign(&nb, bi, c, plane);
                                let Some(neg) =
                                    io.code(&mut models[ctx], || truth.unwrap().neg[c][idx])
                                else {
                                    pause!(c, true)
                                };
                                let st = &mut coefs[c];
                                st.set_significant(idx, plane, neg);
                                st.mark_significant(idx, x, y, band, state.block_start[bi], n, neg);
                            }
                            // Coded at this plane: the cleanup pass skips it, and the refinement pass too if it
                            // became significant.
                            coefs[c].seen[slot] |= 1 << pos;
                        } else {
                            let refined = coefs[c].flags[idx] & REFINED != 0;
                            let ctx = layout.refinement(&nb, refined, bi, c, plane);
                            let Some(r) =
                                io.code(&mut models[ctx], || bit_of(truth.unwrap().q[c][idx]))
                            else {
                                pause!(c, false)
                            };
                            coefs[c].refine(idx, plane, r);
                        }
                    }
                    c0 = 0;
                    pos += 1;
                }
            }
            (state.pos, state.c, state.sign_pending) = (0, 0, false);
            state.block += 1;
        }
        state.block = 0;
        state.band += 1;
    }
    state.band = 0;
    Some(())
}

/// The parent's state and the channels already coded at the same position, for a significance context.
#[inline]
fn parent_and_cross(
    nb: &mut Neighbourhood,
    coefs: &[Coefs; 3],
    c: usize,
    idx: usize,
    pidx: Option<usize>,
    plane: usize,
) {
    let st = &coefs[c];
    nb.parent = match pidx {
        // q̂ ≥ 2^(p+2) (§7.3), which no 32-bit q̂ is from p = 30 on: a shift by 32 or more is no shift in Rust.
        Some(p) if st.flags[p] & SIG != 0 => {
            1 + usize::from(
                st.mag[p]
                    .checked_shr(plane as u32 + 2)
                    .is_some_and(|v| v != 0),
            )
        }
        _ => 0,
    };
    nb.cross = (0..c).filter(|&k| coefs[k].flags[idx] & SIG != 0).count();
}

/// The neighbours' signs and the previous channel's sign here, for a sign context.
#[inline]
fn signs(nb: &mut Neighbourhood, coefs: &[Coefs; 3], c: usize, idx: usize) {
    let s = coefs[c].nb_sign[idx];
    nb.sign_h = ((s & 7) as i8 - 2).clamp(-1, 1);
    nb.sign_v = ((s >> 3) as i8 - 2).clamp(-1, 1);
    nb.cross_sign = if c == 0 {
        0
    } else {
        match coefs[c - 1].flags[idx] & (SIG | NEG) {
            SIG => 1,
            3 => 2,
            _ => 0,
        }
    };
}

struct EncoderSink {
    enc: RangeEncoder,
    decisions: u32,
    segments: Vec<Segment>,
    /// File bytes of the finished segments, overhead included.
    bytes_done: usize,
    budget: Option<usize>,
    segment_bytes: usize,
    /// The chart index each `GDAT` starts with, in a file of several charts.
    chart: Option<usize>,
    /// The plane being coded.
    plane: usize,
    /// The plane each finished segment's first decision is in.
    segment_planes: Vec<usize>,
    /// The plane the open segment's first decision is in.
    open_plane: usize,
    /// File bytes of the stream at the end of each plane coded whole, with the plane.
    plane_ends: Vec<(usize, usize)>,
    /// The most flushed payload bytes the open segment can hold within the budget while its decision count stays
    /// below `payload_cap_until` (the count's varint, and so the segment's overhead, is one width up to there): one
    /// comparison per decision instead of the file size's varints, which were a tenth of the encoder's scan.
    payload_cap: usize,
    payload_cap_until: u32,
}

impl EncoderSink {
    fn new(
        budget: Option<usize>,
        segment_bytes: usize,
        chart: Option<usize>,
        plane: usize,
    ) -> Self {
        EncoderSink {
            enc: RangeEncoder::new(),
            decisions: 0,
            segments: Vec::new(),
            bytes_done: 0,
            budget,
            segment_bytes,
            chart,
            plane,
            segment_planes: Vec::new(),
            open_plane: 0,
            plane_ends: Vec::new(),
            payload_cap: 0,
            // Computed before the first decision.
            payload_cap_until: 0,
        }
    }

    fn file_bytes(&self, decisions: u32, payload: usize) -> usize {
        chart_segment_file_bytes(self.chart, decisions, payload)
    }

    /// `payload_cap` for segments of `decisions` decisions and every count of the same varint width.
    fn set_payload_cap(&mut self, decisions: u32) {
        let width = (32 - decisions.max(1).leading_zeros()).div_ceil(7);
        self.payload_cap_until = 1u64
            .checked_shl(7 * width)
            .map_or(u32::MAX, |v| v.min(u64::from(u32::MAX)) as u32);
        self.payload_cap = match self.budget {
            None => usize::MAX,
            Some(budget) => {
                let room = budget.saturating_sub(self.bytes_done);
                // The file size grows with the payload: the largest payload that fits, by bisection.
                let fits = |p: usize| self.file_bytes(decisions, p) <= room;
                if !fits(0) {
                    0
                } else {
                    let (mut lo, mut hi) = (0, room);
                    while lo < hi {
                        let mid = lo + (hi - lo).div_ceil(2);
                        if fits(mid) {
                            lo = mid;
                        } else {
                            hi = mid - 1;
                        }
                    }
                    lo
                }
            }
        };
    }

    fn close_segment(&mut self) {
        let enc = std::mem::take(&mut self.enc);
        if self.decisions > 0 {
            let payload = enc.finish();
            self.bytes_done += self.file_bytes(self.decisions, payload.len());
            self.segments.push(Segment {
                decisions: self.decisions,
                payload,
            });
            self.segment_planes.push(self.open_plane);
        }
        self.decisions = 0;
        // The next segment's room is what this one left.
        self.payload_cap_until = 0;
    }
}

impl Decisions for EncoderSink {
    #[inline]
    fn code(&mut self, model: &mut BitModel, truth: impl FnOnce() -> bool) -> Option<bool> {
        let bit = truth();
        if self.decisions + 1 >= self.payload_cap_until {
            self.set_payload_cap(self.decisions + 1);
        }
        // One decision adds at most two bytes to the flushed length (the range loses at most 16 bits): only within
        // reach of the cap can it overflow and need undoing.
        if self.enc.flushed_len() + 2 > self.payload_cap {
            let mark = self.enc.checkpoint();
            self.enc.encode(bit, model.p1());
            if self.enc.flushed_len() > self.payload_cap {
                self.enc.rollback(mark);
                return None;
            }
        } else {
            self.enc.encode(bit, model.p1());
        }
        model.update(bit);
        if self.decisions == 0 {
            self.open_plane = self.plane;
        }
        self.decisions += 1;
        if self.enc.flushed_len() >= self.segment_bytes || self.decisions == u32::MAX {
            self.close_segment();
        }
        Some(bit)
    }

    fn plane_done(&mut self, p: usize) {
        let open = match self.decisions {
            0 => 0,
            d => self.file_bytes(d, self.enc.flushed_len()),
        };
        self.plane_ends.push((p, self.bytes_done + open));
        self.plane = p.saturating_sub(1);
    }
}

/// The decisions of one segment.
struct SegmentSource<'a> {
    dec: RangeDecoder<'a>,
    complete: bool,
    remaining: u32,
    decoded: u64,
    /// The segment is complete but its decoder needed bytes past its end: corrupt (the encoder's flush makes this
    /// impossible).
    overrun: bool,
}

impl Decisions for SegmentSource<'_> {
    #[inline]
    fn code(&mut self, model: &mut BitModel, _truth: impl FnOnce() -> bool) -> Option<bool> {
        self.next(model)
    }
}

impl SegmentSource<'_> {
    // Inlined at each of the scan's dozen decision sites natively; in the WebAssembly module one copy keeps the
    // decoder under its size budget (the module is downloaded, and a call is cheap there).
    #[cfg_attr(not(target_arch = "wasm32"), inline)]
    #[cfg_attr(target_arch = "wasm32", inline(never))]
    fn next(&mut self, model: &mut BitModel) -> Option<bool> {
        if self.remaining == 0 {
            return None;
        }
        if !self.dec.all_bytes_real() {
            self.overrun = self.complete;
            self.remaining = 0;
            return None;
        }
        let bit = self.dec.decode(model.p1());
        model.update(bit);
        self.remaining -= 1;
        self.decoded += 1;
        Some(bit)
    }
}

/// Encodes `grid` into segments whose file size (overhead included) stays within `budget` bytes when one is given.
pub fn encode_grid(
    grid: &SampleGrid,
    opts: &CoderOptions,
    budget: Option<usize>,
) -> Result<(StreamParams, Vec<Segment>)> {
    let c = encode_grid_traced(grid, opts, budget, None, false)?;
    Ok((c.params, c.segments))
}

/// A coded stream with what the encoder saw of its rate: the plane each segment starts in, and the stream's file
/// bytes at the end of each plane coded whole (highest plane first).
#[derive(Debug, Clone)]
pub(crate) struct TracedStream {
    pub params: StreamParams,
    pub segments: Vec<Segment>,
    pub segment_planes: Vec<usize>,
    pub plane_ends: Vec<(usize, usize)>,
    /// The samples a decoder reconstructs from these segments, when asked for.
    pub decoded: Option<SampleGrid>,
}

/// `encode_grid` for chart `chart` of a file of several charts (its `GDAT`s start with the index, which the budget
/// counts), with its rate trace; with `want_decoded`, also the samples the stream decodes to. The encoder's scan
/// state is the decoder's after the last segment (a decision that does not fit is rolled back, not coded), so they
/// are reconstructed from it, for the cost of an inverse transform rather than of a decode.
pub(crate) fn encode_grid_traced(
    grid: &SampleGrid,
    opts: &CoderOptions,
    budget: Option<usize>,
    chart: Option<usize>,
    want_decoded: bool,
) -> Result<TracedStream> {
    let n = grid.n();
    let levels = opts.levels.unwrap_or_else(|| wavelet::default_levels(n));
    if levels > wavelet::max_levels(n) {
        return param(format!(
            "{levels} levels is more than the {} an {n}×{n} image allows",
            wavelet::max_levels(n)
        ));
    }
    let step = if opts.filter == Filter::LeGall53 {
        1.0
    } else {
        opts.step
    };
    if !(step.is_finite() && step > 0.0) {
        return param(format!("quantizer step {step} must be finite and positive"));
    }
    let len = n * n;
    let centre = 1i32 << (grid.bit_depth() - 1);
    let frame_levels = if opts.filter == Filter::Cdf97 {
        opts.frame_levels.min(levels)
    } else {
        0
    };
    let mut q: [Vec<u32>; 3] = Default::default();
    let mut neg: [Vec<bool>; 3] = Default::default();
    let mut coef: [Vec<f64>; 3] = Default::default();
    for c in 0..3 {
        let (qc, nc): (Vec<u32>, Vec<bool>) = match opts.filter {
            Filter::LeGall53 => {
                let mut plane: Vec<i32> = grid
                    .samples()
                    .iter()
                    .map(|s| i32::from(s[c]) - centre)
                    .collect();
                wavelet::forward_53(&mut plane, n, levels);
                plane.iter().map(|&v| (v.unsigned_abs(), v < 0)).unzip()
            }
            Filter::Cdf97 => {
                let mut plane: Vec<f64> = grid
                    .samples()
                    .iter()
                    .map(|s| f64::from(s[c]) - f64::from(centre))
                    .collect();
                wavelet::forward_97(&mut plane, n, levels);
                // Each coefficient over Δ once, for the magnitudes and (framed) the rotations: |c|/Δ is |c/Δ|.
                let over: Vec<f64> = plane.iter().map(|v| v / step).collect();
                let (mut qc, mut nc) = (Vec::with_capacity(len), Vec::with_capacity(len));
                for (&v, &o) in plane.iter().zip(&over) {
                    // Truncated by `as` below: floor, since m ≥ 0.
                    let m = o.abs();
                    if m >= f64::from(u32::MAX) {
                        return param(format!("quantizer step {step} is too fine for this image"));
                    }
                    qc.push(m as u32);
                    nc.push(v < 0.0);
                }
                if frame_levels > 0 {
                    coef[c] = over;
                }
                (qc, nc)
            }
        };
        q[c] = qc;
        neg[c] = nc;
    }
    let bands = band_layout(n, levels);
    let band_max: Vec<[u32; 3]> = bands
        .iter()
        .map(|b| {
            let mut m = [0u32; 3];
            for y in b.y0..b.y0 + b.h {
                for x in b.x0..b.x0 + b.w {
                    for (c, mc) in m.iter_mut().enumerate() {
                        *mc = (*mc).max(q[c][y * n + x]);
                    }
                }
            }
            m
        })
        .collect();
    // A rotated component can exceed every x, y, z magnitude, never the vector's length.
    let mut norm_max = vec![0f64; levels + 1];
    if frame_levels > 0 {
        for b in bands
            .iter()
            .filter(|b| b.level > 0 && b.level <= frame_levels)
        {
            for y in b.y0..b.y0 + b.h {
                for x in b.x0..b.x0 + b.w {
                    let i = y * n + x;
                    let v = (coef[0][i].powi(2) + coef[1][i].powi(2) + coef[2][i].powi(2)).sqrt();
                    norm_max[b.level] = norm_max[b.level].max(v);
                }
            }
        }
    }
    let max_norm = norm_max.iter().copied().fold(0.0, f64::max);
    if max_norm >= f64::from(u32::MAX) {
        return param(format!("quantizer step {step} is too fine for this image"));
    }
    let max_q = band_max
        .iter()
        .flatten()
        .copied()
        .max()
        .unwrap_or(0)
        .max(max_norm.floor() as u32);
    let planes = (32 - max_q.leading_zeros()) as u8;
    let params = StreamParams {
        n,
        bit_depth: grid.bit_depth(),
        filter: opts.filter,
        levels,
        planes,
        step,
        recon_offset: opts
            .recon_offset
            .unwrap_or_else(|| default_recon_offset(budget, n * n, n)),
        contexts: opts.contexts,
        frame_levels: frame_levels as u8,
        tangent_weight: if frame_levels > 0 {
            opts.tangent_weight
                .unwrap_or_else(|| default_tangent_weight(budget, n * n))
                .min(15)
        } else {
            0
        },
    };
    let layout = ContextLayout::new(opts.contexts, levels, planes as usize);
    let mut models = vec![BitModel::default(); layout.total];
    let mut state = ScanState::new(planes, &bands, levels);
    let blocks = state.block_active.len();
    let mut coefs: [Coefs; 3] = std::array::from_fn(|_| Coefs::new(len, blocks));
    let mut block_max: [Vec<u32>; 3] = Default::default();
    for (c, bm) in block_max.iter_mut().enumerate() {
        *bm = vec![0; state.block_active.len()];
        for (bi, b) in bands.iter().enumerate() {
            let bw = b.w.div_ceil(BLOCK);
            for y in 0..b.h {
                for x in 0..b.w {
                    let slot = state.block_start[bi] + (y / BLOCK) * bw + x / BLOCK;
                    bm[slot] = bm[slot].max(q[c][(b.y0 + y) * n + b.x0 + x]);
                }
            }
        }
    }
    let mut truth = Truth {
        q,
        neg,
        band_max,
        block_max,
        coef,
        norm_q: norm_max.iter().map(|v| v.floor() as u32).collect(),
    };
    let mut sink = EncoderSink::new(
        budget,
        opts.segment_bytes.max(64),
        chart,
        usize::from(planes).saturating_sub(1),
    );
    scan(
        &params,
        &bands,
        &layout,
        &mut models,
        &mut coefs,
        Some(&mut truth),
        &mut sink,
        &mut state,
    );
    sink.close_segment();
    // The true values are not needed any more: their memory goes back before the reconstruction takes its own.
    drop(truth);
    let decoded = if want_decoded {
        Some(reconstruct(&params, &bands, &coefs, &state.frames, false)?.grid)
    } else {
        None
    };
    Ok(TracedStream {
        params,
        segments: sink.segments,
        segment_planes: sink.segment_planes,
        plane_ends: sink.plane_ends,
        decoded,
    })
}

/// What decoding a stream found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StreamStats {
    pub decisions: u64,
    /// Every plane down to 0 was decoded.
    pub complete: bool,
}

/// An incremental decoder of one stream: segments go in one at a time, as they arrive, and the grid they give so
/// far can be reconstructed at any point. Pushing all segments of a stream one by one and pushing them in one call
/// give the same state, because the scan pauses exactly where a segment's decisions end.
#[derive(Debug, Clone)]
pub struct StreamDecoder {
    params: StreamParams,
    bands: Vec<Band>,
    layout: ContextLayout,
    models: Vec<BitModel>,
    coefs: [Coefs; 3],
    state: ScanState,
    decisions: u64,
    segments: usize,
    /// A cut segment was pushed: nothing may follow it.
    ended: bool,
}

impl StreamDecoder {
    /// Allocates the coefficient state of a stream; check `Limits` on `params.n` first.
    pub fn new(params: &StreamParams) -> Result<Self> {
        params.validate().map_err(FormatError::Header)?;
        let len = params.n * params.n;
        let bands = band_layout(params.n, params.levels);
        let layout = ContextLayout::new(params.contexts, params.levels, params.planes as usize);
        let state = ScanState::new(params.planes, &bands, params.levels);
        let blocks = state.block_active.len();
        Ok(StreamDecoder {
            params: *params,
            models: vec![BitModel::default(); layout.total],
            state,
            bands,
            layout,
            coefs: std::array::from_fn(|_| Coefs::new(len, blocks)),
            decisions: 0,
            segments: 0,
            ended: false,
        })
    }

    /// Decodes one segment: a complete one must hold exactly its decisions; a cut one (the end of a truncated file)
    /// gives the decisions its bytes determine and ends the stream.
    pub fn push(&mut self, segment: &SegmentRef<'_>) -> Result<()> {
        let k = self.segments;
        if self.ended {
            return Err(FormatError::Stream(format!("segment {k} follows a cut segment")).into());
        }
        if segment.decisions == 0 {
            return Err(FormatError::Stream("a segment holds zero decisions".into()).into());
        }
        if self.state.done() {
            return Err(FormatError::Stream(
                "the segments hold more decisions than the scan has".into(),
            )
            .into());
        }
        let mut source = SegmentSource {
            dec: RangeDecoder::new(segment.payload),
            complete: segment.complete,
            remaining: segment.decisions,
            decoded: 0,
            overrun: false,
        };
        let finished = scan(
            &self.params,
            &self.bands,
            &self.layout,
            &mut self.models,
            &mut self.coefs,
            None,
            &mut source,
            &mut self.state,
        )
        .is_some();
        self.decisions += source.decoded;
        self.segments += 1;
        self.ended = !segment.complete;
        if source.overrun {
            return Err(FormatError::Stream(format!(
                "segment {k} claims more decisions than its bytes hold"
            ))
            .into());
        }
        if finished && source.remaining > 0 {
            return Err(FormatError::Stream(
                "the segments hold more decisions than the scan has".into(),
            )
            .into());
        }
        Ok(())
    }

    /// Every plane has been decoded.
    pub fn is_complete(&self) -> bool {
        self.state.done()
    }

    pub fn stats(&self) -> StreamStats {
        StreamStats {
            decisions: self.decisions,
            complete: self.is_complete(),
        }
    }

    /// The samples the decoded coefficients give.
    pub fn grid(&self) -> Result<SampleGrid> {
        Ok(reconstruct(
            &self.params,
            &self.bands,
            &self.coefs,
            &self.state.frames,
            false,
        )?
        .grid)
    }

    /// The samples with their fine values (see [`Reconstruction`]).
    pub fn reconstruction(&self) -> Result<Reconstruction> {
        reconstruct(
            &self.params,
            &self.bands,
            &self.coefs,
            &self.state.frames,
            true,
        )
    }

    /// The samples after also decoding a cut segment, without changing `self` (the rest of that segment may still
    /// arrive).
    pub fn grid_with(&self, partial: &SegmentRef<'_>) -> Result<(SampleGrid, StreamStats)> {
        let d = self.with_partial(partial)?;
        Ok((d.grid()?, d.stats()))
    }

    /// `reconstruction` after also decoding a cut segment, without changing `self`.
    pub fn reconstruction_with(
        &self,
        partial: &SegmentRef<'_>,
    ) -> Result<(Reconstruction, StreamStats)> {
        let d = self.with_partial(partial)?;
        Ok((d.reconstruction()?, d.stats()))
    }

    /// A copy that has also decoded `partial`.
    fn with_partial(&self, partial: &SegmentRef<'_>) -> Result<StreamDecoder> {
        let mut d = self.clone();
        d.push(partial)?;
        Ok(d)
    }
}

/// Calls `f` with the sample index of every position whose block mask (`mask(slot)`, slots numbered as
/// `ScanState::block_start` numbers them, bits as `block_bit`) has its bit set: the significant coefficients, when
/// the masks are `Coefs::sig` (kept only with contexts).
pub(super) fn for_each_significant(
    n: usize,
    bands: &[Band],
    mask: impl Fn(usize) -> u64,
    mut f: impl FnMut(usize),
) {
    let mut slot = 0;
    for band in bands {
        for by in 0..band.h.div_ceil(BLOCK) {
            for bx in 0..band.w.div_ceil(BLOCK) {
                let mut m = mask(slot);
                slot += 1;
                while m != 0 {
                    let b = m.trailing_zeros() as usize;
                    m &= m - 1;
                    let (x, y) = (bx * BLOCK + b % BLOCK, by * BLOCK + b / BLOCK);
                    f((band.y0 + y) * n + band.x0 + x);
                }
            }
        }
    }
}

/// Reconstruction values of §6.5 for a 9/7 stream: `(m + δ·2^lsb)·Δ` with the δ·2^lsb term from a table (2^lsb
/// is exact, so the table gives the same bits as computing it).
struct Dequantizer {
    offset: [f64; 33],
    step: f64,
}

impl Dequantizer {
    fn new(params: &StreamParams) -> Self {
        let delta = f64::from(params.recon_offset) / 256.0;
        Dequantizer {
            offset: std::array::from_fn(|k| delta * 2f64.powi(k as i32)),
            step: params.step,
        }
    }

    #[inline]
    fn at(&self, st: &Coefs, i: usize) -> f64 {
        let f = st.flags[i];
        if f & SIG == 0 {
            return 0.0;
        }
        let m = (f64::from(st.mag[i]) + self.offset[usize::from(st.lsb[i])]) * self.step;
        if f & NEG != 0 {
            -m
        } else {
            m
        }
    }
}

/// Grids from this many samples up (257²) reconstruct on two cores when there are two: below it a thread costs
/// more than it saves.
const PARALLEL_SAMPLES: usize = 257 * 257;

/// Whether a second core is there to use (asked once: the answer can cost a few system calls). WebAssembly has no
/// threads.
fn second_core() -> bool {
    #[cfg(target_family = "wasm")]
    {
        false
    }
    #[cfg(not(target_family = "wasm"))]
    {
        static CORES: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
        *CORES.get_or_init(|| std::thread::available_parallelism().map_or(1, |n| n.get())) >= 2
    }
}

/// Decoded samples and, where the decoder has them finer (a 9/7 stream of at most [`FINE_MAX_BITS`] bits, when
/// asked for), the values before rounding in sixteenths of a sample (`spec/gim.md` §9, positions).
pub struct Reconstruction {
    pub grid: SampleGrid,
    pub fine: Option<Vec<[u16; 3]>>,
}

/// The deepest samples whose fine values (four more bits) fit in a u16.
pub const FINE_MAX_BITS: u8 = 12;

/// One channel's reconstructed samples, and its fine values (sixteenths) when asked for, in raster order.
#[derive(Default)]
struct RoundedChannel {
    samples: Vec<u16>,
    fine: Vec<u16>,
}

impl RoundedChannel {
    fn round(&mut self, plane: &[f64], centre: f64, max: u16, want_fine: bool) {
        self.samples.clear();
        self.samples
            .extend(plane.iter().map(|&v| round_sample(v + centre, max)));
        self.fine.clear();
        if want_fine {
            let fine_max = max << 4;
            self.fine.extend(
                plane
                    .iter()
                    .map(|&v| round_sample((v + centre) * 16.0, fine_max)),
            );
        }
    }
}

fn reconstruct(
    params: &StreamParams,
    bands: &[Band],
    coefs: &[Coefs; 3],
    frames: &Frames,
    want_fine: bool,
) -> Result<Reconstruction> {
    let n = params.n;
    let len = n * n;
    let centre = 1i64 << (params.bit_depth - 1);
    let max = i64::from(max_sample(params.bit_depth));
    let delta = f64::from(params.recon_offset) / 256.0;
    let mut samples = vec![[0u16; 3]; len];
    let mut fine =
        (want_fine && params.filter == Filter::Cdf97 && params.bit_depth <= FINE_MAX_BITS)
            .then(|| vec![[0u16; 3]; len]);
    match params.filter {
        Filter::LeGall53 => {
            for (c, st) in coefs.iter().enumerate() {
                let mut plane = vec![0i32; len];
                for i in 0..len {
                    if st.flags[i] & SIG != 0 {
                        let lsb = u32::from(st.lsb[i]);
                        // The offset is ≥ 0: truncation is floor, without a libm call.
                        let m = i64::from(st.mag[i]) + (delta * f64::from(1u32 << lsb)) as i64;
                        let m = m.min(i64::from(i32::MAX)) as i32;
                        plane[i] = if st.flags[i] & NEG != 0 { -m } else { m };
                    }
                }
                wavelet::inverse_53(&mut plane, n, params.levels);
                for (s, &v) in samples.iter_mut().zip(&plane) {
                    s[c] = (i64::from(v) + centre).clamp(0, max) as u16;
                }
            }
        }
        Filter::Cdf97 => {
            // One channel at a time through one plane: the framed coefficients of channel c are recomputed from
            // all three channels' values where needed, so that the decoder never holds three f64 planes.
            let deq = Dequantizer::new(params);
            let max = max as u16;
            let mut plane = Vec::with_capacity(len);
            let mut scratch = wavelet::Scratch::for_size(n);
            let framed = if params.frame_levels > 0 {
                frames::significant_framed(n, params.contexts, bands, frames, coefs)
            } else {
                Vec::new()
            };
            let want_fine = fine.is_some();
            // A channel's samples (and fine values) come back planar, rounded where the channel was transformed:
            // planar rounding vectorizes, where stores into the interleaved samples were one lane at a time.
            let channel = |c: usize,
                           plane: &mut Vec<f64>,
                           scratch: &mut wavelet::Scratch,
                           out: &mut RoundedChannel| {
                plane.clear();
                if params.contexts {
                    // Only the significant coefficients, found through the blocks' masks: at a bit per sample a
                    // third of them or fewer.
                    plane.resize(len, 0.0);
                    for_each_significant(
                        n,
                        bands,
                        |slot| coefs[c].sig[slot],
                        |i| plane[i] = deq.at(&coefs[c], i),
                    );
                } else {
                    plane.extend((0..len).map(|i| deq.at(&coefs[c], i)));
                }
                frames::unrotate_channel(plane, c, &framed, params, coefs);
                wavelet::inverse_97_with(plane, n, params.levels, scratch);
                out.round(plane, centre as f64, max, want_fine);
            };
            let mut put = |c: usize, out: &RoundedChannel| {
                for (s, &v) in samples.iter_mut().zip(&out.samples) {
                    s[c] = v;
                }
                if let Some(fine) = fine.as_mut() {
                    for (f, &v) in fine.iter_mut().zip(&out.fine) {
                        f[c] = v;
                    }
                }
            };
            let mut rounded = RoundedChannel::default();
            if len >= PARALLEL_SAMPLES && second_core() {
                // Channels 1 and 2 on threads of their own while this one does channel 0: on two cores three equal
                // jobs end after 1.5 jobs' time, where two and one ended after two. Each channel's arithmetic is
                // the same wherever it runs, so the samples are too.
                std::thread::scope(|s| {
                    let spawn = |c: usize| {
                        s.spawn(move || {
                            let mut out = RoundedChannel::default();
                            channel(
                                c,
                                &mut Vec::with_capacity(len),
                                &mut wavelet::Scratch::for_size(n),
                                &mut out,
                            );
                            out
                        })
                    };
                    let others = [spawn(1), spawn(2)];
                    channel(0, &mut plane, &mut scratch, &mut rounded);
                    put(0, &rounded);
                    for (c, job) in others.into_iter().enumerate() {
                        let other = job
                            .join()
                            .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
                        put(c + 1, &other);
                    }
                });
            } else {
                for c in 0..3 {
                    channel(c, &mut plane, &mut scratch, &mut rounded);
                    put(c, &rounded);
                }
            }
        }
    }
    let grid = SampleGrid::new(n, params.bit_depth, samples).map_err(|e| match e {
        Error::Parameter(s) => Error::Format(FormatError::Stream(s)),
        e => e,
    })?;
    Ok(Reconstruction { grid, fine })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// π of §7.3 is 2 only for a parent with q̂ ≥ 2^(p+2): no 32-bit q̂ is from p = 30 on, so π = 1 there (a shift
    /// by 32 or more once wrapped in release builds and panicked in debug ones: `tests/fuzz_findings/parse`).
    #[test]
    fn parent_state_at_the_top_planes() {
        let mut coefs: [Coefs; 3] = std::array::from_fn(|_| Coefs::new(4, 1));
        coefs[0].set_significant(0, 31, false);
        let mut nb = Neighbourhood::default();
        for (plane, want) in [(31, 1), (30, 1), (29, 2), (28, 2)] {
            parent_and_cross(&mut nb, &coefs, 0, 1, Some(0), plane);
            assert_eq!(nb.parent, want, "plane {plane}");
        }
        parent_and_cross(&mut nb, &coefs, 1, 1, Some(0), 30);
        assert_eq!(nb.parent, 0, "another channel's parent is not significant");
    }
}
