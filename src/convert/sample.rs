//! Sampling the parametrized disk on the n×n grid: interior grid points by rasterizing the parametric triangles,
//! border grid points from the boundary map (so mates are bit-identical), and a normal map from the surface's smooth
//! normals at its own resolution.

use super::cut::Disk;
use super::param::{cross, dot, sub};
use super::square::SquareBoundary;

/// Positions at the n×n grid points (i/(n−1), j/(n−1)), raster order.
pub fn sample_geometry(
    disk: &Disk,
    uv: &[[f64; 2]],
    boundary: &SquareBoundary,
    n: usize,
) -> Vec<[f64; 3]> {
    let mut out = rasterize(disk, uv, n, n, &disk.positions);
    let m = n - 1;
    for (t, &(a, b, l)) in boundary.border.iter().enumerate() {
        let (pa, pb) = (
            disk.positions[disk.boundary[a] as usize],
            disk.positions[disk.boundary[b] as usize],
        );
        let (i, j) = crate::sideband::border_point(n, t as u64);
        out[j * n + i] = Some([0, 1, 2].map(|k| (1.0 - l) * pa[k] + l * pb[k]));
    }
    let _ = m;
    let mut pos: Vec<[f64; 3]> = fill_missing(out, n);
    for (k, &to) in boundary.sideband.fuse_map().iter().enumerate() {
        pos[k] = pos[to];
    }
    pos
}

/// Interpolates per-vertex `values` at the grid points (a/(w − 1), b/(h − 1)): geometry samples and normal-map texels
/// alike.
fn rasterize(
    disk: &Disk,
    uv: &[[f64; 2]],
    w: usize,
    h: usize,
    values: &[[f64; 3]],
) -> Vec<Option<[f64; 3]>> {
    let mut out = vec![None; w * h];
    let (sx, sy) = ((w - 1) as f64, (h - 1) as f64);
    let eps = 1e-9;
    for f in &disk.faces {
        let p = f.map(|v| uv[v as usize]);
        let x = p.map(|q| q[0] * sx);
        let y = p.map(|q| q[1] * sy);
        let (x0, x1) = (
            x.iter().copied().fold(f64::INFINITY, f64::min),
            x.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        );
        let (y0, y1) = (
            y.iter().copied().fold(f64::INFINITY, f64::min),
            y.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        );
        let den = (y[1] - y[2]) * (x[0] - x[2]) + (x[2] - x[1]) * (y[0] - y[2]);
        if den.abs() < 1e-300 {
            continue;
        }
        let (ia, ib) = (
            (x0 - eps).ceil().max(0.0) as usize,
            ((x1 + eps).floor().max(-1.0) as i64).min(w as i64 - 1),
        );
        let (ja, jb) = (
            (y0 - eps).ceil().max(0.0) as usize,
            ((y1 + eps).floor().max(-1.0) as i64).min(h as i64 - 1),
        );
        for j in ja as i64..=jb {
            for i in ia as i64..=ib {
                let (px, py) = (i as f64, j as f64);
                let l0 = ((y[1] - y[2]) * (px - x[2]) + (x[2] - x[1]) * (py - y[2])) / den;
                let l1 = ((y[2] - y[0]) * (px - x[2]) + (x[0] - x[2]) * (py - y[2])) / den;
                let l2 = 1.0 - l0 - l1;
                if l0 < -eps || l1 < -eps || l2 < -eps {
                    continue;
                }
                let k = j as usize * w + i as usize;
                if out[k].is_none() {
                    let v = f.map(|q| values[q as usize]);
                    out[k] = Some([0, 1, 2].map(|c| l0 * v[0][c] + l1 * v[1][c] + l2 * v[2][c]));
                }
            }
        }
    }
    out
}

/// Grid points no triangle covered (round-off at shared edges): take a covered neighbour's value.
fn fill_missing(mut out: Vec<Option<[f64; 3]>>, w: usize) -> Vec<[f64; 3]> {
    let h = out.len() / w;
    for _ in 0..4 {
        let missing: Vec<usize> = (0..out.len()).filter(|&k| out[k].is_none()).collect();
        if missing.is_empty() {
            break;
        }
        for k in missing {
            let (i, j) = (k % w, k / w);
            let cands = [
                (i.wrapping_sub(1), j),
                (i + 1, j),
                (i, j.wrapping_sub(1)),
                (i, j + 1),
            ];
            if let Some(v) = cands
                .iter()
                .filter(|&&(a, b)| a < w && b < h)
                .find_map(|&(a, b)| out[b * w + a])
            {
                out[k] = Some(v);
            }
        }
    }
    out.into_iter().map(|v| v.unwrap_or([0.0; 3])).collect()
}

/// Area-weighted smooth vertex normals of a triangle mesh.
pub fn vertex_normals(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> Vec<[f64; 3]> {
    let mut nrm = vec![[0.0f64; 3]; positions.len()];
    for f in faces {
        let [a, b, c] = f.map(|v| positions[v as usize]);
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let w = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let x = [
            u[1] * w[2] - u[2] * w[1],
            u[2] * w[0] - u[0] * w[2],
            u[0] * w[1] - u[1] * w[0],
        ];
        for &v in f {
            for k in 0..3 {
                nrm[v as usize][k] += x[k];
            }
        }
    }
    nrm.iter()
        .map(|n| {
            let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            if l > 0.0 {
                n.map(|c| c / l)
            } else {
                [0.0, 0.0, 1.0]
            }
        })
        .collect()
}

/// The surface points at the parameters of an m×m attribute image's texels (texel (a, b) at (a/(m − 1), b/(m − 1))).
pub fn surface_points(disk: &Disk, uv: &[[f64; 2]], m: usize) -> Vec<[f64; 3]> {
    fill_missing(rasterize(disk, uv, m, m, &disk.positions), m)
}

/// An m×m normal map, texel (a, b) at parameter (a/(m − 1), b/(m − 1)) (`spec/gim.md` §8), 8-bit per channel.
pub fn sample_normals(
    disk: &Disk,
    uv: &[[f64; 2]],
    normals: &[[f64; 3]],
    res: usize,
) -> crate::image::SampleGrid {
    let raw = fill_missing(rasterize(disk, uv, res, res, normals), res);
    let samples = raw
        .iter()
        .map(|n| {
            let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2])
                .sqrt()
                .max(f64::MIN_POSITIVE);
            n.map(|c| (((c / l) + 1.0) / 2.0 * 255.0).round().clamp(0.0, 255.0) as u16)
        })
        .collect();
    crate::image::SampleGrid::new(res, 8, samples).expect("normal map of the right size")
}

/// How far (in samples, per coordinate) `quantize_unfolded` may move a value from the exact surface point to unfold a
/// cell, and how far across the surface (along its normal) the move may take the sample. The horse's lossless 257²
/// image has 1,035 folded quads rounded to the nearest; with values up to 1 / 2 / 4 samples away and no bound
/// across, 313 / 81 / 24, but the symmetric rms distance grows 0.27 % (−0.02 dB); with up to 8 samples along and 2
/// across, 23 folded quads for +0.05 % (10⁶ samples each way). The bound across is for 257² and shrinks with the
/// cell on finer grids (horse at 513²: 3,277 → 61 folded quads for +0.06 %).
const UNFOLD_REACH: u16 = 8;
const UNFOLD_ACROSS: f64 = 2.0;

/// Moves `quantize_unfolded` may try per sample of the image, at most.
const UNFOLD_TRIES_PER_SAMPLE: usize = 16;

/// The 12-bit samples of `positions` in `frame`: each value rounded to the nearest, except where a value at most
/// `UNFOLD_REACH` samples from the exact one (and at most `UNFOLD_ACROSS` across the surface) unfolds grid cells
/// around its sample. Where the map is very anisotropic a cell is a sliver a few samples wide, and its corners make a
/// bow tie from a fraction of a sample's offset (its two diagonal splits face opposite ways: a dark speck wherever
/// normals come from the geometry); the fold is not in the surface, so a move of a few samples, mostly along the
/// surface, removes it. Greedy, cell by cell, over the cells
/// folded after rounding: the one value (of the cell's four corners, three coordinates each) whose move removes the
/// most folds around its sample, the smallest move across the surface (along its normal) on a tie, each reach tried
/// only on the folds a shorter one leaves; no move adds a fold. Border samples keep the nearest (mates stay
/// identical).
pub fn quantize_unfolded(
    n: usize,
    positions: &[[f64; 3]],
    frame: &crate::image::Frame,
    bit_depth: u8,
) -> Vec<[u16; 3]> {
    let max = crate::image::max_sample(bit_depth);
    let mut q: Vec<[u16; 3]> = positions
        .iter()
        .map(|&p| frame.quantize(p, bit_depth))
        .collect();
    if n < 3 {
        return q;
    }
    let exact = |k: usize| [0, 1, 2].map(|a| (positions[k][a] - frame.origin[a]) / frame.scale);
    // Sample units: the frame's one scale for all axes keeps every triangle's orientation.
    let folded = |q: &[[u16; 3]], i: usize, j: usize| -> bool {
        let at = |k: usize| q[k].map(f64::from);
        crate::metric::cell_folds(
            at(j * n + i),
            at(j * n + i + 1),
            at((j + 1) * n + i),
            at((j + 1) * n + i + 1),
        )
    };
    // Folded cells among the four that hold interior sample (i, j).
    let around = |q: &[[u16; 3]], i: usize, j: usize| -> usize {
        [(i - 1, j - 1), (i, j - 1), (i - 1, j), (i, j)]
            .into_iter()
            .filter(|&(ci, cj)| folded(q, ci, cj))
            .count()
    };
    // A finer grid is nearer the surface, so a move across it costs more of its error.
    let across_limit = UNFOLD_ACROSS * (256.0 / (n - 1) as f64).min(1.0);
    let mut cells: Vec<(usize, usize)> = (0..n - 1)
        .flat_map(|j| (0..n - 1).map(move |i| (i, j)))
        .filter(|&(i, j)| folded(&q, i, j))
        .collect();
    // Moves tried in all: a map folded nearly everywhere (a bad Floater map) costs no more than a few times a clean
    // one's whole rounding.
    let mut budget = UNFOLD_TRIES_PER_SAMPLE * n * n;
    // A move only ever lowers the folds of the cells that hold its sample, so the folded cells are among these. The
    // reach widens only for the folds that a shorter one leaves.
    for reach in [1, 2, 4, UNFOLD_REACH] {
        for _ in 0..8 {
            cells.retain(|&(i, j)| folded(&q, i, j));
            let mut changed = false;
            for &(i, j) in &cells {
                if budget == 0 {
                    return q;
                }
                if !folded(&q, i, j) {
                    continue;
                }
                let mut best: Option<(usize, usize, u16)> = None;
                let (mut best_gain, mut best_cost) = (0, f64::INFINITY);
                for (si, sj) in [(i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1)] {
                    if si == 0 || sj == 0 || si == n - 1 || sj == n - 1 {
                        continue;
                    }
                    let k = sj * n + si;
                    let s = exact(k);
                    let du = sub(exact(k + 1), exact(k - 1));
                    let dv = sub(exact(k + n), exact(k - n));
                    let nrm = cross(du, dv);
                    let len = dot(nrm, nrm).sqrt().max(f64::MIN_POSITIVE);
                    let before = around(&q, si, sj);
                    for c in 0..3 {
                        let v = q[k][c];
                        let nearest = crate::image::round_sample(s[c], max);
                        let lo = nearest.saturating_sub(reach);
                        let hi = nearest.saturating_add(reach).min(max);
                        for other in lo..=hi {
                            if other == v {
                                continue;
                            }
                            let mut moved = q[k].map(f64::from);
                            moved[c] = f64::from(other);
                            let d = sub(moved, s);
                            let across = (dot(d, nrm) / len).abs();
                            if across > across_limit {
                                continue;
                            }
                            budget = budget.saturating_sub(1);
                            q[k][c] = other;
                            let after = around(&q, si, sj);
                            q[k][c] = v;
                            if after >= before {
                                continue;
                            }
                            let cost = across + 0.1 * dot(d, d).sqrt();
                            let gain = before - after;
                            if gain > best_gain || (gain == best_gain && cost < best_cost) {
                                (best_gain, best_cost) = (gain, cost);
                                best = Some((k, c, other));
                            }
                        }
                    }
                }
                if let Some((k, c, other)) = best {
                    q[k][c] = other;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
    }
    q
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::Frame;

    /// A strip of surface a few samples wide one way and rippled across: rounded to the nearest its cells make bow
    /// ties; the unfolding rounding leaves at most a quarter of them, moves no value farther than its reach, and keeps
    /// the border at the nearest.
    #[test]
    fn unfolding_rounding_removes_bow_ties_within_its_reach() {
        let n = 33;
        let frame = Frame {
            origin: [0.0; 3],
            scale: 1.0,
        };
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut noise = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let positions: Vec<[f64; 3]> = (0..n * n)
            .map(|k| {
                let (i, j) = ((k % n) as f64, (k / n) as f64);
                let wobble = noise();
                [
                    100.0 + 40.0 * i + 3.0 * wobble,
                    100.0 + 0.45 * j + 0.2 * (0.7 * i).sin(),
                    2000.0 + 30.0 * (0.3 * i).sin() + 2.0 * (0.5 * j).cos(),
                ]
            })
            .collect();
        let nearest: Vec<[u16; 3]> = positions.iter().map(|&p| frame.quantize(p, 12)).collect();
        let unfolded = quantize_unfolded(n, &positions, &frame, 12);
        let world = |q: &[[u16; 3]]| q.iter().map(|s| s.map(f64::from)).collect::<Vec<_>>();
        let before = crate::metric::folded_quads(n, &world(&nearest));
        let after = crate::metric::folded_quads(n, &world(&unfolded));
        let exact = crate::metric::folded_quads(n, &positions);
        assert_eq!(exact, 0, "the strip itself should not fold");
        assert!(
            before >= 20,
            "the strip should fold when rounded to the nearest: {before}"
        );
        assert!(after * 4 <= before, "{before} → {after} folded quads");
        for (k, (q, p)) in unfolded.iter().zip(&positions).enumerate() {
            let (i, j) = (k % n, k / n);
            if i == 0 || j == 0 || i == n - 1 || j == n - 1 {
                assert_eq!(*q, nearest[k], "border sample {k} moved");
            }
            for c in 0..3 {
                assert!(
                    (f64::from(q[c]) - p[c]).abs() <= f64::from(UNFOLD_REACH) + 0.5,
                    "sample {k} moved {} from {}",
                    q[c],
                    p[c]
                );
            }
        }
    }
}
