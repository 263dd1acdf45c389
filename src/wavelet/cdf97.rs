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
