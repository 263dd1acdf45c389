//! Interior parametrization with a fixed convex boundary: positive, symmetrized mean-value (Floater) weights give a
//! flip-free map (Tutte/Floater), and Yoshizawa-style reweighting by per-vertex stretch moves it toward minimal
//! geometric stretch (Sander's L2). Each iteration is one sparse Cholesky solve that reuses the symbolic
//! factorization.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, LltRef, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, Mat, Par, Side};

use super::supernodal::{solve_column, ColumnWork};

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

pub(super) fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub(super) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

pub(super) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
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
    stretch_and_sums(positions, faces, uv, None)
}

/// Per-vertex sums of the faces around each vertex that reweighting uses: Σ area · stretch² (the stretch `reweight`
/// names), and Σ area.
struct VertexSums {
    reweight: Reweight,
    num: Vec<f64>,
    den: Vec<f64>,
}

impl VertexSums {
    fn new(reweight: Reweight, nv: usize) -> VertexSums {
        VertexSums {
            reweight,
            num: vec![0.0; nv],
            den: vec![0.0; nv],
        }
    }

    /// Each vertex's stretch (1 where no face has area), and their mean.
    fn sigma(&self) -> (Vec<f64>, f64) {
        let sigma: Vec<f64> = self
            .num
            .iter()
            .zip(&self.den)
            .map(|(&n, &d)| if d > 0.0 { (n / d).sqrt() } else { 1.0 })
            .collect();
        let mean = sigma.iter().sum::<f64>() / sigma.len() as f64;
        (sigma, mean)
    }
}

/// `stretch`, also accumulating `sums` (cleared first) when given: one pass over the faces for both.
fn stretch_and_sums(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    uv: &[[f64; 2]],
    mut sums: Option<&mut VertexSums>,
) -> Stretch {
    if let Some(s) = sums.as_deref_mut() {
        s.num.fill(0.0);
        s.den.fill(0.0);
    }
    let (mut sum3, mut sum2, mut acc, mut worst, mut flipped) = (0.0, 0.0, 0.0, 0.0f64, 0);
    for f in faces {
        let (a3, a2, l2sq, linfsq) =
            triangle_stretch(f.map(|v| positions[v as usize]), f.map(|v| uv[v as usize]));
        if let Some(s) = sums.as_deref_mut() {
            let sq = match s.reweight {
                Reweight::L2 => l2sq,
                Reweight::Mixed => (l2sq * linfsq).sqrt(),
                Reweight::Worst => linfsq,
            };
            let sq = if sq.is_finite() { sq } else { 1e6 };
            for &v in f {
                s.num[v as usize] += a3 * sq;
                s.den[v as usize] += a3;
            }
        }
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

/// Interior unknowns from which the factorization is ordered by nested dissection (`order`) instead of minimum
/// degree: a quarter faster there; below it no faster, and a different rounding sends the corpus meshes' cut
/// augmentation elsewhere (horse: 76.4 → 71.0 dB), so they keep the order they were tuned with.
const NESTED_DISSECTION_MIN: usize = 200_000;

/// A sparse SPD system over the interior vertices of a disk, its pattern fixed, its weights changing: the lower
/// triangle is assembled in place (every edge owns one slot), and the symbolic factorization, the factor's storage
/// and the workspace are kept from one solve to the next (each reweighting of a 1M-face mesh is one factorization
/// of half a million unknowns; allocating its ~200 MB afresh cost a fifth of it in page faults).
pub struct Solver {
    /// Interior index of each vertex, or usize::MAX on the boundary.
    index: Vec<usize>,
    interior: Vec<u32>,
    /// Undirected edges (a, b), a < b, sorted.
    pub edges: Vec<(u32, u32)>,
    /// The edge of each face's side k (from corner k to corner k + 1).
    pub face_edges: Vec<[u32; 3]>,
    /// Lower triangle, column-major: column starts, row indices (the diagonal first in each column) and values.
    col_ptr: Vec<u32>,
    row_idx: Vec<u32>,
    values: Vec<f64>,
    /// The value slot of each edge between two interior vertices (u32::MAX otherwise); a diagonal's is its column
    /// start.
    edge_slot: Vec<u32>,
    factor: Option<Factor>,
    /// Scratch of `solve_factored_pair`'s two columns.
    pair_work: [ColumnWork; 2],
}

/// What a factorization of one pattern keeps: its symbolic analysis, and while solves go on the factor's values and
/// the scratch memory (`Solver::release` gives them back between runs of solves).
struct Factor {
    /// Shared by the solvers `Solver::fork` makes of one system.
    symbolic: Arc<SymbolicCholesky<u32>>,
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
        // Every face side (a, b) with its corner, sorted: equal sides are one edge.
        let mut sides: Vec<(u32, u32, u32)> = faces
            .iter()
            .enumerate()
            .flat_map(|(f, t)| {
                (0..3).map(move |k| {
                    let (a, b) = (t[k], t[(k + 1) % 3]);
                    (a.min(b), a.max(b), (3 * f + k) as u32)
                })
            })
            .collect();
        sort_by_first(&mut sides, nv, |s| s.0 as usize);
        let mut edges: Vec<(u32, u32)> = Vec::with_capacity(sides.len() / 2 + 1);
        let mut face_edges = vec![[0u32; 3]; faces.len()];
        for &(a, b, corner) in &sides {
            if edges.last() != Some(&(a, b)) {
                edges.push((a, b));
            }
            face_edges[corner as usize / 3][corner as usize % 3] = (edges.len() - 1) as u32;
        }
        // Entries (row, column) of the lower triangle, with the edge each comes from.
        let n = interior.len();
        let mut count = vec![1usize; n];
        for &(a, b) in &edges {
            let (ia, ib) = (index[a as usize], index[b as usize]);
            if ia != usize::MAX && ib != usize::MAX {
                count[ia.min(ib)] += 1;
            }
        }
        let mut start = Vec::with_capacity(n + 1);
        start.push(0);
        for &c in &count {
            start.push(start.last().copied().unwrap_or(0) + c);
        }
        let nnz = start[n];
        let mut row_idx = vec![0u32; nnz];
        let mut next: Vec<usize> = start[..n].to_vec();
        for (i, slot) in next.iter_mut().enumerate() {
            row_idx[*slot] = i as u32;
            *slot += 1;
        }
        let mut entries: Vec<(usize, usize, usize)> = Vec::with_capacity(nnz - n);
        for (e, &(a, b)) in edges.iter().enumerate() {
            let (ia, ib) = (index[a as usize], index[b as usize]);
            if ia != usize::MAX && ib != usize::MAX {
                entries.push((ia.min(ib), ia.max(ib), e));
            }
        }
        sort_by_first(&mut entries, n, |e| e.0);
        let mut edge_slot = vec![u32::MAX; edges.len()];
        for (col, row, e) in entries {
            row_idx[next[col]] = row as u32;
            edge_slot[e] = u32::try_from(next[col]).unwrap_or(u32::MAX);
            next[col] += 1;
        }
        Solver {
            index,
            interior,
            edges,
            face_edges,
            // 32-bit indices halve the pattern and the symbolic factor; a system of 2^32 entries or more (which
            // `solve` refuses) shows as a last column start that is not its entry count.
            col_ptr: start
                .iter()
                .map(|&s| u32::try_from(s).unwrap_or(u32::MAX))
                .collect(),
            row_idx,
            values: vec![0.0; nnz],
            edge_slot,
            factor: None,
            pair_work: Default::default(),
        }
    }

    /// Solves Σ_j w_ij (u_j − u_i) = 0 at every interior vertex, boundary values taken from `uv`.
    pub fn solve(&mut self, weights: &[f64], uv: &mut [[f64; 2]]) -> Result<(), String> {
        let n = self.interior.len();
        if n == 0 {
            return Ok(());
        }
        self.factorize(weights)?;
        let mut rhs = Mat::<f64>::zeros(n, 2);
        for (&(a, b), &w) in self.edges.iter().zip(weights) {
            let (ia, ib) = (self.index[a as usize], self.index[b as usize]);
            match (ia != usize::MAX, ib != usize::MAX) {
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
        self.solve_factored(&mut rhs);
        for (i, &v) in self.interior.iter().enumerate() {
            uv[v as usize] = [rhs[(i, 0)], rhs[(i, 1)]];
        }
        Ok(())
    }

    /// Interior index of each vertex (`usize::MAX` on the boundary), the row of its unknowns.
    pub fn interior_index(&self) -> &[usize] {
        &self.index
    }

    /// Assembles the Laplacian of `weights` over the interior vertices and factors it (numerically; the symbolic
    /// analysis is made once per pattern).
    pub fn factorize(&mut self, weights: &[f64]) -> Result<(), String> {
        let n = self.interior.len();
        if n == 0 {
            return Ok(());
        }
        if self.col_ptr[n] as usize != self.values.len() {
            return Err(format!(
                "{} unknowns with {} matrix entries: more than 32-bit indices hold",
                n,
                self.values.len()
            ));
        }
        let mut diag = vec![0.0; n];
        for ((&(a, b), &w), &slot) in self.edges.iter().zip(weights).zip(&self.edge_slot) {
            let (ia, ib) = (self.index[a as usize], self.index[b as usize]);
            if ia != usize::MAX {
                diag[ia] += w;
            }
            if ib != usize::MAX {
                diag[ib] += w;
            }
            if ia != usize::MAX && ib != usize::MAX {
                self.values[slot as usize] = -w;
            }
        }
        for (&d, &slot) in diag.iter().zip(&self.col_ptr) {
            self.values[slot as usize] = d;
        }
        let pattern =
            SymbolicSparseColMatRef::new_checked(n, n, &self.col_ptr, None, &self.row_idx);
        let mat = SparseColMatRef::new(pattern, &self.values);
        if self.factor.is_none() {
            let symbolic = if n >= NESTED_DISSECTION_MIN {
                let (fwd, inv) = self.dissection();
                let perm = PermRef::new_checked(&fwd, &inv, n);
                factorize_symbolic_cholesky(
                    pattern,
                    Side::Lower,
                    SymmetricOrdering::Custom(perm),
                    Default::default(),
                )
            } else {
                factorize_symbolic_cholesky(
                    pattern,
                    Side::Lower,
                    SymmetricOrdering::Amd,
                    Default::default(),
                )
            }
            .map_err(|e| format!("{e:?}"))?;
            self.factor = Some(Factor {
                symbolic: Arc::new(symbolic),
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
        f.symbolic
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
        Ok(())
    }

    /// Solves the last factored system for the two columns of `rhs` (one row per interior vertex), in place.
    pub fn solve_factored(&mut self, rhs: &mut Mat<f64>) {
        let Some(Factor {
            symbolic,
            numeric: Some((l_values, scratch)),
        }) = self.factor.as_mut()
        else {
            return;
        };
        LltRef::new(symbolic, l_values).solve_in_place_with_conj(
            Conj::No,
            rhs.as_mut(),
            Par::Seq,
            MemStack::new(scratch),
        );
    }

    /// Solves the last factored system for two columns (one value per interior vertex each), in place: with a
    /// supernodal factor, one column per thread by `supernodal::solve_column` (which rounds differently from
    /// `solve_factored`), else as `solve_factored` does.
    pub fn solve_factored_pair(&mut self, columns: [&mut [f64]; 2]) {
        let Some(Factor {
            symbolic,
            numeric: Some((l_values, _)),
        }) = self.factor.as_ref()
        else {
            return;
        };
        let SymbolicCholeskyRaw::Supernodal(supernodal) = symbolic.raw() else {
            let [u, v] = columns;
            let mut rhs = Mat::<f64>::from_fn(u.len(), 2, |i, j| if j == 0 { u[i] } else { v[i] });
            self.solve_factored(&mut rhs);
            for (i, (u, v)) in u.iter_mut().zip(v.iter_mut()).enumerate() {
                (*u, *v) = (rhs[(i, 0)], rhs[(i, 1)]);
            }
            return;
        };
        let perm = symbolic.perm().map(|p| p.arrays());
        let [u, v] = columns;
        let [work_u, work_v] = &mut self.pair_work;
        std::thread::scope(|s| {
            let worker = s.spawn(|| solve_column(supernodal, l_values, perm, v, work_v));
            solve_column(supernodal, l_values, perm, u, work_u);
            worker
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        });
    }

    /// The nested-dissection order of the interior graph, forward and inverse.
    fn dissection(&self) -> (Vec<u32>, Vec<u32>) {
        let n = self.interior.len();
        let below =
            |c: usize| &self.row_idx[self.col_ptr[c] as usize + 1..self.col_ptr[c + 1] as usize];
        let mut ptr = vec![0usize; n + 1];
        for c in 0..n {
            for &r in below(c) {
                ptr[r as usize + 1] += 1;
                ptr[c + 1] += 1;
            }
        }
        for i in 0..n {
            ptr[i + 1] += ptr[i];
        }
        let mut fill = ptr.clone();
        let mut adj = vec![0usize; ptr[n]];
        for c in 0..n {
            for &r in below(c) {
                let r = r as usize;
                adj[fill[r]] = c;
                fill[r] += 1;
                adj[fill[c]] = r;
                fill[c] += 1;
            }
        }
        let fwd: Vec<u32> = super::order::nested_dissection(&ptr, &adj)
            .into_iter()
            .map(|v| v as u32)
            .collect();
        let mut inv = vec![0u32; n];
        for (p, &v) in fwd.iter().enumerate() {
            inv[v as usize] = p as u32;
        }
        (fwd, inv)
    }

    /// A solver of the same system for solves on another thread: the pattern and the symbolic analysis (shared, so
    /// the factorizations are the same) without the factor's values.
    pub fn fork(&self) -> Solver {
        Solver {
            index: self.index.clone(),
            interior: self.interior.clone(),
            edges: self.edges.clone(),
            face_edges: self.face_edges.clone(),
            col_ptr: self.col_ptr.clone(),
            row_idx: self.row_idx.clone(),
            values: self.values.clone(),
            edge_slot: self.edge_slot.clone(),
            factor: self.factor.as_ref().map(|f| Factor {
                symbolic: Arc::clone(&f.symbolic),
                numeric: None,
            }),
            pair_work: Default::default(),
        }
    }

    /// Gives back the factor's values and the scratch memory (the next solve allocates them again); the pattern and
    /// its symbolic analysis stay.
    pub fn release(&mut self) {
        if let Some(f) = self.factor.as_mut() {
            f.numeric = None;
        }
    }
}

/// Sorts `items` as `sort_unstable` does, where `first(item) < buckets` is the leading component of its order and no
/// two items are equal: counted into buckets by that component, then each (a vertex's few edges) sorted alone. Every
/// trial map of the cut search builds a solver, and its two full sorts showed as 3 % of a bunny conversion's time.
fn sort_by_first<T: Ord + Copy>(items: &mut Vec<T>, buckets: usize, first: impl Fn(&T) -> usize) {
    let mut start = vec![0usize; buckets + 1];
    for item in items.iter() {
        start[first(item) + 1] += 1;
    }
    for b in 0..buckets {
        start[b + 1] += start[b];
    }
    let mut next = start.clone();
    let mut sorted = items.clone();
    for &item in items.iter() {
        let b = first(&item);
        sorted[next[b]] = item;
        next[b] += 1;
    }
    for b in 0..buckets {
        sorted[start[b]..start[b + 1]].sort_unstable();
    }
    *items = sorted;
}

/// Symmetrized mean-value weights of each solver edge: (m_ij + m_ji)/2, m_ij = (tan(α/2) + tan(β/2)) / |e_ij|.
pub fn mean_value_weights(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    edges: &[(u32, u32)],
    face_edges: &[[u32; 3]],
) -> Vec<f64> {
    let mut w = vec![0.0; edges.len()];
    let mean_len = {
        let s: f64 = edges
            .iter()
            .map(|&(a, b)| norm(sub(positions[a as usize], positions[b as usize])))
            .sum();
        s / edges.len().max(1) as f64
    };
    let eps = 1e-12 * mean_len.max(f64::MIN_POSITIVE);
    for (f, sides) in faces.iter().zip(face_edges) {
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
            w[sides[k] as usize] += 0.5 * t / lij;
            w[sides[(k + 2) % 3] as usize] += 0.5 * t / lil;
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
/// Once `abandon` is set it stops at the next iteration (its map is then one nobody wants).
#[allow(clippy::too_many_arguments)]
pub fn minimize_stretch(
    solver: &mut Solver,
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    weights: &mut Vec<f64>,
    uv: &mut Vec<[f64; 2]>,
    max_iterations: usize,
    reweight: Reweight,
    abandon: Option<&AtomicBool>,
) -> Result<(Stretch, bool), String> {
    // The per-vertex sums under the current map and under the candidate, and the stretch they give (kept while
    // steps are rejected: the map they start from is the same).
    let nv = positions.len();
    let (mut current, mut candidate) =
        (VertexSums::new(reweight, nv), VertexSums::new(reweight, nv));
    let mut best = stretch_and_sums(positions, faces, uv, Some(&mut current));
    let mut vertex_stretch: Option<(Vec<f64>, f64)> = None;
    let mut converged = false;
    let mut eta = 1.0;
    for _ in 0..max_iterations {
        if abandon.is_some_and(|a| a.load(Ordering::Relaxed)) {
            break;
        }
        let (sigma, mean) = vertex_stretch.get_or_insert_with(|| current.sigma());
        let trial: Vec<f64> = solver
            .edges
            .iter()
            .zip(weights.iter())
            .map(|(&(a, b), &w)| {
                w / ((sigma[a as usize] + sigma[b as usize]) / (2.0 * *mean)).powf(eta)
            })
            .collect();
        let mut next = uv.clone();
        solver.solve(&trial, &mut next)?;
        let s = stretch_and_sums(positions, faces, &next, Some(&mut candidate));
        if s.l2 < best.l2 {
            best = s;
            *weights = trial;
            *uv = next;
            std::mem::swap(&mut current, &mut candidate);
            vertex_stretch = None;
        } else {
            eta *= 0.5;
            if eta < 0.1 {
                converged = true;
                break;
            }
        }
    }
    Ok((best, converged))
}

/// One triangle's share of `relax`'s energy, its 3-D shape kept as the Gram matrix of two edges.
#[derive(Clone, Copy)]
struct RelaxFace {
    /// e1·e1, e1·e2, e2·e2 of the edges from corner 0 to corners 1 and 2.
    m: [f64; 3],
    det_m: f64,
    a3: f64,
}

/// The energy of one parametric triangle (corners `p`) and, when `grad` is given, its gradient with respect to the
/// three corners: a3 · (tr G / 2 + λ·c²), c = (tr G)² / (4 det G) = ((σ₁/σ₂ + σ₂/σ₁)/2)², G the metric of the map
/// from parameter to surface (σ its singular values).
fn relax_face(
    f: &RelaxFace,
    p: [[f64; 2]; 3],
    lambda: f64,
    grad: Option<&mut [[f64; 2]; 3]>,
) -> f64 {
    let (p00, p01) = (p[1][0] - p[0][0], p[2][0] - p[0][0]);
    let (p10, p11) = (p[1][1] - p[0][1], p[2][1] - p[0][1]);
    let det_p = p00 * p11 - p01 * p10;
    if det_p <= 0.0 || f.det_m <= 0.0 {
        return if det_p <= 0.0 { f64::INFINITY } else { 0.0 };
    }
    // X = P⁻¹, K = M X, G = Xᵀ K.
    let inv = 1.0 / det_p;
    let x = [[p11 * inv, -p01 * inv], [-p10 * inv, p00 * inv]];
    let [m00, m01, m11] = f.m;
    let k = [
        [m00 * x[0][0] + m01 * x[1][0], m00 * x[0][1] + m01 * x[1][1]],
        [m01 * x[0][0] + m11 * x[1][0], m01 * x[0][1] + m11 * x[1][1]],
    ];
    let g00 = x[0][0] * k[0][0] + x[1][0] * k[1][0];
    let g01 = x[0][0] * k[0][1] + x[1][0] * k[1][1];
    let g11 = x[0][1] * k[0][1] + x[1][1] * k[1][1];
    let t = g00 + g11;
    let d = f.det_m * inv * inv;
    let conf = t * t / (4.0 * d);
    let e = f.a3 * (0.5 * t + lambda * conf * conf);
    if let Some(grad) = grad {
        // dE/dP = a3 · (c1 · G Xᵀ + c2 · Xᵀ), with Xᵀ = P⁻ᵀ.
        let w = 2.0 * lambda * conf;
        let c1 = -(1.0 + w * t / d);
        let c2 = w * t * t / (2.0 * d);
        let xt = [[x[0][0], x[1][0]], [x[0][1], x[1][1]]];
        let mut dp = [[0.0; 2]; 2];
        for r in 0..2 {
            for c in 0..2 {
                let gx = [g00, g01][r] * xt[0][c] + [g01, g11][r] * xt[1][c];
                dp[r][c] = f.a3 * (c1 * gx + c2 * xt[r][c]);
            }
        }
        // Column 0 of P is p1 − p0, column 1 is p2 − p0.
        grad[1] = [dp[0][0], dp[1][0]];
        grad[2] = [dp[0][1], dp[1][1]];
        grad[0] = [-(dp[0][0] + dp[0][1]), -(dp[1][0] + dp[1][1])];
    }
    e
}

/// Global relaxation of a flip-free map toward low stretch and low anisotropy (an accelerated quadratic proxy,
/// Kovalsky et al. 2016): each step solves a Laplacian standing in for the energy's Hessian (`proxy_weights`,
/// refactored every `PROXY_REFRESH` steps) against the energy's gradient and searches along that direction no
/// farther than the first triangle to flip. The energy is Sander's L2 stretch
/// plus `anisotropy` (in units of the mean L2 stretch²) times ((σ₁/σ₂ + σ₂/σ₁)/2)⁴, which grows steeply where a
/// triangle is squeezed in one direction: the radial slivers along the cut, where neighbouring slivers' different
/// shears make grid cells double back (folded quads) although no triangle is flipped. With `l2_growth`, the
/// relaxation gives up (checked every `WINDOW` steps) once the L2 stretch exceeds the start's by that factor: a
/// caller that would refuse such a map need not wait for the rest. Returns the steps taken.
#[allow(clippy::too_many_arguments)]
pub fn relax(
    solver: &mut Solver,
    proxy: Proxy<'_>,
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    uv: &mut [[f64; 2]],
    iterations: usize,
    anisotropy: f64,
    l2_growth: Option<f64>,
) -> Result<usize, String> {
    let index = solver.interior_index().to_vec();
    let n = index.iter().filter(|&&i| i != usize::MAX).count();
    if n == 0 || iterations == 0 {
        return Ok(0);
    }
    let shapes = relax_shapes(positions, faces);
    let start_stretch = mean_stretch(&shapes, faces, uv);
    let lambda = anisotropy * start_stretch;
    // The parameter area is the square's whatever the map (no triangle flips), so the normalized L2 stretch goes as
    // the square root of the mean of tr G / 2.
    let l2_cap = l2_growth.map(|g| start_stretch * g * g);
    let energy = |uv: &[[f64; 2]]| -> f64 {
        halves(faces.len(), |range| {
            shapes[range.clone()]
                .iter()
                .zip(&faces[range])
                .map(|(s, f)| relax_face(s, f.map(|v| uv[v as usize]), lambda, None))
                .sum::<f64>()
        })
        .into_iter()
        .sum()
    };
    // The gradient of each half of the faces into its own buffer, then summed.
    let mut half_grad = vec![[0.0f64; 2]; uv.len()];
    let mut grad = vec![[0.0f64; 2]; uv.len()];
    let mut e0 = energy(uv);
    if !e0.is_finite() {
        return Ok(0);
    }
    let mut step = 1.0f64;
    let mut steps = 0;
    let mut trial = uv.to_vec();
    // Where the step starts from: the current map, or past it by the momentum.
    let mut y = uv.to_vec();
    let (mut rhs_u, mut rhs_v) = (vec![0.0; n], vec![0.0; n]);
    let mut previous = uv.to_vec();
    let mut dir = vec![[0.0f64; 2]; uv.len()];
    // Energy some steps ago: the relaxation ends when it falls by less than a part in 10⁵ over `WINDOW` steps.
    const WINDOW: usize = 10;
    let mut history = vec![e0];
    for it in 0..iterations {
        match proxy {
            Proxy::Fixed(w) if it == 0 => solver.factorize(w)?,
            Proxy::Refreshed if it % PROXY_REFRESH == 0 => {
                let w = proxy_weights(
                    &shapes,
                    faces,
                    &solver.face_edges,
                    uv,
                    lambda,
                    solver.edges.len(),
                );
                solver.factorize(&w)?;
                // The proxy's scale is the energy's: a whole step is where the search starts again.
                step = 0.5;
            }
            _ => {}
        }
        // Momentum (Nesterov), no farther than the first flip along the last move, dropped when it does not lower
        // the energy.
        let mut y_energy = e0;
        y.copy_from_slice(uv);
        for (d, (x, p)) in dir.iter_mut().zip(uv.iter().zip(&previous)) {
            *d = [x[0] - p[0], x[1] - p[1]];
        }
        let theta = MOMENTUM;
        if steps > 0 {
            for (t, (x, d)) in trial.iter_mut().zip(uv.iter().zip(&dir)) {
                *t = [x[0] + theta * d[0], x[1] + theta * d[1]];
            }
            let e = energy(&trial);
            if e < e0 {
                y.copy_from_slice(&trial);
                y_energy = e;
            }
        }
        {
            let accumulate = |buf: &mut [[f64; 2]], range: std::ops::Range<usize>| {
                buf.iter_mut().for_each(|g| *g = [0.0; 2]);
                for (s, f) in shapes[range.clone()].iter().zip(&faces[range]) {
                    let mut g = [[0.0; 2]; 3];
                    relax_face(s, f.map(|v| y[v as usize]), lambda, Some(&mut g));
                    for k in 0..3 {
                        let gv = &mut buf[f[k] as usize];
                        gv[0] += g[k][0];
                        gv[1] += g[k][1];
                    }
                }
            };
            let mid = faces.len() / 2;
            if faces.len() >= PARALLEL_FACES {
                std::thread::scope(|sc| {
                    let h = sc.spawn(|| accumulate(&mut half_grad, mid..faces.len()));
                    accumulate(&mut grad, 0..mid);
                    h.join().expect("gradient worker");
                });
                for (g, h) in grad.iter_mut().zip(&half_grad) {
                    g[0] += h[0];
                    g[1] += h[1];
                }
            } else {
                accumulate(&mut grad, 0..faces.len());
            }
        }
        for (v, &i) in index.iter().enumerate() {
            if i != usize::MAX {
                rhs_u[i] = -grad[v][0];
                rhs_v[i] = -grad[v][1];
            }
        }
        solver.solve_factored_pair([&mut rhs_u, &mut rhs_v]);
        let mut slope = 0.0;
        for (v, &i) in index.iter().enumerate() {
            dir[v] = if i != usize::MAX {
                [rhs_u[i], rhs_v[i]]
            } else {
                [0.0; 2]
            };
            slope += dir[v][0] * grad[v][0] + dir[v][1] * grad[v][1];
        }
        // Not a descent direction (or NaN): nothing more to gain.
        if slope.is_nan() || slope >= 0.0 {
            break;
        }
        let t_max = max_step(faces, &y, &dir);
        let mut t = (2.0 * step).min(0.9 * t_max);
        let mut accepted = false;
        for _ in 0..30 {
            for (v, (p, d)) in y.iter().zip(&dir).enumerate() {
                trial[v] = [p[0] + t * d[0], p[1] + t * d[1]];
            }
            let e = energy(&trial);
            if e <= y_energy + 1e-4 * t * slope {
                accepted = true;
                previous.copy_from_slice(uv);
                uv.copy_from_slice(&trial);
                e0 = e;
                step = t;
                steps += 1;
                break;
            }
            t *= 0.5;
        }
        if !accepted {
            break;
        }
        history.push(e0);
        if l2_cap.is_some_and(|cap| steps % WINDOW == 0 && mean_stretch(&shapes, faces, uv) > cap) {
            break;
        }
        if history.len() > WINDOW {
            let old = history[history.len() - 1 - WINDOW];
            if (old - e0) < 1e-5 * old {
                break;
            }
        }
    }
    Ok(steps)
}

/// Edge weights of a Laplacian that stands in for the energy's Hessian at `uv`: each triangle's uv cotangent
/// weights (clamped positive) times its energy per parameter area.
fn proxy_weights(
    shapes: &[RelaxFace],
    faces: &[[u32; 3]],
    face_edges: &[[u32; 3]],
    uv: &[[f64; 2]],
    lambda: f64,
    edges: usize,
) -> Vec<f64> {
    let mut w = vec![0.0; edges];
    for ((s, f), sides) in shapes.iter().zip(faces).zip(face_edges) {
        let p = f.map(|v| uv[v as usize]);
        let cross = |u: [f64; 2], v: [f64; 2]| u[0] * v[1] - u[1] * v[0];
        let d = |a: [f64; 2], b: [f64; 2]| [a[0] - b[0], a[1] - b[1]];
        let a2 = 0.5 * cross(d(p[1], p[0]), d(p[2], p[0]));
        if a2 <= 0.0 {
            continue;
        }
        let kappa = 2.0 * relax_face(s, p, lambda, None) / a2;
        for k in 0..3 {
            let (a, b, c) = (p[k], p[(k + 1) % 3], p[(k + 2) % 3]);
            let (u, v) = (d(a, c), d(b, c));
            let cot = (u[0] * v[0] + u[1] * v[1]) / (2.0 * a2);
            w[sides[k] as usize] += 0.5 * kappa * cot.max(0.05);
        }
    }
    // A flat 3-D triangle has no energy and so no stiffness: every edge keeps a floor so the system stays definite.
    let mean = w.iter().sum::<f64>() / w.len().max(1) as f64;
    let floor = 1e-12 * mean.max(f64::MIN_POSITIVE);
    w.iter_mut().for_each(|x| *x = x.max(floor));
    w
}

/// The Laplacian `relax` solves against the gradient.
#[derive(Debug, Clone, Copy)]
pub enum Proxy<'a> {
    /// One of these edge weights, factored once (the mean-value weights: cheap, and enough for the L2 term alone).
    Fixed(&'a [f64]),
    /// `proxy_weights` of the current map, refactored every `PROXY_REFRESH` steps: the anisotropy term's stiff
    /// slivers converge in hundreds of steps instead of thousands (fertility after 300: 5 folded quads instead of 46).
    Refreshed,
}

/// Steps of `relax` between two factorizations of its proxy Hessian.
const PROXY_REFRESH: usize = 10;

/// Faces from which `relax` evaluates its energy and gradient on two threads.
const PARALLEL_FACES: usize = 20_000;

/// `f` over the two halves of 0..len, on two threads when len is at least `PARALLEL_FACES`.
fn halves<R: Send>(len: usize, f: impl Fn(std::ops::Range<usize>) -> R + Sync) -> Vec<R> {
    let mid = len / 2;
    if len < PARALLEL_FACES {
        return vec![f(0..len)];
    }
    std::thread::scope(|s| {
        let h = s.spawn(|| f(mid..len));
        let a = f(0..mid);
        vec![a, h.join().expect("energy worker")]
    })
}

/// How far past the last step the next one starts (Nesterov's momentum, as a constant).
const MOMENTUM: f64 = 0.9;

/// The largest step along `dir` from `uv` before some triangle's area reaches zero (infinity if none does): each
/// triangle's doubled area along the direction is a quadratic in the step.
fn max_step(faces: &[[u32; 3]], uv: &[[f64; 2]], dir: &[[f64; 2]]) -> f64 {
    halves(faces.len(), |range| max_step_of(&faces[range], uv, dir))
        .into_iter()
        .fold(f64::INFINITY, f64::min)
}

fn max_step_of(faces: &[[u32; 3]], uv: &[[f64; 2]], dir: &[[f64; 2]]) -> f64 {
    let mut t_max = f64::INFINITY;
    for f in faces {
        let p = f.map(|v| uv[v as usize]);
        let d = f.map(|v| dir[v as usize]);
        let (ax, ay) = (p[1][0] - p[0][0], p[1][1] - p[0][1]);
        let (bx, by) = (p[2][0] - p[0][0], p[2][1] - p[0][1]);
        let (dax, day) = (d[1][0] - d[0][0], d[1][1] - d[0][1]);
        let (dbx, dby) = (d[2][0] - d[0][0], d[2][1] - d[0][1]);
        let c0 = ax * by - ay * bx;
        let c1 = ax * dby + dax * by - ay * dbx - day * bx;
        let c2 = dax * dby - day * dbx;
        t_max = t_max.min(first_positive_root(c2, c1, c0));
    }
    t_max
}

/// The smallest positive t with c2·t² + c1·t + c0 = 0 (c0 > 0: the area now), or infinity.
///
/// Every case is computed and the answer selected, without branches: over a step's triangles the cases fall at
/// random, so branches on them mispredict (with them `max_step` took twice an energy evaluation's time).
fn first_positive_root(c2: f64, c1: f64, c0: f64) -> f64 {
    let linear = if c1 < 0.0 { -c0 / c1 } else { f64::INFINITY };
    let disc = c1 * c1 - 4.0 * c2 * c0;
    let sq = disc.max(0.0).sqrt();
    // Numerically stable pair of roots.
    let q = -0.5 * (c1 + c1.signum() * sq);
    let (r1, r2) = (q / c2, if q != 0.0 { c0 / q } else { f64::INFINITY });
    let positive = |r: f64| if r > 0.0 { r } else { f64::INFINITY };
    let quadratic = if disc < 0.0 || disc.is_nan() {
        f64::INFINITY
    } else {
        positive(r1).min(positive(r2))
    };
    if c2.abs() < 1e-300 {
        linear
    } else {
        quadratic
    }
}

fn relax_shapes(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> Vec<RelaxFace> {
    faces
        .iter()
        .map(|f| {
            let q = f.map(|v| positions[v as usize]);
            let (e1, e2) = (sub(q[1], q[0]), sub(q[2], q[0]));
            let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
            let m = [dot(e1, e1), dot(e1, e2), dot(e2, e2)];
            let det_m = m[0] * m[2] - m[1] * m[1];
            RelaxFace {
                m,
                det_m,
                a3: 0.5 * det_m.max(0.0).sqrt(),
            }
        })
        .collect()
}

/// The area-weighted mean of tr G / 2 (the L2 stretch², unnormalized): the unit of the anisotropy weight.
fn mean_stretch(shapes: &[RelaxFace], faces: &[[u32; 3]], uv: &[[f64; 2]]) -> f64 {
    let (mut e, mut a) = (0.0, 0.0);
    for (s, f) in shapes.iter().zip(faces) {
        e += relax_face(s, f.map(|v| uv[v as usize]), 0.0, None);
        a += s.a3;
    }
    2.0 * e / a.max(f64::MIN_POSITIVE)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Positions, faces, parameters and boundary flags of a test disk.
    type Patch = (Vec<[f64; 3]>, Vec<[u32; 3]>, Vec<[f64; 2]>, Vec<bool>);

    /// A (k+1)² grid over the unit square, split into triangles, lifted onto a bumpy height field.
    fn bumpy_patch(k: usize) -> Patch {
        let mut positions = Vec::new();
        let mut uv = Vec::new();
        let mut fixed = Vec::new();
        for j in 0..=k {
            for i in 0..=k {
                let (x, y) = (i as f64 / k as f64, j as f64 / k as f64);
                positions.push([
                    x,
                    y,
                    0.3 * (6.0 * x).sin() * (4.0 * y).cos() + 2.0 * x * x * y,
                ]);
                uv.push([x, y]);
                fixed.push(i == 0 || j == 0 || i == k || j == k);
            }
        }
        let at = |i: usize, j: usize| (j * (k + 1) + i) as u32;
        let mut faces = Vec::new();
        for j in 0..k {
            for i in 0..k {
                faces.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
                faces.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
            }
        }
        (positions, faces, uv, fixed)
    }

    #[test]
    fn pair_solve_matches_faer() {
        // Large enough for faer to choose a supernodal factor, whose solve `solve_factored_pair` replaces.
        let (positions, faces, _, fixed) = bumpy_patch(200);
        let mut solver = Solver::new(positions.len(), &faces, &fixed);
        let w = mean_value_weights(&positions, &faces, &solver.edges, &solver.face_edges);
        solver.factorize(&w).unwrap();
        let supernodal = matches!(
            solver.factor.as_ref().map(|f| f.symbolic.raw()),
            Some(SymbolicCholeskyRaw::Supernodal(_))
        );
        assert!(supernodal, "the test system must be factored supernodally");
        let n = solver.interior.len();
        let column = |j: usize| -> Vec<f64> {
            (0..n)
                .map(|i| ((i * 7 + j * 13) % 17) as f64 - 8.0 + 0.25 * j as f64)
                .collect()
        };
        let (mut u, mut v) = (column(0), column(1));
        let mut rhs = Mat::<f64>::from_fn(n, 2, |i, j| if j == 0 { u[i] } else { v[i] });
        solver.solve_factored(&mut rhs);
        solver.solve_factored_pair([&mut u, &mut v]);
        let scale = (0..n)
            .map(|i| rhs[(i, 0)].abs().max(rhs[(i, 1)].abs()))
            .fold(0.0, f64::max);
        for i in 0..n {
            assert!(
                (u[i] - rhs[(i, 0)]).abs() <= 1e-10 * scale,
                "row {i}: {} against {}",
                u[i],
                rhs[(i, 0)]
            );
            assert!(
                (v[i] - rhs[(i, 1)]).abs() <= 1e-10 * scale,
                "row {i}: {} against {}",
                v[i],
                rhs[(i, 1)]
            );
        }
    }

    #[test]
    fn an_abandoned_reweighting_stops() {
        let (positions, faces, uv, fixed) = bumpy_patch(12);
        let mut solver = Solver::new(positions.len(), &faces, &fixed);
        let w0 = mean_value_weights(&positions, &faces, &solver.edges, &solver.face_edges);
        let mut start = uv.clone();
        solver.solve(&w0, &mut start).unwrap();
        let run = |abandon: bool| {
            let mut solver = Solver::new(positions.len(), &faces, &fixed);
            let (mut w, mut uv) = (w0.clone(), start.clone());
            let flag = AtomicBool::new(abandon);
            let (s, _) = minimize_stretch(
                &mut solver,
                &positions,
                &faces,
                &mut w,
                &mut uv,
                8,
                Reweight::L2,
                Some(&flag),
            )
            .unwrap();
            (s.l2, uv)
        };
        let (kept, moved) = run(false);
        let (abandoned, still) = run(true);
        assert!(
            kept < abandoned,
            "the reweighting lowers the stretch: {kept} against {abandoned}"
        );
        assert_ne!(moved, start);
        assert_eq!(
            still, start,
            "an abandoned reweighting leaves its map as it was"
        );
    }

    #[test]
    fn bucket_sort_equals_a_full_sort() {
        let mut state = 12345u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 33) as u32
        };
        let items: Vec<(u32, u32, u32)> =
            (0..5000).map(|k| (next() % 97, next() % 13, k)).collect();
        let mut expected = items.clone();
        expected.sort_unstable();
        let mut sorted = items;
        sort_by_first(&mut sorted, 97, |t| t.0 as usize);
        assert_eq!(sorted, expected);
    }

    #[test]
    fn relax_face_gradient_matches_differences() {
        let q = [[0.0, 0.0, 0.0], [1.0, 0.2, 0.3], [0.1, 0.9, -0.4]];
        let p = [[0.1, 0.2], [0.9, 0.25], [0.3, 0.35]];
        let shape = relax_shapes(&q, &[[0, 1, 2]])[0];
        for lambda in [0.0, 0.5] {
            let mut g = [[0.0; 2]; 3];
            relax_face(&shape, p, lambda, Some(&mut g));
            for v in 0..3 {
                for c in 0..2 {
                    let h = 1e-7;
                    let (mut a, mut b) = (p, p);
                    a[v][c] += h;
                    b[v][c] -= h;
                    let fd = (relax_face(&shape, a, lambda, None)
                        - relax_face(&shape, b, lambda, None))
                        / (2.0 * h);
                    assert!(
                        (fd - g[v][c]).abs() <= 1e-5 * fd.abs().max(1.0),
                        "λ {lambda}, corner {v}, axis {c}: analytic {} vs {fd}",
                        g[v][c]
                    );
                }
            }
        }
    }

    #[test]
    fn relax_lowers_stretch_and_never_flips() {
        let (positions, faces, squeezed, fixed) = {
            let (p, f, mut uv, fixed) = bumpy_patch(12);
            // A squeezed start: interior vertices pushed toward one corner, still an embedding.
            for (q, &b) in uv.iter_mut().zip(&fixed) {
                if !b {
                    *q = [q[0] * q[0], q[1] * q[1] * q[1]];
                }
            }
            (p, f, uv, fixed)
        };
        let before = stretch(&positions, &faces, &squeezed);
        assert_eq!(before.flipped, 0);
        let mut solver = Solver::new(positions.len(), &faces, &fixed);
        let weights = mean_value_weights(&positions, &faces, &solver.edges, &solver.face_edges);
        for (proxy, anisotropy) in [(Proxy::Refreshed, 0.001), (Proxy::Fixed(&weights), 0.0)] {
            let mut uv = squeezed.clone();
            let steps = relax(
                &mut solver,
                proxy,
                &positions,
                &faces,
                &mut uv,
                200,
                anisotropy,
                None,
            )
            .unwrap();
            let after = stretch(&positions, &faces, &uv);
            assert!(steps > 0, "{proxy:?}");
            assert_eq!(after.flipped, 0, "{proxy:?}: relaxation flipped a triangle");
            assert!(
                after.l2 < before.l2,
                "{proxy:?}: L2 stretch {} → {}",
                before.l2,
                after.l2
            );
            for ((a, b), &f) in squeezed.iter().zip(&uv).zip(&fixed) {
                if f {
                    assert_eq!(a, b, "{proxy:?}: a boundary vertex moved");
                }
            }
        }
    }

    #[test]
    fn relax_survives_flat_triangles() {
        let (mut positions, faces, mut uv, fixed) = bumpy_patch(8);
        // Vertex (4, 4) onto (5, 4): the two triangles on that edge have no area in 3-D.
        positions[4 * 9 + 4] = positions[4 * 9 + 5];
        let mut solver = Solver::new(positions.len(), &faces, &fixed);
        relax(
            &mut solver,
            Proxy::Refreshed,
            &positions,
            &faces,
            &mut uv,
            100,
            0.001,
            None,
        )
        .unwrap();
        assert_eq!(stretch(&positions, &faces, &uv).flipped, 0);
        assert!(uv.iter().all(|p| p[0].is_finite() && p[1].is_finite()));
    }

    #[test]
    fn first_positive_root_is_the_first_zero_of_the_area() {
        // (t − 2)(t − 5) = t² − 7t + 10.
        assert!((first_positive_root(1.0, -7.0, 10.0) - 2.0).abs() < 1e-12);
        // 3 − t: linear.
        assert!((first_positive_root(0.0, -1.0, 3.0) - 3.0).abs() < 1e-12);
        // Never zero ahead.
        assert_eq!(first_positive_root(1.0, 1.0, 1.0), f64::INFINITY);
        assert_eq!(first_positive_root(0.0, 1.0, 1.0), f64::INFINITY);
    }
}
