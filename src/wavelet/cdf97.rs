//! CDF 9/7 lifting with whole-sample symmetric extension (`spec/gim.md` §6.2).

use super::{predict_step, rows_to_mallat, update_step};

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
    let (ns, nd) = (w.div_ceil(2), w / 2);
    // The first predict reads the samples where they are, interleaved, and writes the halves to `work`; the last
    // update and the scaling write them back. Every value is computed by the same operations in the same order as
    // step by step (§6.2), so the bits are the same.
    work.clear();
    work.resize(w, 0.0);
    let (s, d) = work.split_at_mut(ns);
    for (si, p) in s.iter_mut().zip(x.chunks(2)) {
        *si = p[0];
    }
    let inner = nd.min(ns - 1);
    for ((di, p), &next) in d[..inner]
        .iter_mut()
        .zip(x.chunks_exact(2))
        .zip(s[1..].iter())
    {
        *di = p[1] + ALPHA * (p[0] + next);
    }
    if nd > inner {
        d[inner] = x[w - 1] + ALPHA * (x[w - 2] + x[w - 2]);
    }
    update(s, d, BETA);
    predict(s, d, GAMMA);
    update(s, d, DELTA);
    let (zl, zh) = (SQRT2 / K, K / SQRT2);
    let (xs, xd) = x.split_at_mut(ns);
    for (o, &v) in xs.iter_mut().zip(&*s) {
        *o = v * zl;
    }
    for (o, &v) in xd.iter_mut().zip(&*d) {
        *o = v * zh;
    }
}

pub fn inverse_97_1d(x: &mut [f64], work: &mut Vec<f64>) {
    let w = x.len();
    if w < 2 {
        return;
    }
    let ns = w.div_ceil(2);
    let (zl, zh) = (SQRT2 / K, K / SQRT2);
    // The steps of §6.2 in three passes over the halves (kept in `work`) and one that writes x interleaved: the
    // division of s rides with the first update and the last predict with the interleave, each value computed by
    // the same operations in the same order as step by step, so the bits are the same.
    work.clear();
    work.extend_from_slice(x);
    let (s, d) = work.split_at_mut(ns);
    d.iter_mut().for_each(|v| *v /= zh);
    update_step(s, d, |x, a, b| *x = *x / zl + -DELTA * (a + b));
    predict(s, d, -GAMMA);
    update(s, d, -BETA);
    let c = -ALPHA;
    let nd = d.len();
    let inner = nd.min(ns - 1);
    let (pairs, tail) = x.split_at_mut(2 * inner);
    for (((out, &di), &a), &b) in pairs
        .chunks_exact_mut(2)
        .zip(&d[..inner])
        .zip(&s[..inner])
        .zip(&s[1..])
    {
        out[0] = a;
        out[1] = di + c * (a + b);
    }
    // w even: the last d mirrors s past the end; w odd: the last s stands alone.
    if nd > inner {
        tail[0] = s[inner];
        tail[1] = d[inner] + c * (s[inner] + s[ns - 1]);
    } else {
        tail[0] = s[ns - 1];
    }
}

/// The vertical lifting step `x += c·(a + b)` on whole rows (`super::lift_rows`).
fn lift_rows(plane: &mut [f64], n: usize, w: usize, ns: usize, c: f64, predict: bool) {
    super::lift_rows(plane, n, w, ns, predict, |x, a, b| *x += c * (a + b));
}

/// The 1-D inverse of every column of the w×w region (w ≥ 2), computed row by row in place: the de-scaling and
/// lifting steps run along rows (contiguous, vectorizable) and the final interleave is a permutation of rows,
/// through `tmp` (which keeps the ns low rows).
pub fn inverse_97_columns(plane: &mut [f64], n: usize, w: usize, tmp: &mut Vec<f64>) {
    let ns = w.div_ceil(2);
    let (zl, zh) = (SQRT2 / K, K / SQRT2);
    for r in ns..w {
        plane[r * n..r * n + w].iter_mut().for_each(|v| *v /= zh);
    }
    super::lift_rows(plane, n, w, ns, false, |x, a, b| {
        *x = *x / zl + -DELTA * (a + b)
    });
    lift_rows(plane, n, w, ns, -GAMMA, true);
    lift_rows(plane, n, w, ns, -BETA, false);
    lift_rows(plane, n, w, ns, -ALPHA, true);
    super::rows_from_mallat(plane, n, w, tmp);
}

/// The 1-D forward transform of every column of the w×w region (w ≥ 2), row by row in place as
/// `inverse_97_columns`, through `tmp` (which keeps the nd odd rows).
pub fn forward_97_columns(plane: &mut [f64], n: usize, w: usize, tmp: &mut Vec<f64>) {
    let ns = w.div_ceil(2);
    rows_to_mallat(plane, n, w, tmp);
    lift_rows(plane, n, w, ns, ALPHA, true);
    lift_rows(plane, n, w, ns, BETA, false);
    lift_rows(plane, n, w, ns, GAMMA, true);
    let (zl, zh) = (SQRT2 / K, K / SQRT2);
    // The last update and the low rows' scaling in one pass: the same operations in the same order.
    super::lift_rows(plane, n, w, ns, false, |x, a, b| {
        *x = (*x + DELTA * (a + b)) * zl
    });
    for r in ns..w {
        plane[r * n..r * n + w].iter_mut().for_each(|v| *v *= zh);
    }
}
