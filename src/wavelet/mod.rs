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

/// Applies `f` to every row and every column of the top-left w×w region of an n-wide plane: rows first for the
/// forward transform, columns first for the inverse (which undoes them in reverse order).
fn separable<T: Copy + Default>(
    plane: &mut [T],
    n: usize,
    w: usize,
    scratch: &mut Vec<T>,
    columns_first: bool,
    f: &mut impl FnMut(&mut [T]),
) {
    scratch.resize(w, T::default());
    let rows = |plane: &mut [T], f: &mut dyn FnMut(&mut [T])| {
        for j in 0..w {
            f(&mut plane[j * n..j * n + w]);
        }
    };
    let columns = |plane: &mut [T], scratch: &mut Vec<T>, f: &mut dyn FnMut(&mut [T])| {
        for i in 0..w {
            for j in 0..w {
                scratch[j] = plane[j * n + i];
            }
            f(&mut scratch[..w]);
            for j in 0..w {
                plane[j * n + i] = scratch[j];
            }
        }
    };
    if columns_first {
        columns(plane, scratch, f);
        rows(plane, f);
    } else {
        rows(plane, f);
        columns(plane, scratch, f);
    }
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
    let mut scratch = Vec::new();
    let mut work = Vec::new();
    for l in 0..levels {
        let w = low_size(n, l);
        separable(plane, n, w, &mut scratch, false, &mut |x| {
            forward_53_1d(x, &mut work)
        });
    }
}

pub fn inverse_53(plane: &mut [i32], n: usize, levels: usize) {
    let mut scratch = Vec::new();
    let mut work = Vec::new();
    for l in (0..levels).rev() {
        let w = low_size(n, l);
        separable(plane, n, w, &mut scratch, true, &mut |x| {
            inverse_53_1d(x, &mut work)
        });
    }
}

/// Splits x into its even and odd samples (even first) through `work`.
fn deinterleave<T: Copy + Default>(x: &mut [T], work: &mut Vec<T>) {
    let w = x.len();
    let ns = w.div_ceil(2);
    work.clear();
    work.extend(x.iter().step_by(2));
    work.extend(x.iter().skip(1).step_by(2));
    x.copy_from_slice(&work[..w]);
    debug_assert_eq!(work.len(), w);
    let _ = ns;
}

fn interleave<T: Copy + Default>(x: &mut [T], work: &mut Vec<T>) {
    let w = x.len();
    let ns = w.div_ceil(2);
    let (s, d) = x.split_at(ns);
    work.clear();
    for (&a, &b) in s.iter().zip(d) {
        work.push(a);
        work.push(b);
    }
    if ns > d.len() {
        work.push(s[ns - 1]);
    }
    x.copy_from_slice(work);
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
