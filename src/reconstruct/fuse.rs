//! Fusing the cut after lossy decoding (paper §4; `spec/gim.md` §9): every equivalence class of border samples is
//! set to its average, so mates are bit-identical, and the displacements are diffused toward the centre of the
//! square so that no step appears next to the cut.

use crate::sideband::Sideband;

/// Sets every class of mates in `positions` (n×n, raster order) to its average, in place: the fusing of §9 without
/// diffusion.
pub fn average_mates(n: usize, positions: &mut [[f64; 3]], sideband: &Sideband) {
    assert_eq!(positions.len(), n * n, "fuse needs n×n positions");
    assert_eq!(sideband.n(), n, "sideband is for another grid size");
    let mut idx = Vec::new();
    for class in sideband.classes() {
        idx.clear();
        idx.extend(class.iter().map(|&t| {
            let (i, j) = sideband.border_point(t);
            j * n + i
        }));
        let mut sum = [0.0f64; 3];
        for &k in &idx {
            for a in 0..3 {
                sum[a] += positions[k][a];
            }
        }
        let avg = sum.map(|s| s / idx.len() as f64);
        for &k in &idx {
            positions[k] = avg;
        }
    }
}

/// World positions of the fused image (raster order). With `diffuse = false` only the border classes are averaged.
pub fn fuse(n: usize, positions: &[[f64; 3]], sideband: &Sideband, diffuse: bool) -> Vec<[f64; 3]> {
    let mut out = positions.to_vec();
    average_mates(n, &mut out, sideband);
    if diffuse && n > 4 {
        // Border displacement, indexed by grid index (zero off the border, where averaging moves nothing).
        let mut disp = vec![[0.0f64; 3]; n * n];
        for (k, d) in disp.iter_mut().enumerate() {
            let (i, j) = (k % n, k / n);
            if i == 0 || j == 0 || i == n - 1 || j == n - 1 {
                *d = [0, 1, 2].map(|a| out[k][a] - positions[k][a]);
            }
        }
        let e = diffuse_inward(n, &disp);
        for (k, d) in e.iter().enumerate() {
            let (i, j) = (k % n, k / n);
            if i == 0 || j == 0 || i == n - 1 || j == n - 1 {
                continue;
            }
            for a in 0..3 {
                out[k][a] += d[a];
            }
        }
    }
    out
}

/// Harmonic interpolation of the border displacement over a ring of width W, zero at its inner edge.
fn diffuse_inward(n: usize, border: &[[f64; 3]]) -> Vec<[f64; 3]> {
    let w = ((n - 1) / 16).max(2);
    let mut e = border.to_vec();
    let omega = 2.0 / (1.0 + (std::f64::consts::PI / (w as f64 + 1.0)).sin());
    // Points at distance ≥ W from the border stay zero: visit only the ring, in raster order.
    let ring_row = |j: usize| j < w || j > n - 1 - w;
    for _ in 0..4 * w {
        for j in 1..n - 1 {
            let (left, right) = if ring_row(j) {
                (n - 1, n - 1)
            } else {
                (w.min(n - 1), (n - w).max(1))
            };
            for i in (1..left).chain(right.max(left)..n - 1) {
                let k = j * n + i;
                for a in 0..3 {
                    let avg = 0.25 * (e[k - 1][a] + e[k + 1][a] + e[k - n][a] + e[k + n][a]);
                    e[k][a] += omega * (avg - e[k][a]);
                }
            }
        }
    }
    e
}
