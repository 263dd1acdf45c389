//! LeGall 5/3 reversible integer lifting (`spec/gim.md` §6.3).

use super::{
    deinterleave, interleave, lift_rows, predict_step, rows_from_mallat, rows_to_mallat,
    update_step,
};

// The arithmetic wraps in 32 bits (§6.3): only a hostile stream's coefficients can overflow, and wrapping gives them
// the same samples in every build instead of a panic in a debug one.

/// ⌊(a + b)/2⌋.
#[inline]
fn half(a: i32, b: i32) -> i32 {
    a.wrapping_add(b) >> 1
}

/// ⌊(a + b + 2)/4⌋.
#[inline]
fn quarter(a: i32, b: i32) -> i32 {
    a.wrapping_add(b).wrapping_add(2) >> 2
}

/// d_i −= sign·⌊(s_i + s_{i+1})/2⌋, with s past the end mirrored.
#[inline]
fn predict(s: &[i32], d: &mut [i32], sign: i32) {
    predict_step(s, d, |x, a, b| {
        *x = x.wrapping_sub(sign.wrapping_mul(half(a, b)))
    });
}

/// s_i += sign·⌊(d_{i−1} + d_i + 2)/4⌋, with d mirrored at both ends.
#[inline]
fn update(s: &mut [i32], d: &[i32], sign: i32) {
    update_step(s, d, |x, a, b| {
        *x = x.wrapping_add(sign.wrapping_mul(quarter(a, b)))
    });
}

pub fn forward_53_1d(x: &mut [i32], work: &mut Vec<i32>) {
    let w = x.len();
    if w < 2 {
        return;
    }
    deinterleave(x, work);
    let (s, d) = x.split_at_mut(w.div_ceil(2));
    predict(s, d, 1);
    update(s, d, 1);
}

pub fn inverse_53_1d(x: &mut [i32], work: &mut Vec<i32>) {
    let w = x.len();
    if w < 2 {
        return;
    }
    {
        let (s, d) = x.split_at_mut(w.div_ceil(2));
        update(s, d, -1);
        predict(s, d, -1);
    }
    interleave(x, work);
}

/// The 1-D forward transform of every column of the w×w region (w ≥ 2), row by row in place, through `tmp`.
pub fn forward_53_columns(plane: &mut [i32], n: usize, w: usize, tmp: &mut Vec<i32>) {
    let ns = w.div_ceil(2);
    rows_to_mallat(plane, n, w, tmp);
    lift_rows(plane, n, w, ns, true, |x, a, b| {
        *x = x.wrapping_sub(half(a, b))
    });
    lift_rows(plane, n, w, ns, false, |x, a, b| {
        *x = x.wrapping_add(quarter(a, b))
    });
}

/// The inverse of `forward_53_columns`.
pub fn inverse_53_columns(plane: &mut [i32], n: usize, w: usize, tmp: &mut Vec<i32>) {
    let ns = w.div_ceil(2);
    lift_rows(plane, n, w, ns, false, |x, a, b| {
        *x = x.wrapping_sub(quarter(a, b))
    });
    lift_rows(plane, n, w, ns, true, |x, a, b| {
        *x = x.wrapping_add(half(a, b))
    });
    rows_from_mallat(plane, n, w, tmp);
}
