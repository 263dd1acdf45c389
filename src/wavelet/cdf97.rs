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
    // The interior as a branch-free zip so that it vectorizes; the mirrored last element (w even) on its own.
    let inner = d.len().min(ns - 1);
    let (body, tail) = d.split_at_mut(inner);
    for ((di, &a), &b) in body.iter_mut().zip(&s[..inner]).zip(&s[1..]) {
        *di += c * (a + b);
    }
    if let Some(dl) = tail.first_mut() {
        *dl += c * (s[inner] + s[ns - 1]);
    }
}

/// s_i += c·(d_{i−1} + d_i), with d_{−1} = d_0 and d past the end mirrored (d_{nd} = d_{nd−1} when w is odd).
#[inline]
fn update(s: &mut [f64], d: &[f64], c: f64) {
    let nd = d.len();
    let ns = s.len();
    s[0] += c * (d[0] + d[0]);
    // s_i for 1 ≤ i < nd has both neighbours; when w is odd the last s mirrors d_{nd−1}.
    for ((si, &a), &b) in s[1..nd].iter_mut().zip(d).zip(&d[1..]) {
        *si += c * (a + b);
    }
    if ns > nd {
        s[nd] += c * (d[nd - 1] + d[nd - 1]);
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

/// `dst_row += c·(a_row + b_row)`, element by element: one lifting step of the vertical transform on a whole row at
/// once, the same operations in the same order as the 1-D step on each column, so the results are identical.
#[inline]
fn lift_row(dst: &mut [f64], a: &[f64], b: &[f64], c: f64) {
    for ((d, &x), &y) in dst.iter_mut().zip(a).zip(b) {
        *d += c * (x + y);
    }
}

/// The vertical lifting steps on the w×w region of an n-wide plane whose rows are in Mallat order (ns low rows,
/// then nd high rows): predict if `predict_step`, else update, with the mirror rules of `predict` and `update`.
fn lift_rows(plane: &mut [f64], n: usize, w: usize, ns: usize, nd: usize, c: f64, predict_step: bool) {
    let (s, d) = plane.split_at_mut(ns * n);
    let row = |i: usize| i * n..i * n + w;
    if predict_step {
        for i in 0..nd {
            let right = if i + 1 < ns { i + 1 } else { ns - 1 };
            let (si, sr) = (&s[row(i)], &s[row(right)]);
            lift_row(&mut d[row(i)], si, sr, c);
        }
    } else {
        for i in 0..ns {
            let left = if i == 0 { 0 } else { i - 1 };
            let right = if i < nd { i } else { nd - 1 };
            let (dl, dr) = (&d[row(left)], &d[row(right)]);
            lift_row(&mut s[row(i)], dl, dr, c);
        }
    }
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
    let (ns, nd) = (w.div_ceil(2), w / 2);
    scale_rows(plane, n, w, ns, SQRT2 / K, K / SQRT2, true);
    lift_rows(plane, n, w, ns, nd, -DELTA, false);
    lift_rows(plane, n, w, ns, nd, -GAMMA, true);
    lift_rows(plane, n, w, ns, nd, -BETA, false);
    lift_rows(plane, n, w, ns, nd, -ALPHA, true);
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

/// The 1-D forward transform of every column of the w×w region (w ≥ 2), row by row in place as
/// `inverse_97_columns`, through `tmp` (which keeps the nd odd rows).
pub fn forward_97_columns(plane: &mut [f64], n: usize, w: usize, tmp: &mut Vec<f64>) {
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
    lift_rows(plane, n, w, ns, nd, ALPHA, true);
    lift_rows(plane, n, w, ns, nd, BETA, false);
    lift_rows(plane, n, w, ns, nd, GAMMA, true);
    lift_rows(plane, n, w, ns, nd, DELTA, false);
    scale_rows(plane, n, w, ns, SQRT2 / K, K / SQRT2, false);
}
