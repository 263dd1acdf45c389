//! Repair of meshes from strangers, between cleaning and validation: vertices closer than a tolerance relative to
//! the bounding box are welded (and the faces that collapse dropped), then pinch vertices and non-manifold edges are
//! split, so that every edge has at most two triangles and every vertex one fan of them. Everything done is counted:
//! nothing is repaired silently. What cannot be repaired (a Möbius strip) is left to validation to refuse.

use super::validate::edge_groups;
use super::{clean, CleanReport, Mesh};
use std::collections::HashMap;

/// Vertices closer than this fraction of the bounding-box diagonal are one vertex.
pub const WELD_TOLERANCE: f64 = 1e-6;

/// What `repair` did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RepairReport {
    /// Vertices moved onto a nearby one (within `WELD_TOLERANCE` of the diagonal) and merged with it.
    pub welded_close: usize,
    /// What cleaning after that weld dropped (faces it made degenerate or duplicate).
    pub cleaning: CleanReport,
    /// Edges that had more than two triangles.
    pub nonmanifold_edges: usize,
    /// Vertex copies made so that each fan of triangles around a vertex has its own (pinch vertices, and the ends
    /// of non-manifold edges).
    pub split_vertices: usize,
}

impl RepairReport {
    /// Whether anything was changed.
    pub fn changed(&self) -> bool {
        self.welded_close + self.nonmanifold_edges + self.split_vertices > 0
            || self.cleaning.degenerate + self.cleaning.duplicate > 0
    }

    /// One line for the user, e.g. "1 pinch vertex split into 2".
    pub fn summary(&self) -> String {
        if !self.changed() {
            return "nothing to repair".into();
        }
        let mut parts = Vec::new();
        if self.welded_close > 0 {
            parts.push(format!(
                "{} vertices within {WELD_TOLERANCE:e} of the diagonal welded ({} faces dropped)",
                self.welded_close,
                self.cleaning.degenerate + self.cleaning.duplicate
            ));
        }
        if self.nonmanifold_edges > 0 {
            parts.push(format!(
                "{} non-manifold edges split into sheets",
                self.nonmanifold_edges
            ));
        }
        if self.split_vertices > 0 {
            parts.push(format!(
                "{} vertex copies made for separate fans (pinch vertices)",
                self.split_vertices
            ));
        }
        parts.join(", ")
    }
}

/// Snaps every vertex within `tol` of an earlier kept one onto it; returns how many moved.
fn snap_close(positions: &mut [[f64; 3]], tol: f64) -> usize {
    if !(tol > 0.0 && tol.is_finite()) {
        return 0;
    }
    let cell = |p: [f64; 3]| p.map(|c| (c / tol).floor() as i64);
    // Kept vertices by cell: the first of each cell in `head`, the others chained through `next`.
    let mut head: HashMap<[i64; 3], u32> = HashMap::with_capacity(positions.len());
    let mut next = vec![u32::MAX; positions.len()];
    let mut moved = 0;
    for i in 0..positions.len() {
        let p = positions[i];
        let c = cell(p);
        let mut found = None;
        'search: for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let mut k = head.get(&[c[0] + dx, c[1] + dy, c[2] + dz]).copied();
                    while let Some(at) = k {
                        let q = positions[at as usize];
                        let d2: f64 = (0..3).map(|a| (p[a] - q[a]) * (p[a] - q[a])).sum();
                        if d2 <= tol * tol {
                            found = Some(q);
                            break 'search;
                        }
                        k = Some(next[at as usize]).filter(|&n| n != u32::MAX);
                    }
                }
            }
        }
        match found {
            Some(q) => {
                positions[i] = q;
                moved += 1;
            }
            None => {
                if let Some(old) = head.insert(c, i as u32) {
                    next[i] = old;
                }
            }
        }
    }
    moved
}

/// Splits vertices so that the triangles around each form one fan. Two triangles stay joined at a vertex when they
/// share an edge through it that has exactly those two triangles: across a non-manifold edge nothing is joined, so
/// each sheet meeting there keeps its own fan around both ends (a head and an eye touching along an edge part
/// there). A non-manifold edge whose sheets are still one fan at both ends (joined elsewhere) is then cut: its
/// triangles beyond a consistently oriented pair get their own copies of its two vertices. Returns (non-manifold
/// edges, copies made).
fn split_fans(mesh: &mut Mesh) -> (usize, usize) {
    let (nonmanifold, mut copies) = split_fans_once(mesh);
    if nonmanifold > 0 {
        copies += cut_remaining_nonmanifold(mesh);
    }
    (nonmanifold, copies)
}

/// One face's use of an undirected edge, as `validate::edge_groups` lists them: (low vertex, high vertex, face,
/// position k of the edge t[k] → t[k+1] in the face).
type EdgeUse = (u32, u32, u32, u8);

/// Whether face `f` runs its edge `k` from the lower vertex index to the higher.
fn forward(mesh: &Mesh, &(_, _, f, k): &EdgeUse) -> bool {
    let t = mesh.triangles[f as usize];
    t[k as usize] < t[(k as usize + 1) % 3]
}

/// The last resort of `split_fans`: per-triangle vertex copies at edges that still have more than two triangles.
fn cut_remaining_nonmanifold(mesh: &mut Mesh) -> usize {
    let mut copies = 0;
    let edges = edge_groups(mesh);
    for faces in edges.chunk_by(|x, y| (x.0, x.1) == (y.0, y.1)) {
        if faces.len() <= 2 {
            continue;
        }
        let (a, b) = (faces[0].0, faces[0].1);
        // Keep a pair that traverses the edge both ways (one consistent sheet), cut every other triangle loose.
        let keep_fwd = faces.iter().position(|x| forward(mesh, x));
        let keep_bwd = faces.iter().position(|x| !forward(mesh, x));
        let keep = match (keep_fwd, keep_bwd) {
            (Some(x), Some(y)) => [x, y],
            _ => [0, 1],
        };
        for (k, &(_, _, f, _)) in faces.iter().enumerate() {
            if keep.contains(&k) {
                continue;
            }
            for v in [a, b] {
                let n = mesh.positions.len() as u32;
                mesh.positions.push(mesh.positions[v as usize]);
                copies += 1;
                for c in mesh.triangles[f as usize].iter_mut() {
                    if *c == v {
                        *c = n;
                    }
                }
            }
        }
    }
    copies
}

fn split_fans_once(mesh: &mut Mesh) -> (usize, usize) {
    let nf = mesh.triangles.len();
    // neighbour[3f + k]: the face joined to f across its edge k.
    let mut neighbour = vec![u32::MAX; 3 * nf];
    let mut nonmanifold = 0;
    for faces in edge_groups(mesh).chunk_by(|x, y| (x.0, x.1) == (y.0, y.1)) {
        match faces {
            [(_, _, f, kf), (_, _, g, kg)] => {
                neighbour[3 * *f as usize + *kf as usize] = *g;
                neighbour[3 * *g as usize + *kg as usize] = *f;
            }
            [_] => {}
            _ => nonmanifold += 1,
        }
    }
    // Faces around each vertex, grouped into fans by a small union-find.
    let nv = mesh.positions.len();
    let mut start = vec![0u32; nv + 1];
    for t in &mesh.triangles {
        for &v in t {
            start[v as usize + 1] += 1;
        }
    }
    for v in 0..nv {
        start[v + 1] += start[v];
    }
    let mut around = vec![0u32; start[nv] as usize];
    let mut fill = start.clone();
    for (f, t) in mesh.triangles.iter().enumerate() {
        for &v in t {
            around[fill[v as usize] as usize] = f as u32;
            fill[v as usize] += 1;
        }
    }
    let mut copies = 0;
    let mut parent: Vec<usize> = Vec::new();
    for v in 0..nv {
        let faces = &around[start[v] as usize..start[v + 1] as usize];
        if faces.len() < 2 {
            continue;
        }
        parent.clear();
        parent.extend(0..faces.len());
        fn find(p: &mut [usize], mut x: usize) -> usize {
            while p[x] != x {
                p[x] = p[p[x]];
                x = p[x];
            }
            x
        }
        for (i, &f) in faces.iter().enumerate() {
            let t = mesh.triangles[f as usize];
            let at = (0..3)
                .find(|&k| t[k] == v as u32)
                .expect("the face has the vertex");
            // The two edges through v: e = at (v → next) and e = at − 1 (prev → v).
            for e in [at, (at + 2) % 3] {
                let g = neighbour[3 * f as usize + e];
                if g == u32::MAX {
                    continue;
                }
                if let Some(j) = faces.iter().position(|&x| x == g) {
                    let (a, b) = (find(&mut parent, i), find(&mut parent, j));
                    parent[a.max(b)] = a.min(b);
                }
            }
        }
        // The fan of the first face keeps v; every other fan gets a copy.
        let mut copy_of_root: Vec<(usize, u32)> = Vec::new();
        let root0 = find(&mut parent, 0);
        for i in 0..faces.len() {
            let r = find(&mut parent, i);
            if r == root0 {
                continue;
            }
            let new = match copy_of_root.iter().find(|x| x.0 == r) {
                Some(&(_, n)) => n,
                None => {
                    let n = mesh.positions.len() as u32;
                    mesh.positions.push(mesh.positions[v]);
                    copy_of_root.push((r, n));
                    copies += 1;
                    n
                }
            };
            let f = faces[i] as usize;
            for k in 0..3 {
                if mesh.triangles[f][k] == v as u32 {
                    mesh.triangles[f][k] = new;
                }
            }
        }
    }
    (nonmanifold, copies)
}

/// Repairs a cleaned mesh (`clean`'s output): welds near vertices, then splits non-manifold edges and pinch
/// vertices. The result may have more components than the input (a pinch that joined two parts now separates them).
pub fn repair(mesh: &Mesh) -> (Mesh, RepairReport) {
    let mut report = RepairReport::default();
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in &mesh.positions {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    let diag = (0..3).map(|a| (hi[a] - lo[a]).powi(2)).sum::<f64>().sqrt();
    let mut snapped = mesh.clone();
    report.welded_close = snap_close(&mut snapped.positions, WELD_TOLERANCE * diag);
    let (mut out, cleaning) = if report.welded_close > 0 {
        clean(&snapped)
    } else {
        (snapped, CleanReport::default())
    };
    report.cleaning = cleaning;
    (report.nonmanifold_edges, report.split_vertices) = split_fans(&mut out);
    (out, report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::{tetrahedron, validate};

    /// Two tetrahedra touching at one vertex: a pinch.
    fn bowtie() -> Mesh {
        let mut m = tetrahedron();
        // The point reflection of the tetrahedron through vertex 0, winding reversed to stay outward.
        for k in 1..4 {
            let p = m.positions[k];
            m.positions.push(p.map(|c| -c));
        }
        m.triangles
            .extend([[0, 4, 5], [0, 6, 4], [0, 5, 6], [4, 6, 5]]);
        m
    }

    #[test]
    fn a_pinch_vertex_is_split_into_one_copy_per_fan() {
        let m = bowtie();
        assert!(validate(&m, false).is_err());
        let (r, report) = repair(&m);
        assert_eq!(report.split_vertices, 1);
        assert_eq!(report.nonmanifold_edges, 0);
        assert_eq!(r.positions.len(), 8);
        // Two closed tetrahedra now, each valid alone.
        let v = validate(&r, true).unwrap();
        assert_eq!((v.genus, v.boundary_loops, v.faces), (0, 0, 4));
        assert!(report.summary().contains("pinch"));
    }

    #[test]
    fn a_fin_on_an_edge_gets_its_own_edge_copy() {
        // A closed tetrahedron with a third triangle hanging on edge 0–1.
        let mut m = tetrahedron();
        m.positions.push([0.5, -1.0, 0.5]);
        m.triangles.push([1, 0, 4]);
        let (r, report) = repair(&m);
        assert_eq!(report.nonmanifold_edges, 1);
        assert_eq!(report.split_vertices, 2, "both ends of the edge");
        let v = validate(&r, true).unwrap();
        assert_eq!(
            (v.faces, v.genus),
            (4, 0),
            "the tetrahedron is the largest part"
        );
        assert_eq!(v.dropped_faces, 1, "the fin is a part of its own");
    }

    #[test]
    fn near_vertices_weld_and_a_clean_mesh_is_left_alone() {
        let tetra = tetrahedron();
        let (same, report) = repair(&tetra);
        assert!(!report.changed() && same == tetra, "{}", report.summary());
        // Vertex 3 written twice, 1e-9 apart (under 1e-6 of the diagonal): one face uses the copy.
        let mut m = tetra.clone();
        m.positions.push([1e-9, 0.0, 1.0]);
        m.triangles[3] = [1, 2, 4];
        assert_eq!(validate(&m, false).unwrap().boundary_loops, 1, "a crack");
        let (r, report) = repair(&m);
        assert_eq!(report.welded_close, 1);
        let v = validate(&r, false).unwrap();
        assert_eq!((v.boundary_loops, v.vertices), (0, 4), "closed again");
    }
}
