//! Solves with a supernodal Cholesky factor (faer's layout), one right-hand side at a time, so that the two columns
//! of a parameter-domain system can be solved on two threads.
//!
//! faer's own solve of two columns runs each supernode through its general triangular-solve and matrix-product
//! kernels, and on the small supernodes of a mesh Laplacian that dispatch costs more than the arithmetic: on a
//! 40K-unknown patch (factor of 2M values, 10K supernodes) 5.7 ms for both columns, against 1.8 ms for one column
//! with these plain loops and 2.4 ms for both on two threads. The rounding differs from faer's (another summation
//! order), so only the relaxation, whose result is judged by its stretch and folds rather than reproduced bit for
//! bit, uses it.

use faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky;

/// Scratch of one column's solve: the permuted column and a supernode's off-diagonal rows.
#[derive(Default)]
pub(super) struct ColumnWork {
    permuted: Vec<f64>,
    rows: Vec<f64>,
}

/// Solves L Lᵀ x = b in place for one column `x` (b on entry), where `values` holds L in `symbolic`'s supernodal
/// layout (each supernode column-major: its diagonal block, then the rows of its pattern) and `perm`, if any, is the
/// fill-reducing order as (forward, inverse): row i of the factored system is row forward[i] of the caller's.
pub(super) fn solve_column(
    symbolic: &SymbolicSupernodalCholesky<u32>,
    values: &[f64],
    perm: Option<(&[u32], &[u32])>,
    x: &mut [f64],
    work: &mut ColumnWork,
) {
    let n = x.len();
    let y = &mut work.permuted;
    y.clear();
    match perm {
        Some((forward, _)) => y.extend(forward.iter().map(|&f| x[f as usize])),
        None => y.extend_from_slice(x),
    }
    let begin = symbolic.supernode_begin();
    let end = symbolic.supernode_end();
    let val_ptr = symbolic.col_ptr_for_val();
    let supernodes = symbolic.n_supernodes();
    let rows = &mut work.rows;
    // Forward: L y' = y, supernode by supernode; each one's off-diagonal product is formed once, then scattered.
    for s in 0..supernodes {
        let (start, size) = (begin[s] as usize, (end[s] - begin[s]) as usize);
        let pattern = symbolic.supernode(s).pattern();
        let block = &values[val_ptr[s] as usize..val_ptr[s + 1] as usize];
        let height = size + pattern.len();
        let top = &mut y[start..start + size];
        for j in 0..size {
            let col = &block[j * height..j * height + size];
            let yj = top[j] / col[j];
            top[j] = yj;
            for (t, &l) in top[j + 1..].iter_mut().zip(&col[j + 1..]) {
                *t -= l * yj;
            }
        }
        rows.clear();
        rows.resize(pattern.len(), 0.0);
        for (j, &yj) in top.iter().enumerate() {
            let col = &block[j * height + size..(j + 1) * height];
            for (r, &l) in rows.iter_mut().zip(col) {
                *r += l * yj;
            }
        }
        for (&p, &r) in pattern.iter().zip(rows.iter()) {
            y[p as usize] -= r;
        }
    }
    // Backward: Lᵀ x = y', last supernode first; the rows below a supernode belong to later ones, already solved.
    for s in (0..supernodes).rev() {
        let (start, size) = (begin[s] as usize, (end[s] - begin[s]) as usize);
        let pattern = symbolic.supernode(s).pattern();
        let block = &values[val_ptr[s] as usize..val_ptr[s + 1] as usize];
        let height = size + pattern.len();
        rows.clear();
        rows.extend(pattern.iter().map(|&p| y[p as usize]));
        for j in (0..size).rev() {
            let col = &block[j * height..(j + 1) * height];
            let below = dot(&col[size..], rows);
            let inside = dot(&col[j + 1..size], &y[start + j + 1..start + size]);
            y[start + j] = (y[start + j] - below - inside) / col[j];
        }
    }
    match perm {
        Some((_, inverse)) => {
            for (xi, &i) in x.iter_mut().zip(inverse) {
                *xi = y[i as usize];
            }
        }
        None => x.copy_from_slice(&y[..n]),
    }
}

/// a · b with four partial sums: one running sum would wait on each addition's latency.
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}
