//! Local frames (`spec/gim.md` §6.8): the detail coefficients of the finest levels are coded as a normal and two
//! tangential components instead of x, y, z. The frame of a level comes from the coarser approximation the decoder
//! already holds when that level's first band becomes active, so it costs no bits.
//!
//! Why: the metric is distance to the surface, and a sample moved along the surface costs almost nothing. Detail
//! coefficients of a smooth parametrization point mostly along the normal, so in a local frame their energy sits in
//! one component, and the tangential components can be quantized more coarsely (weight w < 1) for the bits they
//! would have cost.

use super::bands::Band;
use super::{Coefs, Dequantizer, BLOCK};
use crate::stream::StreamParams;
use crate::wavelet;
#[cfg(not(target_family = "wasm"))]
use std::sync::mpsc::{self, Receiver, Sender};
#[cfg(not(target_family = "wasm"))]
use std::sync::Mutex;
use std::sync::{Arc, OnceLock};

/// A frame at one position of a level's approximation: normal, first tangent, second tangent (rows).
pub type Frame = [[f64; 3]; 3];

/// The frames of every level that has been framed; `by_level[l]` for level l (1 = finest).
#[derive(Debug, Clone, Default)]
pub struct Frames {
    pub by_level: Vec<Option<FrameSlot>>,
}

/// The frames of one level: one per position of its m×m approximation (f32: only reconstruction reads them).
#[derive(Debug, Clone)]
pub struct LevelFrames {
    pub m: usize,
    rows: Vec<[f32; 9]>,
}

/// A level's frames, or where the frames worker will send them. The decoder's scan never reads frames (only
/// reconstruction and finer levels' frames do), so it goes on decoding while a second core computes them from the
/// coefficients as they stood when the level's frame flag came out 1. The arithmetic is the same wherever it runs,
/// so the frames are too. Clones (an incremental decoder's snapshot) share the one result.
#[derive(Clone)]
pub struct FrameSlot(Arc<FrameCell>);

struct FrameCell {
    ready: OnceLock<LevelFrames>,
    /// WebAssembly has no threads, so its frames are always ready (and the channel code stays out of the module).
    #[cfg(not(target_family = "wasm"))]
    job: Mutex<Option<Receiver<std::thread::Result<LevelFrames>>>>,
}

impl std::fmt::Debug for FrameSlot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.0.ready.get() {
            Some(lf) => f.debug_tuple("FrameSlot").field(lf).finish(),
            None => f.write_str("FrameSlot(pending)"),
        }
    }
}

impl FrameSlot {
    pub fn ready(lf: LevelFrames) -> Self {
        FrameSlot(Arc::new(FrameCell {
            ready: OnceLock::from(lf),
            #[cfg(not(target_family = "wasm"))]
            job: Mutex::new(None),
        }))
    }

    /// The frames, waiting for the worker if it is still at work on them.
    #[cfg(target_family = "wasm")]
    pub fn get(&self) -> &LevelFrames {
        self.0
            .ready
            .get()
            .expect("without threads every level's frames are made at once")
    }

    /// The frames, waiting for the worker if it is still at work on them.
    #[cfg(not(target_family = "wasm"))]
    pub fn get(&self) -> &LevelFrames {
        self.0.ready.get_or_init(|| {
            let job = self
                .0
                .job
                .lock()
                .unwrap_or_else(|poisoned| poisoned.into_inner())
                .take()
                .expect("a pending frame slot holds its receiver until the result is kept");
            job.recv()
                .expect("the frames worker answers every job it was given")
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
        })
    }
}

#[cfg(not(target_family = "wasm"))]
type Job = Box<dyn FnOnce() + Send>;

/// One thread that computes a decoder's frames, level after level in the order the scan fixes them, started at the
/// first level that needs it (a thread per level cost 40–60 µs of the scan's time each on a 257² image). A job
/// only reads the frames of levels fixed before it, which this worker finished first, so it never waits on a later
/// one. The thread ends when the decoder and its clones are gone.
#[derive(Clone, Default)]
pub struct FramesWorker {
    #[cfg(not(target_family = "wasm"))]
    jobs: Option<Sender<Job>>,
    /// Starting the thread failed once: the frames are computed on the scan's thread.
    #[cfg(not(target_family = "wasm"))]
    unavailable: bool,
}

impl std::fmt::Debug for FramesWorker {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        #[cfg(not(target_family = "wasm"))]
        let running = self.jobs.is_some();
        #[cfg(target_family = "wasm")]
        let running = false;
        f.write_str(if running {
            "FramesWorker(running)"
        } else {
            "FramesWorker(idle)"
        })
    }
}

#[cfg(not(target_family = "wasm"))]
impl FramesWorker {
    /// Runs `job` on the worker, starting it if needed; gives the job back when no thread can be had.
    fn submit(&mut self, job: Job) -> Result<(), Job> {
        if self.unavailable {
            return Err(job);
        }
        if self.jobs.is_none() {
            let (tx, rx) = mpsc::channel::<Job>();
            let started = std::thread::Builder::new()
                .name("gimcodec-frames".into())
                .spawn(move || {
                    for job in rx {
                        job();
                    }
                });
            if started.is_err() {
                self.unavailable = true;
                return Err(job);
            }
            self.jobs = Some(tx);
        }
        let tx = self.jobs.as_ref().expect("started above");
        tx.send(job).map_err(|e| e.0)
    }
}

impl Frames {
    pub fn new(levels: usize) -> Self {
        Frames {
            by_level: vec![None; levels + 1],
        }
    }

    pub fn is_framed(&self, level: usize) -> bool {
        self.by_level.get(level).is_some_and(Option::is_some)
    }

    /// The frames of `level`, if it has been framed.
    pub fn level(&self, level: usize) -> Option<&LevelFrames> {
        self.by_level.get(level)?.as_ref().map(FrameSlot::get)
    }
}

impl LevelFrames {
    /// `at`'s frame as stored: normal, tangent, tangent, row by row.
    #[inline]
    fn row(&self, x: usize, y: usize) -> &[f32; 9] {
        &self.rows[y.min(self.m - 1) * self.m + x.min(self.m - 1)]
    }

    /// The frame that a coefficient at band coordinates (x, y) of a band of this level uses: the approximation
    /// position it lies nearest to (clamped for the extra column or row of odd sizes).
    #[inline]
    pub fn at(&self, x: usize, y: usize) -> Frame {
        let r = &self.rows[y.min(self.m - 1) * self.m + x.min(self.m - 1)];
        [
            [f64::from(r[0]), f64::from(r[1]), f64::from(r[2])],
            [f64::from(r[3]), f64::from(r[4]), f64::from(r[5])],
            [f64::from(r[6]), f64::from(r[7]), f64::from(r[8])],
        ]
    }
}

/// The tangential weight w of `params` (§3: (k + 1)/16).
/// One weight for every level: growing it or shrinking it by 15–20 % per level toward the coarse ones both cost
/// 0.2–0.5 dB on the corpus (`examples/coder_ablation`).
pub fn tangent_weight(params: &StreamParams) -> f64 {
    f64::from(params.tangent_weight + 1) / 16.0
}

/// (x, y, z) → (normal, w·tangent, w·tangent).
#[inline]
pub fn rotate(f: &Frame, w: f64, c: [f64; 3]) -> [f64; 3] {
    let dot = |r: &[f64; 3]| r[0] * c[0] + r[1] * c[1] + r[2] * c[2];
    [dot(&f[0]), w * dot(&f[1]), w * dot(&f[2])]
}

/// The inverse of `rotate`.
#[inline]
pub fn unrotate(f: &Frame, w: f64, r: [f64; 3]) -> [f64; 3] {
    let (a, b, c) = (r[0], r[1] / w, r[2] / w);
    [
        a * f[0][0] + b * f[1][0] + c * f[2][0],
        a * f[0][1] + b * f[1][1] + c * f[2][1],
        a * f[0][2] + b * f[1][2] + c * f[2][2],
    ]
}

/// Turns the framed levels' coefficients in `planes` (stride `stride`, only positions inside it) back into x, y, z.
pub fn unrotate_planes(
    planes: &mut [Vec<f64>; 3],
    stride: usize,
    bands: &[Band],
    frames: &Frames,
    params: &StreamParams,
) {
    for band in bands {
        let Some(lf) = frames.level(band.level).filter(|_| band.level > 0) else {
            continue;
        };
        if band.x0 + band.w > stride || band.y0 + band.h > stride {
            continue;
        }
        let w = tangent_weight(params);
        for y in 0..band.h {
            for x in 0..band.w {
                let i = (band.y0 + y) * stride + band.x0 + x;
                let r = [planes[0][i], planes[1][i], planes[2][i]];
                if r == [0.0; 3] {
                    continue;
                }
                let c = unrotate(&lf.at(x, y), w, r);
                for k in 0..3 {
                    planes[k][i] = c[k];
                }
            }
        }
    }
}

/// The positions of framed levels where some channel's coefficient is significant, with their frames: the only
/// places where unrotating changes anything (an all-zero vector stays zero). `masks`: the coefficients' block
/// masks are kept (with contexts), so only blocks with something significant are looked into.
pub(super) fn significant_framed<'a>(
    n: usize,
    masks: bool,
    bands: &[Band],
    frames: &'a Frames,
    coefs: &[Coefs; 3],
) -> Vec<(usize, &'a [f32; 9])> {
    let mut out = Vec::new();
    let mut slot = 0;
    for band in bands {
        let blocks = band.w.div_ceil(BLOCK) * band.h.div_ceil(BLOCK);
        let Some(lf) = frames.level(band.level).filter(|_| band.level > 0) else {
            slot += blocks;
            continue;
        };
        if masks {
            // The union of the channels' significance masks, block by block (raster order inside a block).
            super::for_each_significant(
                n,
                std::slice::from_ref(band),
                |k| coefs.iter().fold(0, |m, c| m | c.sig[slot + k]),
                |i| {
                    let (x, y) = (i % n - band.x0, i / n - band.y0);
                    out.push((i, lf.row(x, y)));
                },
            );
        } else {
            for y in 0..band.h {
                let row = (band.y0 + y) * n + band.x0;
                for x in 0..band.w {
                    if coefs.iter().any(|c| c.is_significant(row + x)) {
                        out.push((row + x, lf.row(x, y)));
                    }
                }
            }
        }
        slot += blocks;
    }
    out
}

/// Component `k` of `unrotate_planes`, into the dequantized channel k alone (`plane`, n-wide) at the positions of
/// `significant_framed`: the rotated values come from all three channels' coefficients, so the caller needs only
/// one plane.
pub(super) fn unrotate_channel(
    plane: &mut [f64],
    k: usize,
    at: &[(usize, &[f32; 9])],
    params: &StreamParams,
    coefs: &[Coefs; 3],
) {
    let deq = Dequantizer::new(params);
    let w = tangent_weight(params);
    for &(i, f) in at {
        let r = [
            deq.at(&coefs[0], i),
            deq.at(&coefs[1], i),
            deq.at(&coefs[2], i),
        ];
        let (a, b, c) = (r[0], r[1] / w, r[2] / w);
        // `unrotate`'s component k, the same operations in the same order.
        plane[i] = a * f64::from(f[k]) + b * f64::from(f[3 + k]) + c * f64::from(f[6 + k]);
    }
}

/// The dequantized coefficients of every band coarser than `level`, as they stand now: the m×m approximation
/// (m = w_level) in the transform domain, still rotated where coarser levels are framed, as (position y·m + x,
/// value) per channel, the nonzero ones only. The scan's thread makes this snapshot; the planes are filled where
/// the frames are computed.
fn dequantized_approximation(
    params: &StreamParams,
    bands: &[Band],
    coefs: &[Coefs; 3],
    level: usize,
) -> (Approximation, usize) {
    let n = params.n;
    let m = wavelet::low_size(n, level);
    let deq = Dequantizer::new(params);
    let values = std::array::from_fn(|c| {
        let mut out = Vec::new();
        let mut put = |i: usize| {
            let (x, y) = (i % n, i / n);
            if x < m && y < m {
                out.push(((y * m + x) as u32, deq.at(&coefs[c], i)));
            }
        };
        if params.contexts {
            // Through the blocks' significance masks: when a level's frames are fixed, few of the coarser
            // levels' coefficients are significant.
            // The bands coarser than `level` are a prefix of the coding order (LL, then the coarsest level
            // first), so their block slots are too.
            let coarser = bands
                .iter()
                .take_while(|b| b.level == 0 || b.level > level)
                .count();
            super::for_each_significant(n, &bands[..coarser], |slot| coefs[c].sig[slot], put);
        } else {
            for y in 0..m {
                for x in 0..m {
                    if coefs[c].is_significant(y * n + x) {
                        put(y * n + x);
                    }
                }
            }
        }
        out
    });
    (Approximation(values), m)
}

/// Nonzero values of an m×m approximation per channel (`dequantized_approximation`).
struct Approximation([Vec<(u32, f64)>; 3]);

impl Approximation {
    fn planes(&self, m: usize) -> [Vec<f64>; 3] {
        std::array::from_fn(|c| {
            let mut plane = vec![0.0; m * m];
            for &(i, v) in &self.0[c] {
                plane[i as usize] = v;
            }
            plane
        })
    }
}

/// Images from this size (257²) up get their frames from the worker when there is a second core (never in
/// WebAssembly): below it the thread costs more than it saves (a whole-process 129² decode is ~15 % faster
/// without it).
#[cfg(not(target_family = "wasm"))]
const THREADED_FRAMES_SAMPLES: usize = 257 * 257;

/// The frames of `level` from what `coefs` hold now (see [`frames_of_approximation`]), computed by `worker` when
/// it is given and the image is large enough; the encoder, which rotates with them at once, gives none.
pub(crate) fn level_frames(
    params: &StreamParams,
    bands: &[Band],
    coefs: &[Coefs; 3],
    frames: &Frames,
    level: usize,
    worker: Option<&mut FramesWorker>,
) -> FrameSlot {
    let (planes, m) = dequantized_approximation(params, bands, coefs, level);
    #[cfg(not(target_family = "wasm"))]
    if let Some(worker) =
        worker.filter(|_| params.n * params.n >= THREADED_FRAMES_SAMPLES && super::second_core())
    {
        return on_worker(worker, params, bands, frames, planes, m, level);
    }
    #[cfg(target_family = "wasm")]
    let _ = worker;
    FrameSlot::ready(frames_of_approximation(
        params,
        bands,
        frames,
        planes.planes(m),
        m,
        level,
    ))
}

/// `level_frames` on the worker.
#[cfg(not(target_family = "wasm"))]
fn on_worker(
    worker: &mut FramesWorker,
    params: &StreamParams,
    bands: &[Band],
    frames: &Frames,
    planes: Approximation,
    m: usize,
    level: usize,
) -> FrameSlot {
    let (p, b, f) = (*params, bands.to_vec(), frames.clone());
    let (tx, rx) = mpsc::channel();
    let job: Job = Box::new(move || {
        let lf = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            frames_of_approximation(&p, &b, &f, planes.planes(m), m, level)
        }));
        // The slot may be gone (a decoder dropped mid-stream): nobody wants these frames then.
        let _ = tx.send(lf);
    });
    match worker.submit(job) {
        Ok(()) => FrameSlot(Arc::new(FrameCell {
            ready: OnceLock::new(),
            job: Mutex::new(Some(rx)),
        })),
        // No thread to be had: the same frames, here (the job, planes and all, came back unrun).
        Err(job) => {
            job();
            let lf = rx
                .recv()
                .expect("the job just ran")
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
            FrameSlot::ready(lf)
        }
    }
}

/// The frames of `level` from its dequantized approximation `a` (m×m): the coarser framed levels are unrotated
/// and the coarser levels inverse transformed, then at each approximation position the normal of the approximation
/// surface (central differences, one-sided at the edges), the first tangent along the rows' direction made
/// orthogonal to it, and their cross product. Where the surface is degenerate the frame is the identity with the
/// normal along z, so every position has an orthonormal frame.
fn frames_of_approximation(
    params: &StreamParams,
    bands: &[Band],
    frames: &Frames,
    mut a: [Vec<f64>; 3],
    m: usize,
    level: usize,
) -> LevelFrames {
    // Band coordinates of the coarser levels are the same in an m-wide plane, the layout being nested.
    unrotate_planes(&mut a, m, bands, frames, params);
    let mut scratch = wavelet::Scratch::for_size(m);
    for plane in a.iter_mut() {
        wavelet::inverse_97_with(plane, m, params.levels - level, &mut scratch);
    }
    let p = |x: usize, y: usize| -> [f64; 3] {
        let i = y * m + x;
        [a[0][i], a[1][i], a[2][i]]
    };
    let sub = |u: [f64; 3], v: [f64; 3]| [u[0] - v[0], u[1] - v[1], u[2] - v[2]];
    let cross = |u: [f64; 3], v: [f64; 3]| {
        [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ]
    };
    let dot = |u: [f64; 3], v: [f64; 3]| u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
    let mut rows = Vec::with_capacity(m * m);
    for y in 0..m {
        for x in 0..m {
            let du = sub(p((x + 1).min(m - 1), y), p(x.saturating_sub(1), y));
            let dv = sub(p(x, (y + 1).min(m - 1)), p(x, y.saturating_sub(1)));
            let nrm = cross(du, dv);
            let ln = dot(nrm, nrm).sqrt();
            let t = sub(du, {
                let k = if ln > 0.0 {
                    dot(du, nrm) / (ln * ln)
                } else {
                    0.0
                };
                [nrm[0] * k, nrm[1] * k, nrm[2] * k]
            });
            let lt = dot(t, t).sqrt();
            let f: Frame = if ln > 1e-12 && lt > 1e-12 && ln.is_finite() {
                let nn = [nrm[0] / ln, nrm[1] / ln, nrm[2] / ln];
                let tt = [t[0] / lt, t[1] / lt, t[2] / lt];
                [nn, tt, cross(nn, tt)]
            } else {
                [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
            };
            rows.push([
                f[0][0] as f32,
                f[0][1] as f32,
                f[0][2] as f32,
                f[1][0] as f32,
                f[1][1] as f32,
                f[1][2] as f32,
                f[2][0] as f32,
                f[2][1] as f32,
                f[2][2] as f32,
            ]);
        }
    }
    LevelFrames { m, rows }
}
