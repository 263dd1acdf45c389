//! Cleaning: weld vertices with identical positions, drop faces that repeat a vertex or repeat another face, drop
//! vertices no face uses. What was done is counted for the user's summary.

use super::Mesh;
use std::collections::{HashMap, HashSet};

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CleanReport {
    pub input_vertices: usize,
    pub input_faces: usize,
    /// Vertices merged into an earlier vertex with the same position.
    pub welded: usize,
    /// Vertices no face referenced.
    pub unreferenced: usize,
    /// Faces with a repeated vertex (after welding).
    pub degenerate: usize,
    /// Faces with the same three vertices as an earlier face.
    pub duplicate: usize,
    /// Faces kept whose three distinct vertices are collinear (zero area).
    pub zero_area: usize,
}

fn key(p: [f64; 3]) -> [u64; 3] {
    // +0.0 and −0.0 are the same point.
    p.map(|c| if c == 0.0 { 0 } else { c.to_bits() })
}

pub fn clean(mesh: &Mesh) -> (Mesh, CleanReport) {
    let mut report = CleanReport {
        input_vertices: mesh.positions.len(),
        input_faces: mesh.triangles.len(),
        ..Default::default()
    };
    let mut first: HashMap<[u64; 3], u32> = HashMap::with_capacity(mesh.positions.len());
    let mut weld = Vec::with_capacity(mesh.positions.len());
    for (i, &p) in mesh.positions.iter().enumerate() {
        let e = *first.entry(key(p)).or_insert(i as u32);
        if e != i as u32 {
            report.welded += 1;
        }
        weld.push(e);
    }
    let mut seen = HashSet::with_capacity(mesh.triangles.len());
    let mut faces = Vec::with_capacity(mesh.triangles.len());
    for t in &mesh.triangles {
        let t = t.map(|v| weld[v as usize]);
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
            report.degenerate += 1;
            continue;
        }
        let mut k = t;
        k.sort_unstable();
        if !seen.insert(k) {
            report.duplicate += 1;
            continue;
        }
        faces.push(t);
    }
    // Renumber the vertices that faces use, in order of first use... by original index, to stay predictable.
    let mut used = vec![false; mesh.positions.len()];
    for t in &faces {
        for &v in t {
            used[v as usize] = true;
        }
    }
    let mut new_index = vec![u32::MAX; mesh.positions.len()];
    let mut out = Mesh::default();
    for (i, &u) in used.iter().enumerate() {
        if u {
            new_index[i] = out.positions.len() as u32;
            out.positions.push(mesh.positions[i]);
        }
    }
    report.unreferenced = mesh.positions.len() - report.welded - out.positions.len();
    out.triangles = faces
        .iter()
        .map(|t| t.map(|v| new_index[v as usize]))
        .collect();
    report.zero_area = out
        .triangles
        .iter()
        .filter(|t| {
            let [a, b, c] = t.map(|v| out.positions[v as usize]);
            let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let w = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
            let n = [
                u[1] * w[2] - u[2] * w[1],
                u[2] * w[0] - u[0] * w[2],
                u[0] * w[1] - u[1] * w[0],
            ];
            n == [0.0; 3]
        })
        .count();
    (out, report)
}
