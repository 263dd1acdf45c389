//! LeGall 5/3 reversible integer lifting (`spec/gim.md` §6.3).

use super::{deinterleave, interleave};

fn predict(s: &[i32], d: &mut [i32], sign: i32) {
    let ns = s.len();
    for (i, di) in d.iter_mut().enumerate() {
        let right = if i + 1 < ns { s[i + 1] } else { s[ns - 1] };
        *di -= sign * ((s[i] + right) >> 1);
    }
}

fn update(s: &mut [i32], d: &[i32], sign: i32) {
    let nd = d.len();
    for (i, si) in s.iter_mut().enumerate() {
        let left = if i == 0 { d[0] } else { d[i - 1] };
        let right = if i < nd { d[i] } else { d[nd - 1] };
        *si += sign * ((left + right + 2) >> 2);
    }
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
