//! The 2-D wavelet transforms of `spec/gim.md` §6.1–6.3: CDF 9/7 (f64 lifting) for lossy coding, LeGall 5/3
//! (integer lifting) for lossless coding, both with whole-sample symmetric extension on any length ≥ 2, in the
//! Mallat layout (low band top-left).

mod cdf97;
mod legall53;

pub use cdf97::{forward_97_1d, inverse_97_1d};
pub use legall53::{forward_53_1d, inverse_53_1d};

/// Size of the low band after `level` levels: w_0 = n, w_l = ⌈w_{l−1}/2⌉.
pub fn low_size(n: usize, level: usize) -> usize {
    let mut w = n;
    for _ in 0..level {
        w = w.div_ceil(2);
    }
    w
}

/// Largest number of levels for an n×n image: no level acts on a 1×1 region.
pub fn max_levels(n: usize) -> usize {
    let mut l = 0;
    let mut w = n;
    while w >= 2 {
        w = w.div_ceil(2);
        l += 1;
    }
    l
}

/// gimcodec's default: the fewest levels that leave a low band of at most 5×5 (6 at 257, 7 at 513; one more level
/// than a 9×9 band is worth +0.1 to +0.4 dB at low rates on the corpus), and at least two where the size allows, so
/// that even tiny images are transformed.
pub fn default_levels(n: usize) -> usize {
    let mut l = max_levels(n).min(2);
    while low_size(n, l) > 5 && l < max_levels(n) {
        l += 1;
    }
    l
}

pub fn forward_97(plane: &mut [f64], n: usize, levels: usize) {
    let mut tmp = Vec::new();
    let mut work = Vec::new();
    for l in 0..levels {
        let w = low_size(n, l);
        if w < 2 {
            continue;
        }
        for j in 0..w {
            forward_97_1d(&mut plane[j * n..j * n + w], &mut work);
        }
        cdf97::forward_97_columns(plane, n, w, &mut tmp);
    }
}

/// `inverse_97_with` with its own scratch (the benches' and tests' form; the decoder reuses one scratch).
#[cfg(any(test, feature = "benchmarks"))]
pub fn inverse_97(plane: &mut [f64], n: usize, levels: usize) {
    inverse_97_with(plane, n, levels, &mut Scratch::default());
}

/// Working memory of the 9/7 transforms, kept by callers that transform many planes so that it is allocated once.
#[derive(Debug, Clone, Default)]
pub struct Scratch {
    rows: Vec<f64>,
    line: Vec<f64>,
}

impl Scratch {
    /// Scratch for planes of side up to n, allocated now (on this thread).
    pub fn for_size(n: usize) -> Self {
        Scratch {
            rows: Vec::with_capacity(n.div_ceil(2) * n),
            line: Vec::with_capacity(n),
        }
    }
}

/// `inverse_97` with the caller's scratch.
pub fn inverse_97_with(plane: &mut [f64], n: usize, levels: usize, scratch: &mut Scratch) {
    for l in (0..levels).rev() {
        let w = low_size(n, l);
        if w < 2 {
            continue;
        }
        cdf97::inverse_97_columns(plane, n, w, &mut scratch.rows);
        for j in 0..w {
            inverse_97_1d(&mut plane[j * n..j * n + w], &mut scratch.line);
        }
    }
}

pub fn forward_53(plane: &mut [i32], n: usize, levels: usize) {
    let (mut rows, mut line) = (Vec::new(), Vec::new());
    for l in 0..levels {
        let w = low_size(n, l);
        if w < 2 {
            continue;
        }
        for j in 0..w {
            forward_53_1d(&mut plane[j * n..j * n + w], &mut line);
        }
        legall53::forward_53_columns(plane, n, w, &mut rows);
    }
}

pub fn inverse_53(plane: &mut [i32], n: usize, levels: usize) {
    let (mut rows, mut line) = (Vec::new(), Vec::new());
    for l in (0..levels).rev() {
        let w = low_size(n, l);
        if w < 2 {
            continue;
        }
        legall53::inverse_53_columns(plane, n, w, &mut rows);
        for j in 0..w {
            inverse_53_1d(&mut plane[j * n..j * n + w], &mut line);
        }
    }
}

/// One predict step, `op(d_i, s_i, s_{i+1})` for every i, with s past the end mirrored (s_{ns} = s_{ns−1} when the
/// length is even). The interior is a branch-free zip so that it vectorizes.
#[inline]
fn predict_step<T: Copy>(s: &[T], d: &mut [T], op: impl Fn(&mut T, T, T)) {
    let ns = s.len();
    let inner = d.len().min(ns - 1);
    let (body, tail) = d.split_at_mut(inner);
    for ((di, &a), &b) in body.iter_mut().zip(&s[..inner]).zip(&s[1..]) {
        op(di, a, b);
    }
    if let Some(dl) = tail.first_mut() {
        op(dl, s[inner], s[ns - 1]);
    }
}

/// One update step, `op(s_i, d_{i−1}, d_i)` for every i, with d_{−1} = d_0 and d past the end mirrored
/// (d_{nd} = d_{nd−1} when the length is odd).
#[inline]
fn update_step<T: Copy>(s: &mut [T], d: &[T], op: impl Fn(&mut T, T, T)) {
    let nd = d.len();
    op(&mut s[0], d[0], d[0]);
    for ((si, &a), &b) in s[1..nd].iter_mut().zip(d).zip(&d[1..]) {
        op(si, a, b);
    }
    if s.len() > nd {
        op(&mut s[nd], d[nd - 1], d[nd - 1]);
    }
}

/// A vertical lifting step on the w×w region of an n-wide plane whose rows are in Mallat order (ns low rows, then
/// nd high rows): a predict step if `predict`, else an update step, applied to whole rows at once (contiguous,
/// vectorizable), with the same operations on each column as the 1-D step, so the results are identical.
fn lift_rows<T: Copy>(
    plane: &mut [T],
    n: usize,
    w: usize,
    ns: usize,
    predict: bool,
    op: impl Fn(&mut T, T, T),
) {
    let nd = w - ns;
    let (s, d) = plane.split_at_mut(ns * n);
    let row = |i: usize| i * n..i * n + w;
    let lift = |dst: &mut [T], a: &[T], b: &[T]| {
        for ((x, &l), &r) in dst.iter_mut().zip(a).zip(b) {
            op(x, l, r);
        }
    };
    if predict {
        for i in 0..nd {
            let right = if i + 1 < ns { i + 1 } else { ns - 1 };
            lift(&mut d[row(i)], &s[row(i)], &s[row(right)]);
        }
    } else {
        for i in 0..ns {
            let left = if i == 0 { 0 } else { i - 1 };
            let right = if i < nd { i } else { nd - 1 };
            lift(&mut s[row(i)], &d[row(left)], &d[row(right)]);
        }
    }
}

/// Permutes the rows of the w×w region into Mallat order (even rows, then odd rows), through `tmp`.
fn rows_to_mallat<T: Copy>(plane: &mut [T], n: usize, w: usize, tmp: &mut Vec<T>) {
    let (ns, nd) = (w.div_ceil(2), w / 2);
    tmp.clear();
    for i in 0..nd {
        tmp.extend_from_slice(&plane[(2 * i + 1) * n..(2 * i + 1) * n + w]);
    }
    // Even row 2i goes to row i ≤ 2i: ascending, it only lands on rows already moved or kept in `tmp`.
    for i in 1..ns {
        plane.copy_within(2 * i * n..2 * i * n + w, i * n);
    }
    for i in 0..nd {
        plane[(ns + i) * n..(ns + i) * n + w].copy_from_slice(&tmp[i * w..i * w + w]);
    }
}

/// The inverse of `rows_to_mallat`.
fn rows_from_mallat<T: Copy>(plane: &mut [T], n: usize, w: usize, tmp: &mut Vec<T>) {
    let (ns, nd) = (w.div_ceil(2), w / 2);
    tmp.clear();
    for r in 0..ns {
        tmp.extend_from_slice(&plane[r * n..r * n + w]);
    }
    // High row i goes to row 2i + 1 ≤ ns + i: ascending, it never lands on a high row not yet moved.
    for i in 0..nd {
        plane.copy_within((ns + i) * n..(ns + i) * n + w, (2 * i + 1) * n);
    }
    for i in 0..ns {
        plane[2 * i * n..2 * i * n + w].copy_from_slice(&tmp[i * w..i * w + w]);
    }
}

/// Splits x into its even and odd samples (even first) through `work`.
fn deinterleave<T: Copy>(x: &mut [T], work: &mut Vec<T>) {
    work.clear();
    work.extend(x.iter().step_by(2));
    work.extend(x.iter().skip(1).step_by(2));
    x.copy_from_slice(work);
}

fn interleave<T: Copy>(x: &mut [T], work: &mut Vec<T>) {
    let ns = x.len().div_ceil(2);
    work.clear();
    work.extend_from_slice(x);
    let (s, d) = work.split_at(ns);
    // Pairs written by index: a push per sample checked the capacity each time and did not vectorize.
    let (pairs, odd) = x.split_at_mut(2 * d.len());
    for ((out, &a), &b) in pairs.chunks_exact_mut(2).zip(s).zip(d) {
        out[0] = a;
        out[1] = b;
    }
    if let Some(last) = odd.first_mut() {
        *last = s[ns - 1];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn level_counts() {
        assert_eq!(default_levels(257), 6);
        assert_eq!(low_size(257, 6), 5);
        assert_eq!(default_levels(513), 7);
        assert_eq!(default_levels(1025), 8);
        assert_eq!(max_levels(257), 9);
        assert_eq!(max_levels(2), 1);
        for k in 1..8 {
            let n = (1 << k) + 1;
            for l in 0..k {
                assert_eq!(low_size(n, l), (1 << (k - l)) + 1);
            }
        }
    }

    fn pseudo(n: usize, seed: u64) -> Vec<f64> {
        let mut s = seed;
        (0..n)
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((s >> 40) % 4096) as f64 - 2048.0
            })
            .collect()
    }

    #[test]
    fn cdf97_inverts_on_all_sizes() {
        for n in [2usize, 3, 4, 5, 9, 16, 17, 33, 100, 129, 257] {
            let levels = max_levels(n);
            let orig = pseudo(n * n, n as u64);
            let mut x = orig.clone();
            forward_97(&mut x, n, levels);
            inverse_97(&mut x, n, levels);
            let err = orig
                .iter()
                .zip(&x)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(err < 1e-9, "n = {n}: max error {err}");
        }
    }

    /// §6.2 step by step, as the spec writes it, one row and one column at a time (forward: rows then columns,
    /// finest level first; inverse: columns then rows, coarsest level first).
    fn cdf97_by_the_spec(plane: &mut [f64], n: usize, levels: usize, forward: bool) {
        const ALPHA: f64 = -1.586134342059924;
        const BETA: f64 = -0.052980118572961;
        const GAMMA: f64 = 0.882911075530934;
        const DELTA: f64 = 0.443506852043971;
        const K: f64 = 1.230174104914001;
        let (zl, zh) = (std::f64::consts::SQRT_2 / K, K / std::f64::consts::SQRT_2);
        let one = |x: &mut [f64]| {
            let ns = x.len().div_ceil(2);
            // s = even samples, d = odd ones (forward input, inverse output).
            let mut split: Vec<f64> = if forward {
                x.iter()
                    .copied()
                    .step_by(2)
                    .chain(x.iter().copied().skip(1).step_by(2))
                    .collect()
            } else {
                x.to_vec()
            };
            let (s, d) = split.split_at_mut(ns);
            if forward {
                predict_step(s, d, |x, a, b| *x += ALPHA * (a + b));
                update_step(s, d, |x, a, b| *x += BETA * (a + b));
                predict_step(s, d, |x, a, b| *x += GAMMA * (a + b));
                update_step(s, d, |x, a, b| *x += DELTA * (a + b));
                s.iter_mut().for_each(|v| *v *= zl);
                d.iter_mut().for_each(|v| *v *= zh);
                x.copy_from_slice(&split);
            } else {
                s.iter_mut().for_each(|v| *v /= zl);
                d.iter_mut().for_each(|v| *v /= zh);
                update_step(s, d, |x, a, b| *x -= DELTA * (a + b));
                predict_step(s, d, |x, a, b| *x -= GAMMA * (a + b));
                update_step(s, d, |x, a, b| *x -= BETA * (a + b));
                predict_step(s, d, |x, a, b| *x -= ALPHA * (a + b));
                for (i, v) in x.iter_mut().enumerate() {
                    *v = split[if i % 2 == 0 { i / 2 } else { ns + i / 2 }];
                }
            }
        };
        let rows = |plane: &mut [f64], w: usize| {
            for r in 0..w {
                one(&mut plane[r * n..r * n + w]);
            }
        };
        let columns = |plane: &mut [f64], w: usize| {
            for col in 0..w {
                let mut c: Vec<f64> = (0..w).map(|r| plane[r * n + col]).collect();
                one(&mut c);
                for (r, v) in c.into_iter().enumerate() {
                    plane[r * n + col] = v;
                }
            }
        };
        let order: Vec<usize> = if forward {
            (0..levels).collect()
        } else {
            (0..levels).rev().collect()
        };
        for l in order {
            let w = low_size(n, l);
            if w < 2 {
                continue;
            }
            if forward {
                rows(plane, w);
                columns(plane, w);
            } else {
                columns(plane, w);
                rows(plane, w);
            }
        }
    }

    /// The encoder's and the decoder's fused passes give the same bits as the spec's steps (the conformance files
    /// depend on it).
    #[test]
    fn cdf97_matches_the_spec_bit_for_bit() {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for n in [2usize, 3, 4, 5, 6, 9, 16, 17, 33, 65, 100, 129] {
            for levels in [1, max_levels(n)] {
                for (forward, seed) in [(true, 11), (false, 7)] {
                    let values = pseudo(n * n, seed + n as u64);
                    let (mut fast, mut spec) = (values.clone(), values);
                    if forward {
                        forward_97(&mut fast, n, levels);
                    } else {
                        inverse_97(&mut fast, n, levels);
                    }
                    cdf97_by_the_spec(&mut spec, n, levels, forward);
                    assert!(
                        bits(&fast) == bits(&spec),
                        "forward {forward}, n = {n}, {levels} levels"
                    );
                }
            }
        }
    }

    #[test]
    fn legall53_wraps_on_hostile_coefficients() {
        // A hostile 5/3 stream can carry coefficients near 2^31: the lifting wraps (§6.3), the same in every
        // build. In a debug build (plain `cargo test`) the unwrapped sums panicked here
        // (`tests/fuzz_findings/chunked_decode/legall53-lifting-overflow`).
        let hostile = |v: i32| {
            let mut p = vec![v; 9 * 9];
            inverse_53(&mut p, 9, 2);
            p
        };
        assert_eq!(hostile(i32::MAX), hostile(i32::MAX));
        assert_eq!(hostile(i32::MIN + 1), hostile(i32::MIN + 1));
    }

    #[test]
    fn legall53_is_exactly_reversible() {
        for n in [2usize, 3, 5, 8, 17, 65, 130] {
            let orig: Vec<i32> = pseudo(n * n, 3).iter().map(|&v| v as i32).collect();
            let mut x = orig.clone();
            forward_53(&mut x, n, max_levels(n));
            assert_ne!(x, orig);
            inverse_53(&mut x, n, max_levels(n));
            assert_eq!(x, orig, "n = {n}");
        }
    }

    #[test]
    fn cdf97_is_close_to_orthonormal() {
        // Energy of each band's synthesis functions: near 1, so one step size for all bands is near-optimal.
        let n = 65;
        let levels = 4;
        let mut worst: f64 = 0.0;
        // Interior functions only: those at the image edge are cut by the mirror.
        for (i, j) in [
            (2usize, 2usize),
            (10, 2),
            (2, 10),
            (40, 40),
            (20, 20),
            (6, 6),
        ] {
            let mut x = vec![0.0; n * n];
            x[j * n + i] = 1.0;
            inverse_97(&mut x, n, levels);
            let e: f64 = x.iter().map(|v| v * v).sum();
            worst = worst.max((e - 1.0).abs());
        }
        assert!(worst < 0.2, "synthesis energies deviate by {worst}");
    }
}
