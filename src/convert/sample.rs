//! Sampling the parametrized disk on the n×n grid: interior grid points by rasterizing the parametric triangles,
//! border grid points from the boundary map (so mates are bit-identical), and a normal map from the surface's smooth
//! normals at its own resolution.

use super::cut::Disk;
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
