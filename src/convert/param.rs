//! Interior parametrization with a fixed convex boundary: positive, symmetrized mean-value (Floater) weights give a
//! flip-free map (Tutte/Floater), and Yoshizawa-style reweighting by per-vertex stretch moves it toward minimal
//! geometric stretch (Sander's L2). Each iteration is one sparse Cholesky solve that reuses the symbolic
//! factorization.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, Mat, Par, Side};

/// Sander's stretch of a parametrized triangle mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stretch {
    /// Normalized L2 stretch (≥ 1; 1 is isometric up to scale). Infinite if a triangle is flipped or flat.
    pub l2: f64,
    /// Worst triangle L∞ stretch, normalized the same way.
    pub linf: f64,
    /// 1 / l2²: the fraction of the samples that are used effectively.
    pub efficiency: f64,
    /// Parametric triangles with area ≤ 0.
    pub flipped: usize,
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Per-triangle (3-D area, parametric area, L2² and L∞²) of the map from parameter to surface.
pub fn triangle_stretch(q: [[f64; 3]; 3], p: [[f64; 2]; 3]) -> (f64, f64, f64, f64) {
    let a3 = 0.5 * norm(cross(sub(q[1], q[0]), sub(q[2], q[0])));
    let a2 = 0.5
        * ((p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[2][0] - p[0][0]) * (p[1][1] - p[0][1]));
    if a2 <= 0.0 {
        return (a3, a2, f64::INFINITY, f64::INFINITY);
    }
    let (s, t) = ([p[0][0], p[1][0], p[2][0]], [p[0][1], p[1][1], p[2][1]]);
    let ss: [f64; 3] = [0, 1, 2].map(|k| {
        (q[0][k] * (t[1] - t[2]) + q[1][k] * (t[2] - t[0]) + q[2][k] * (t[0] - t[1])) / (2.0 * a2)
    });
    let st: [f64; 3] = [0, 1, 2].map(|k| {
        (q[0][k] * (s[2] - s[1]) + q[1][k] * (s[0] - s[2]) + q[2][k] * (s[1] - s[0])) / (2.0 * a2)
    });
    let a = ss.iter().map(|v| v * v).sum::<f64>();
    let c = st.iter().map(|v| v * v).sum::<f64>();
    let b = ss.iter().zip(&st).map(|(x, y)| x * y).sum::<f64>();
    let l2sq = (a + c) / 2.0;
    let linfsq = ((a + c) + ((a - c) * (a - c) + 4.0 * b * b).sqrt()) / 2.0;
    (a3, a2, l2sq, linfsq)
}

pub fn stretch(positions: &[[f64; 3]], faces: &[[u32; 3]], uv: &[[f64; 2]]) -> Stretch {
    let (mut sum3, mut sum2, mut acc, mut worst, mut flipped) = (0.0, 0.0, 0.0, 0.0f64, 0);
    for f in faces {
        let (a3, a2, l2sq, linfsq) =
            triangle_stretch(f.map(|v| positions[v as usize]), f.map(|v| uv[v as usize]));
        if a2 <= 0.0 {
            flipped += 1;
        }
        sum3 += a3;
        sum2 += a2.max(0.0);
        acc += a3 * l2sq;
        worst = worst.max(linfsq);
    }
    let scale = sum2 / sum3;
    let l2 = if flipped > 0 {
        f64::INFINITY
    } else {
        (acc / sum3 * scale).sqrt()
    };
    Stretch {
        l2,
        linf: (worst * scale).sqrt(),
        efficiency: 1.0 / (l2 * l2),
        flipped,
    }
}

/// A sparse SPD system over the interior vertices of a disk, its pattern fixed, its weights changing: the lower
/// triangle is assembled in place (every edge owns one slot), and the symbolic factorization, the factor's storage
/// and the workspace are kept from one solve to the next (each reweighting of a 1M-face mesh is one factorization
/// of half a million unknowns; allocating its ~200 MB afresh cost a fifth of it in page faults).
pub struct Solver {
    /// Interior index of each vertex, or usize::MAX on the boundary.
    index: Vec<usize>,
    interior: Vec<u32>,
    /// Undirected edges (a, b) with their current weight.
    pub edges: Vec<(u32, u32)>,
    /// Lower triangle, column-major: column starts, row indices (the diagonal first in each column) and values.
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    values: Vec<f64>,
    /// The value slot of each edge between two interior vertices (usize::MAX otherwise), and of each diagonal.
    edge_slot: Vec<usize>,
    diag_slot: Vec<usize>,
    factor: Option<Factor>,
}

/// What a factorization of one pattern keeps: its symbolic analysis, and while solves go on the factor's values and
/// the scratch memory (`Solver::release` gives them back between runs of solves).
struct Factor {
    symbolic: SymbolicCholesky<usize>,
    numeric: Option<(Vec<f64>, MemBuffer)>,
}

impl Solver {
    pub fn new(nv: usize, faces: &[[u32; 3]], fixed: &[bool]) -> Solver {
        let mut index = vec![usize::MAX; nv];
        let mut interior = Vec::new();
        for v in 0..nv {
            if !fixed[v] {
                index[v] = interior.len();
                interior.push(v as u32);
            }
        }
        let mut edges: Vec<(u32, u32)> = faces
            .iter()
            .flat_map(|f| (0..3).map(move |k| (f[k].min(f[(k + 1) % 3]), f[k].max(f[(k + 1) % 3]))))
            .collect();
        edges.sort_unstable();
        edges.dedup();
        // Entries (row, column) of the lower triangle, with the edge each comes from.
        let n = interior.len();
        let mut count = vec![1usize; n];
        for &(a, b) in &edges {
            let (ia, ib) = (index[a as usize], index[b as usize]);
            if ia != usize::MAX && ib != usize::MAX {
                count[ia.min(ib)] += 1;
            }
        }
        let mut col_ptr = Vec::with_capacity(n + 1);
        col_ptr.push(0);
        for &c in &count {
            col_ptr.push(col_ptr.last().copied().unwrap_or(0) + c);
        }
        let nnz = col_ptr[n];
        let mut row_idx = vec![0usize; nnz];
        let mut next: Vec<usize> = col_ptr[..n].to_vec();
        let mut diag_slot = vec![0usize; n];
        for (i, slot) in diag_slot.iter_mut().enumerate() {
            row_idx[next[i]] = i;
            *slot = next[i];
            next[i] += 1;
        }
        let mut entries: Vec<(usize, usize, usize)> = Vec::with_capacity(nnz - n);
        for (e, &(a, b)) in edges.iter().enumerate() {
            let (ia, ib) = (index[a as usize], index[b as usize]);
            if ia != usize::MAX && ib != usize::MAX {
                entries.push((ia.min(ib), ia.max(ib), e));
            }
        }
        entries.sort_unstable();
        let mut edge_slot = vec![usize::MAX; edges.len()];
        for (col, row, e) in entries {
            row_idx[next[col]] = row;
            edge_slot[e] = next[col];
            next[col] += 1;
        }
        Solver {
            index,
            interior,
            edges,
            col_ptr,
            row_idx,
            values: vec![0.0; nnz],
            edge_slot,
            diag_slot,
            factor: None,
        }
    }

    /// Solves Σ_j w_ij (u_j − u_i) = 0 at every interior vertex, boundary values taken from `uv`.
    pub fn solve(&mut self, weights: &[f64], uv: &mut [[f64; 2]]) -> Result<(), String> {
        let n = self.interior.len();
        if n == 0 {
            return Ok(());
        }
        let mut diag = vec![0.0; n];
        let mut rhs = Mat::<f64>::zeros(n, 2);
        for ((&(a, b), &w), &slot) in self.edges.iter().zip(weights).zip(&self.edge_slot) {
            let (ia, ib) = (self.index[a as usize], self.index[b as usize]);
            if ia != usize::MAX {
                diag[ia] += w;
            }
            if ib != usize::MAX {
                diag[ib] += w;
            }
            match (ia != usize::MAX, ib != usize::MAX) {
                (true, true) => self.values[slot] = -w,
                (true, false) => {
                    rhs[(ia, 0)] += w * uv[b as usize][0];
                    rhs[(ia, 1)] += w * uv[b as usize][1];
                }
                (false, true) => {
                    rhs[(ib, 0)] += w * uv[a as usize][0];
                    rhs[(ib, 1)] += w * uv[a as usize][1];
                }
                _ => {}
            }
        }
        for (&d, &slot) in diag.iter().zip(&self.diag_slot) {
            self.values[slot] = d;
        }
        let pattern =
            SymbolicSparseColMatRef::new_checked(n, n, &self.col_ptr, None, &self.row_idx);
        let mat = SparseColMatRef::new(pattern, &self.values);
        if self.factor.is_none() {
            let symbolic = factorize_symbolic_cholesky(
                pattern,
                Side::Lower,
                SymmetricOrdering::Amd,
                Default::default(),
            )
            .map_err(|e| format!("{e:?}"))?;
            self.factor = Some(Factor {
                symbolic,
                numeric: None,
            });
        }
        let f = self.factor.as_mut().expect("set above");
        if f.numeric.is_none() {
            let scratch = MemBuffer::try_new(StackReq::or(
                f.symbolic
                    .factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()),
                f.symbolic.solve_in_place_scratch::<f64>(2, Par::Seq),
            ))
            .map_err(|e| format!("{e:?}"))?;
            f.numeric = Some((vec![0.0; f.symbolic.len_val()], scratch));
        }
        let (l_values, scratch) = f.numeric.as_mut().expect("set above");
        // The supernodal factorization clears its values itself (half a gigabyte on a 1M-face mesh); the simplicial
        // one of small systems is given zeros.
        if !matches!(f.symbolic.raw(), SymbolicCholeskyRaw::Supernodal(_)) {
            l_values.fill(0.0);
        }
        let llt = f
            .symbolic
            .factorize_numeric_llt(
                l_values,
                mat,
                Side::Lower,
                Default::default(),
                Par::Seq,
                MemStack::new(scratch),
                Default::default(),
            )
            .map_err(|e| format!("{e:?}"))?;
        llt.solve_in_place_with_conj(Conj::No, rhs.as_mut(), Par::Seq, MemStack::new(scratch));
        for (i, &v) in self.interior.iter().enumerate() {
            uv[v as usize] = [rhs[(i, 0)], rhs[(i, 1)]];
        }
        Ok(())
    }

    /// Gives back the factor's values and the scratch memory (the next solve allocates them again); the pattern and
    /// its symbolic analysis stay.
    pub fn release(&mut self) {
        if let Some(f) = self.factor.as_mut() {
            f.numeric = None;
        }
    }
}

/// Symmetrized mean-value weights of each solver edge: (m_ij + m_ji)/2, m_ij = (tan(α/2) + tan(β/2)) / |e_ij|.
pub fn mean_value_weights(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    edges: &[(u32, u32)],
) -> Vec<f64> {
    let mut w = vec![0.0; edges.len()];
    let find = |a: u32, b: u32| {
        edges
            .binary_search(&(a.min(b), a.max(b)))
            .expect("edge of a face")
    };
    let mean_len = {
        let s: f64 = edges
            .iter()
            .map(|&(a, b)| norm(sub(positions[a as usize], positions[b as usize])))
            .sum();
        s / edges.len().max(1) as f64
    };
    let eps = 1e-12 * mean_len.max(f64::MIN_POSITIVE);
    for f in faces {
        for k in 0..3 {
            let (i, j, l) = (f[k], f[(k + 1) % 3], f[(k + 2) % 3]);
            let (pi, pj, pl) = (
                positions[i as usize],
                positions[j as usize],
                positions[l as usize],
            );
            let (eij, eil) = (sub(pj, pi), sub(pl, pi));
            let (lij, lil) = (norm(eij).max(eps), norm(eil).max(eps));
            let cos = ((eij[0] * eil[0] + eij[1] * eil[1] + eij[2] * eil[2]) / (lij * lil))
                .clamp(-1.0, 1.0);
            let half = (cos.acos() / 2.0).clamp(1e-6, std::f64::consts::FRAC_PI_2 - 1e-6);
            let t = half.tan();
            // Half of m_ij + m_ji: each directed contribution enters the symmetric weight with 1/2.
            w[find(i, j)] += 0.5 * t / lij;
            w[find(i, l)] += 0.5 * t / lil;
        }
    }
    w
}

/// Reweights toward lower stretch until it stops improving: w_ij ← w_ij / ((σ_i + σ_j)/2)^η, keeping the best map.
/// Which stretch of the triangles around a vertex reweights its edges in `minimize_stretch`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reweight {
    /// The L2 stretch (Yoshizawa et al.): the mean over directions.
    L2,
    /// The geometric mean of the L2 and L∞ stretch: some push against anisotropy at no cost in L2 on the corpus.
    Mixed,
    /// The worst direction's stretch (L∞): pushes against anisotropy, where a grid cell spans a fold of the surface.
    Worst,
}

/// Reweights toward minimal stretch for up to `max_iterations` solves, keeping the best map; also says whether it
/// stopped by itself (the step size shrank away) before the cap, in which case more iterations give the same map.
pub fn minimize_stretch(
    solver: &mut Solver,
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    weights: &mut Vec<f64>,
    uv: &mut Vec<[f64; 2]>,
    max_iterations: usize,
    reweight: Reweight,
) -> Result<(Stretch, bool), String> {
    let mut best = stretch(positions, faces, uv);
    let mut converged = false;
    let mut best_uv = uv.clone();
    let mut eta = 1.0;
    for _ in 0..max_iterations {
        let nv = positions.len();
        let (mut num, mut den) = (vec![0.0; nv], vec![0.0; nv]);
        for f in faces {
            let (a3, _, l2sq, linfsq) =
                triangle_stretch(f.map(|v| positions[v as usize]), f.map(|v| uv[v as usize]));
            let l2sq = match reweight {
                Reweight::L2 => l2sq,
                Reweight::Mixed => (l2sq * linfsq).sqrt(),
                Reweight::Worst => linfsq,
            };
            let l2sq = if l2sq.is_finite() { l2sq } else { 1e6 };
            for &v in f {
                num[v as usize] += a3 * l2sq;
                den[v as usize] += a3;
            }
        }
        let sigma: Vec<f64> = (0..nv)
            .map(|v| {
                if den[v] > 0.0 {
                    (num[v] / den[v]).sqrt()
                } else {
                    1.0
                }
            })
            .collect();
        let mean = sigma.iter().sum::<f64>() / nv as f64;
        let trial: Vec<f64> = solver
            .edges
            .iter()
            .zip(weights.iter())
            .map(|(&(a, b), &w)| {
                w / ((sigma[a as usize] + sigma[b as usize]) / (2.0 * mean)).powf(eta)
            })
            .collect();
        let mut next = uv.clone();
        solver.solve(&trial, &mut next)?;
        let s = stretch(positions, faces, &next);
        if s.l2 < best.l2 {
            best = s;
            best_uv = next.clone();
            *weights = trial;
            *uv = next;
        } else {
            eta *= 0.5;
            if eta < 0.1 {
                converged = true;
                break;
            }
        }
    }
    *uv = best_uv;
    Ok((best, converged))
}
