//! CDF 9/7 lifting with whole-sample symmetric extension (`spec/gim.md` §6.2).

use super::{deinterleave, interleave};

const ALPHA: f64 = -1.586134342059924;
const BETA: f64 = -0.052980118572961;
const GAMMA: f64 = 0.882911075530934;
const DELTA: f64 = 0.443506852043971;
const K: f64 = 1.230174104914001;
const SQRT2: f64 = std::f64::consts::SQRT_2;

/// d_i += c·(s_i + s_{i+1}), with s past the end mirrored (s_{ns} = s_{ns−1} when w is even).
#[inline]
fn predict(s: &[f64], d: &mut [f64], c: f64) {
    let ns = s.len();
    for (i, di) in d.iter_mut().enumerate() {
        let right = if i + 1 < ns { s[i + 1] } else { s[ns - 1] };
        *di += c * (s[i] + right);
    }
}

/// s_i += c·(d_{i−1} + d_i), with d_{−1} = d_0 and d past the end mirrored (d_{nd} = d_{nd−1} when w is odd).
#[inline]
fn update(s: &mut [f64], d: &[f64], c: f64) {
    let nd = d.len();
    for (i, si) in s.iter_mut().enumerate() {
        let left = if i == 0 { d[0] } else { d[i - 1] };
        let right = if i < nd { d[i] } else { d[nd - 1] };
        *si += c * (left + right);
    }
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

/// Row r of the w×w region of an n-wide plane.
#[inline]
fn row(plane: &[f64], n: usize, r: usize, w: usize) -> &[f64] {
    &plane[r * n..r * n + w]
}

/// `dst_row += c·(a_row + b_row)`, element by element: one lifting step of the vertical transform on a whole row at
/// once, the same operations in the same order as the 1-D step on each column, so the results are identical.
#[inline]
fn lift_row(dst: &mut [f64], a: &[f64], b: &[f64], c: f64) {
    for ((d, &x), &y) in dst.iter_mut().zip(a).zip(b) {
        *d += c * (x + y);
    }
}

/// The vertical lifting steps on the rows of `tmp` (ns low rows, then nd high rows, each w long): predict if
/// `predict_step`, else update, with the mirror rules of `predict` and `update`.
fn lift_rows(tmp: &mut [f64], w: usize, ns: usize, nd: usize, c: f64, predict_step: bool) {
    let (s, d) = tmp.split_at_mut(ns * w);
    if predict_step {
        for i in 0..nd {
            let right = if i + 1 < ns { i + 1 } else { ns - 1 };
            let (si, sr) = (&s[i * w..i * w + w], &s[right * w..right * w + w]);
            lift_row(&mut d[i * w..i * w + w], si, sr, c);
        }
    } else {
        for i in 0..ns {
            let left = if i == 0 { 0 } else { i - 1 };
            let right = if i < nd { i } else { nd - 1 };
            let (dl, dr) = (&d[left * w..left * w + w], &d[right * w..right * w + w]);
            lift_row(&mut s[i * w..i * w + w], dl, dr, c);
        }
    }
}

/// The 1-D inverse of every column of the w×w region (w ≥ 2), computed row by row: the de-scaling and lifting
/// steps run along rows (contiguous, vectorizable) and the final interleave is a permutation of rows.
pub fn inverse_97_columns(plane: &mut [f64], n: usize, w: usize, tmp: &mut Vec<f64>) {
    let (ns, nd) = (w.div_ceil(2), w / 2);
    tmp.clear();
    for r in 0..w {
        tmp.extend_from_slice(row(plane, n, r, w));
    }
    let zl = SQRT2 / K;
    let zh = K / SQRT2;
    let (s, d) = tmp.split_at_mut(ns * w);
    s.iter_mut().for_each(|v| *v /= zl);
    d.iter_mut().for_each(|v| *v /= zh);
    lift_rows(tmp, w, ns, nd, -DELTA, false);
    lift_rows(tmp, w, ns, nd, -GAMMA, true);
    lift_rows(tmp, w, ns, nd, -BETA, false);
    lift_rows(tmp, w, ns, nd, -ALPHA, true);
    for r in 0..w {
        let src = if r % 2 == 0 { r / 2 } else { ns + r / 2 };
        plane[r * n..r * n + w].copy_from_slice(&tmp[src * w..src * w + w]);
    }
}

/// The 1-D forward transform of every column of the w×w region (w ≥ 2), row by row as `inverse_97_columns`.
pub fn forward_97_columns(plane: &mut [f64], n: usize, w: usize, tmp: &mut Vec<f64>) {
    let (ns, nd) = (w.div_ceil(2), w / 2);
    tmp.clear();
    for r in (0..w).step_by(2).chain((1..w).step_by(2)) {
        tmp.extend_from_slice(row(plane, n, r, w));
    }
    lift_rows(tmp, w, ns, nd, ALPHA, true);
    lift_rows(tmp, w, ns, nd, BETA, false);
    lift_rows(tmp, w, ns, nd, GAMMA, true);
    lift_rows(tmp, w, ns, nd, DELTA, false);
    let zl = SQRT2 / K;
    let zh = K / SQRT2;
    let (s, d) = tmp.split_at_mut(ns * w);
    s.iter_mut().for_each(|v| *v *= zl);
    d.iter_mut().for_each(|v| *v *= zh);
    for r in 0..w {
        plane[r * n..r * n + w].copy_from_slice(&tmp[r * w..r * w + w]);
    }
}
