//! CDF 9/7 lifting with whole-sample symmetric extension (`spec/gim.md` §6.2).

use super::{
    deinterleave, interleave, predict_step, rows_from_mallat, rows_to_mallat, update_step,
};

const ALPHA: f64 = -1.586134342059924;
const BETA: f64 = -0.052980118572961;
const GAMMA: f64 = 0.882911075530934;
const DELTA: f64 = 0.443506852043971;
const K: f64 = 1.230174104914001;
const SQRT2: f64 = std::f64::consts::SQRT_2;

/// d_i += c·(s_i + s_{i+1}), with s past the end mirrored.
#[inline]
fn predict(s: &[f64], d: &mut [f64], c: f64) {
    predict_step(s, d, |x, a, b| *x += c * (a + b));
}

/// s_i += c·(d_{i−1} + d_i), with d mirrored at both ends.
#[inline]
fn update(s: &mut [f64], d: &[f64], c: f64) {
    update_step(s, d, |x, a, b| *x += c * (a + b));
}

pub fn forward_97_1d(x: &mut [f64], work: &mut Vec<f64>) {
    let w = x.len();
    if w < 2 {
        return;
    }
    deinterleave(x, work);
    let (s, d) = x.split_at_mut(w.div_ceil(2));
    predict(s, d, ALPHA);
    update(s, d, BETA);
    predict(s, d, GAMMA);
    update(s, d, DELTA);
    let zl = SQRT2 / K;
    let zh = K / SQRT2;
    s.iter_mut().for_each(|v| *v *= zl);
    d.iter_mut().for_each(|v| *v *= zh);
}

pub fn inverse_97_1d(x: &mut [f64], work: &mut Vec<f64>) {
    let w = x.len();
    if w < 2 {
        return;
    }
    {
        let (s, d) = x.split_at_mut(w.div_ceil(2));
        let zl = SQRT2 / K;
        let zh = K / SQRT2;
        s.iter_mut().for_each(|v| *v /= zl);
        d.iter_mut().for_each(|v| *v /= zh);
        update(s, d, -DELTA);
        predict(s, d, -GAMMA);
        update(s, d, -BETA);
        predict(s, d, -ALPHA);
    }
    interleave(x, work);
}

/// The vertical lifting step `x += c·(a + b)` on whole rows (`super::lift_rows`).
fn lift_rows(plane: &mut [f64], n: usize, w: usize, ns: usize, c: f64, predict: bool) {
    super::lift_rows(plane, n, w, ns, predict, |x, a, b| *x += c * (a + b));
}

/// Scales rows 0..ns of the w×w region by `zs` and rows ns..w by `zd` (multiplying, or dividing when `divide`).
fn scale_rows(plane: &mut [f64], n: usize, w: usize, ns: usize, zs: f64, zd: f64, divide: bool) {
    for r in 0..w {
        let z = if r < ns { zs } else { zd };
        let x = &mut plane[r * n..r * n + w];
        if divide {
            x.iter_mut().for_each(|v| *v /= z);
        } else {
            x.iter_mut().for_each(|v| *v *= z);
        }
    }
}

/// The 1-D inverse of every column of the w×w region (w ≥ 2), computed row by row in place: the de-scaling and
/// lifting steps run along rows (contiguous, vectorizable) and the final interleave is a permutation of rows,
/// through `tmp` (which keeps the ns low rows).
pub fn inverse_97_columns(plane: &mut [f64], n: usize, w: usize, tmp: &mut Vec<f64>) {
    let ns = w.div_ceil(2);
    scale_rows(plane, n, w, ns, SQRT2 / K, K / SQRT2, true);
    lift_rows(plane, n, w, ns, -DELTA, false);
    lift_rows(plane, n, w, ns, -GAMMA, true);
    lift_rows(plane, n, w, ns, -BETA, false);
    lift_rows(plane, n, w, ns, -ALPHA, true);
    rows_from_mallat(plane, n, w, tmp);
}

/// The 1-D forward transform of every column of the w×w region (w ≥ 2), row by row in place as
/// `inverse_97_columns`, through `tmp` (which keeps the nd odd rows).
pub fn forward_97_columns(plane: &mut [f64], n: usize, w: usize, tmp: &mut Vec<f64>) {
    let ns = w.div_ceil(2);
    rows_to_mallat(plane, n, w, tmp);
    lift_rows(plane, n, w, ns, ALPHA, true);
    lift_rows(plane, n, w, ns, BETA, false);
    lift_rows(plane, n, w, ns, GAMMA, true);
    lift_rows(plane, n, w, ns, DELTA, false);
    scale_rows(plane, n, w, ns, SQRT2 / K, K / SQRT2, false);
}
