//! The disk's boundary onto the square (paper §3.1): each cut-path gets a whole number of coarse-grid units of the
//! border proportional to its surface length, mates identical; the rotation of the loop is chosen so the four corners
//! fall on cut-nodes or on path vertices that can be pinned there (never on a valence-1 cut-node); vertices along a
//! path are placed by arc length, mates at identical parameters, so mates sample identical surface points.

use super::cut::Disk;
use crate::sideband::{CutPath, PathKind, Sideband};

/// The boundary map: parameter positions of the loop's vertices, the sideband, and how to evaluate each border grid
/// sample on the surface.
#[derive(Debug, Clone)]
pub struct SquareBoundary {
    /// (s, t) in [0, 1]² of each boundary loop position.
    pub uv: Vec<[f64; 2]>,
    pub sideband: Sideband,
    /// For each border position t (0 ≤ t < 4(n−1)): loop positions q, q+1 and λ: the point is (1−λ)·p_q + λ·p_{q+1}.
    pub border: Vec<(usize, usize, f64)>,
}

fn border_uv(n: usize, b: f64) -> [f64; 2] {
    let m = (n - 1) as f64;
    let b = b.rem_euclid(4.0 * m);
    let (i, j) = if b < m {
        (b, 0.0)
    } else if b < 2.0 * m {
        (m, b - m)
    } else if b < 3.0 * m {
        (3.0 * m - b, m)
    } else {
        (0.0, 4.0 * m - b)
    };
    [i / m, j / m]
}

/// Whole-unit lengths proportional to surface length, mates equal, summing to `units`.
fn allocate(disk: &Disk, units: usize) -> Result<Vec<usize>, String> {
    let paths = &disk.paths;
    let total: f64 = paths.iter().map(|p| p.length).sum();
    // Items: a mate pair counts twice, a boundary path once; each represented by its first path.
    let items: Vec<(usize, usize)> = (0..paths.len())
        .filter(|&i| paths[i].mate.is_none_or(|j| j > i))
        .map(|i| (i, if paths[i].mate.is_some() { 2 } else { 1 }))
        .collect();
    let min_units: usize = items.iter().map(|&(_, w)| w).sum();
    if min_units > units {
        return Err(format!(
            "{} cut-paths need at least {min_units} border units but the coarse grid has {units}; use a larger image or coarse grid",
            paths.len()
        ));
    }
    let ideal: Vec<f64> = items
        .iter()
        .map(|&(i, _)| paths[i].length / total.max(f64::MIN_POSITIVE) * units as f64)
        .collect();
    let mut len: Vec<usize> = ideal.iter().map(|&x| (x.floor() as usize).max(1)).collect();
    let used = |len: &[usize]| {
        items
            .iter()
            .zip(len)
            .map(|(&(_, w), &l)| w * l)
            .sum::<usize>()
    };
    let mut guard = 0;
    while used(&len) != units {
        guard += 1;
        if guard > 4 * units + 16 {
            return Err("cannot split the border among the cut-paths".into());
        }
        let rest = units as i64 - used(&len) as i64;
        if rest > 0 {
            // Largest remainder first, among items that fit.
            let pick = (0..items.len())
                .filter(|&k| items[k].1 as i64 <= rest)
                .max_by(|&a, &b| {
                    (ideal[a] - len[a] as f64)
                        .total_cmp(&(ideal[b] - len[b] as f64))
                        .then(b.cmp(&a))
                });
            match pick {
                Some(k) => len[k] += 1,
                None => return Err("cannot split the border among the cut-paths (parity)".into()),
            }
        } else {
            let pick = (0..items.len())
                .filter(|&k| len[k] > 1 && items[k].1 as i64 <= -rest + 1)
                .min_by(|&a, &b| {
                    (ideal[a] - len[a] as f64)
                        .total_cmp(&(ideal[b] - len[b] as f64))
                        .then(a.cmp(&b))
                });
            match pick {
                Some(k) => len[k] -= 1,
                None => return Err("cannot split the border among the cut-paths".into()),
            }
        }
    }
    let mut out = vec![0; paths.len()];
    for (&(i, _), &l) in items.iter().zip(&len) {
        out[i] = l;
        if let Some(j) = paths[i].mate {
            out[j] = l;
        }
    }
    Ok(out)
}

/// Natural arc-length parameter of each vertex of path `i` (0 at its start, 1 at its end).
fn arclength(disk: &Disk, i: usize) -> Vec<f64> {
    let p = &disk.paths[i];
    let m = disk.boundary.len();
    let mut t = vec![0.0; p.len + 1];
    for q in 0..p.len {
        let a = disk.positions[disk.boundary[(p.start + q) % m] as usize];
        let b = disk.positions[disk.boundary[(p.start + q + 1) % m] as usize];
        t[q + 1] = t[q] + super::topo::dist(a, b);
    }
    let total = t[p.len].max(f64::MIN_POSITIVE);
    t.iter_mut().for_each(|x| *x /= total);
    t[p.len] = 1.0;
    t
}

pub fn map_to_square(disk: &Disk, n: usize, coarse: usize) -> Result<SquareBoundary, String> {
    let m = n - 1;
    let unit = if coarse >= 2 && coarse <= n && m.is_multiple_of(coarse - 1) {
        m / (coarse - 1)
    } else {
        1
    };
    let units = 4 * m / unit;
    let paths = &disk.paths;
    let np = paths.len();
    let lens = if disk.octahedral {
        // Half a side each: the south pole on the corners, the equator vertices on the midpoints (`octahedral`).
        if disk.paths.len() != 8 || !units.is_multiple_of(8) {
            return Err(format!(
                "an octahedral cut needs 8 cut-paths and a border of 8k units, not {} and {units}",
                disk.paths.len()
            ));
        }
        vec![units / 8; 8]
    } else {
        allocate(disk, units)?
    };
    // The first path of each pair owns the parameter; its mate reads it reversed.
    let owner: Vec<usize> = (0..np)
        .map(|i| paths[i].mate.map_or(i, |j| i.min(j)))
        .collect();
    let natural: Vec<Vec<f64>> = (0..np)
        .map(|i| {
            if owner[i] == i {
                arclength(disk, i)
            } else {
                Vec::new()
            }
        })
        .collect();
    let loop_len = disk.boundary.len();
    let mut occurrences = std::collections::HashMap::new();
    for &v in &disk.boundary {
        *occurrences.entry(disk.orig[v as usize]).or_insert(0usize) += 1;
    }
    // Path starts in units for rotation s0 = 0.
    let mut start_units = vec![0usize; np];
    for i in 1..np {
        start_units[i] = start_units[i - 1] + lens[i - 1];
    }
    // Try every rotation; keep the one whose corners need the smallest pin moves.
    type Pins = Vec<Vec<(usize, f64)>>;
    let mut best: Option<(f64, usize, Pins)> = None;
    for s0 in 0..units {
        let mut pins: Pins = vec![Vec::new(); np];
        let mut cost = 0.0;
        let mut ok = true;
        for corner in 0..4 {
            let c = corner * m;
            // The path containing border position c.
            let k = (0..np)
                .find(|&k| {
                    let s = ((s0 + start_units[k]) * unit) % (4 * m);
                    (c + 4 * m - s) % (4 * m) < lens[k] * unit
                })
                .expect("paths cover the border");
            let s = ((s0 + start_units[k]) * unit) % (4 * m);
            let o = (c + 4 * m - s) % (4 * m);
            if disk.octahedral && o != 0 {
                ok = false;
                break;
            }
            if o == 0 {
                let v = disk.orig[disk.boundary[paths[k].start % loop_len] as usize];
                if occurrences[&v] == 1 {
                    // A valence-1 cut-node on a corner folds the corner quad onto itself (paper §3.1: rotate).
                    ok = false;
                    break;
                }
                continue;
            }
            let own = owner[k];
            let phi = o as f64 / (lens[k] * unit) as f64;
            let tau = if own == k { phi } else { 1.0 - phi };
            let nat = &natural[own];
            if nat.len() < 3 {
                ok = false;
                break;
            }
            let q = (1..nat.len() - 1)
                .min_by(|&a, &b| (nat[a] - tau).abs().total_cmp(&(nat[b] - tau).abs()))
                .expect("len ≥ 2");
            match pins[own].iter().find(|&&(pq, _)| pq == q) {
                // The same vertex pinned twice at the same parameter (two corners on mates) is consistent.
                Some(&(_, t)) if (t - tau).abs() < 1e-12 => continue,
                Some(_) => {
                    ok = false;
                    break;
                }
                None => pins[own].push((q, tau)),
            }
            cost += (nat[q] - tau).abs();
        }
        if !ok {
            continue;
        }
        // Pins must keep the parameters increasing.
        for p in pins.iter_mut() {
            p.sort_by_key(|a| a.0);
        }
        if pins.iter().any(|p| p.windows(2).any(|w| w[1].1 <= w[0].1)) {
            continue;
        }
        if best.as_ref().is_none_or(|b| cost < b.0) {
            best = Some((cost, s0, pins));
        }
    }
    let (_, s0, pins) =
        best.ok_or("no rotation of the boundary puts the square's corners on path vertices")?;
    // Parameters of each owner path: arc length, remapped piecewise linearly through its pins.
    let tau: Vec<Vec<f64>> = (0..np)
        .map(|i| {
            if owner[i] != i {
                return Vec::new();
            }
            let nat = &natural[i];
            let mut knots = vec![(0usize, 0.0f64)];
            knots.extend(pins[i].iter().copied());
            knots.push((nat.len() - 1, 1.0));
            let mut out = nat.clone();
            for w in knots.windows(2) {
                let ((q0, t0), (q1, t1)) = (w[0], w[1]);
                let (n0, n1) = (nat[q0], nat[q1]);
                for q in q0..=q1 {
                    out[q] = if n1 > n0 {
                        t0 + (nat[q] - n0) / (n1 - n0) * (t1 - t0)
                    } else {
                        t0 + (q - q0) as f64 / (q1 - q0).max(1) as f64 * (t1 - t0)
                    };
                }
            }
            out
        })
        .collect();
    // uv of every loop position: border position = path start + parameter · length (exact at pinned corners).
    let mut uv = vec![[0.0; 2]; loop_len];
    for k in 0..np {
        let own = owner[k];
        let s = ((s0 + start_units[k]) * unit) as f64;
        let l = (lens[k] * unit) as f64;
        for q in 0..=paths[k].len {
            let t = if own == k {
                tau[own][q]
            } else {
                1.0 - tau[own][paths[k].len - q]
            };
            let mut b = s + t * l;
            // Cut-nodes and pinned corners are meant to land on grid points exactly.
            if (b - b.round()).abs() < 1e-7 {
                b = b.round();
            }
            uv[(paths[k].start + q) % loop_len] = border_uv(n, b);
        }
    }
    // Border samples: position t lies in path k at integer offset o; its owner parameter is exact in integers.
    let mut border = Vec::with_capacity(4 * m);
    for t in 0..4 * m {
        let k = (0..np)
            .find(|&k| {
                let s = ((s0 + start_units[k]) * unit) % (4 * m);
                (t + 4 * m - s) % (4 * m) < lens[k] * unit
            })
            .expect("paths cover the border");
        let own = owner[k];
        let s = ((s0 + start_units[k]) * unit) % (4 * m);
        let o = (t + 4 * m - s) % (4 * m);
        let lu = lens[k] * unit;
        let oa = if own == k { o } else { lu - o };
        let x = oa as f64 / lu as f64;
        let ta = &tau[own];
        let q = match ta.iter().position(|&v| v > x) {
            Some(0) => 0,
            Some(q) => q - 1,
            None => ta.len() - 2,
        };
        let lambda = ((x - ta[q]) / (ta[q + 1] - ta[q]).max(f64::MIN_POSITIVE)).clamp(0.0, 1.0);
        // Loop positions of the owner's vertices q and q+1.
        let ps = paths[own].start;
        border.push(((ps + q) % loop_len, (ps + q + 1) % loop_len, lambda));
    }
    let mut label = vec![u32::MAX; np];
    let mut next = 0;
    let sb_paths: Vec<CutPath> = (0..np)
        .map(|k| {
            let kind = match paths[k].mate {
                None => PathKind::Boundary,
                Some(j) if j > k => {
                    label[k] = next;
                    next += 1;
                    PathKind::Open { label: label[k] }
                }
                Some(j) => PathKind::Close { label: label[j] },
            };
            CutPath {
                kind,
                len: (lens[k] * unit) as u32,
            }
        })
        .collect();
    let sideband =
        Sideband::new(n, ((s0 * unit) % (4 * m)) as u32, sb_paths).map_err(|e| e.to_string())?;
    Ok(SquareBoundary {
        uv,
        sideband,
        border,
    })
}
