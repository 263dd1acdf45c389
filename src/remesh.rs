//! Geometry image → triangle mesh (paper §4; `spec/gim.md` §9): each 2×2 quad becomes two triangles split along
//! its shorter diagonal, and fused border samples become one vertex, so a closed surface comes out watertight.

use std::collections::{HashMap, HashSet};

/// An indexed triangle mesh.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    pub positions: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
}

fn dist2(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|k| (a[k] - b[k]) * (a[k] - b[k])).sum()
}

/// Triangulates an n×n grid of positions. `fuse_map[k]` is the grid index that sample k becomes (see
/// `Sideband::fuse_map`); without it every sample is its own vertex.
pub fn remesh(n: usize, positions: &[[f64; 3]], fuse_map: Option<&[usize]>) -> Mesh {
    let triangles = grid_triangles(n, positions, fuse_map);
    weld(n, positions, fuse_map, &triangles)
}

/// The mesh of `grid_triangles`' triangles (grid-sample indices) with fused samples welded into one vertex.
pub fn weld(
    n: usize,
    positions: &[[f64; 3]],
    fuse_map: Option<&[usize]>,
    triangles: &[[u32; 3]],
) -> Mesh {
    weld_owned(n, positions.to_vec(), fuse_map, triangles.to_vec())
}

/// `weld` reusing the caller's buffers: the kept positions are compacted and the triangles renumbered in place.
pub fn weld_owned(
    n: usize,
    mut positions: Vec<[f64; 3]>,
    fuse_map: Option<&[usize]>,
    mut triangles: Vec<[u32; 3]>,
) -> Mesh {
    assert_eq!(positions.len(), n * n, "remesh needs n×n positions");
    let target = |k: usize| fuse_map.map_or(k, |m| m[k]);
    let mut vertex_of = vec![u32::MAX; n * n];
    let mut kept = 0;
    for k in 0..n * n {
        if target(k) == k {
            vertex_of[k] = kept as u32;
            // kept ≤ k: the compaction never overwrites a position still to be read.
            positions[kept] = positions[k];
            kept += 1;
        }
    }
    positions.truncate(kept);
    for k in 0..n * n {
        vertex_of[k] = vertex_of[target(k)];
    }
    for t in &mut triangles {
        *t = t.map(|k| vertex_of[k as usize]);
    }
    Mesh {
        positions,
        triangles,
    }
}

/// The triangles of `remesh`, as indices of grid samples (j·n + i) rather than of fused vertices: what a renderer
/// that keeps one vertex per sample (for per-sample texture coordinates) draws. Winding is the same for every
/// triangle: counter-clockwise in the (i, j) plane.
pub fn grid_triangles(
    n: usize,
    positions: &[[f64; 3]],
    fuse_map: Option<&[usize]>,
) -> Vec<[u32; 3]> {
    assert_eq!(positions.len(), n * n, "remesh needs n×n positions");
    let target = |k: usize| fuse_map.map_or(k, |m| m[k]);
    // Fold points: border samples whose two border neighbours fuse into one vertex (valence-1 cut-nodes). The quads
    // beside a fold are split along the diagonal through it, or their two triangles at the fold coincide.
    let mut fold = vec![false; n * n];
    // The square's corners too: two corners glued together (a corner inside a cut-path, its mate another corner)
    // would otherwise give two copies of the triangle that cuts the corner off.
    for k in [0, n - 1, (n - 1) * n, n * n - 1] {
        fold[k] = true;
    }
    if let Some(m) = fuse_map {
        let per = 4 * (n as u64 - 1);
        let at = |t: u64| {
            let (i, j) = crate::sideband::border_point(n, t);
            j * n + i
        };
        for t in 0..per {
            let (prev, here, next) = (at((t + per - 1) % per), at(t), at((t + 1) % per));
            if m[prev] == m[next] && m[here] != m[prev] {
                fold[here] = true;
            }
        }
    }
    let mut seen = HashSet::new();
    let mut out = Vec::with_capacity(2 * (n - 1) * (n - 1));
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let (k00, k10, k01, k11) = (
                j * n + i,
                j * n + i + 1,
                (j + 1) * n + i,
                (j + 1) * n + i + 1,
            );
            let shorter_main = |p: &[[f64; 3]]| dist2(p[k00], p[k11]) <= dist2(p[k10], p[k01]);
            // Fusing and folds touch border samples only: a quad off the border needs neither check.
            if i > 0 && j > 0 && i + 2 < n && j + 2 < n {
                let tris = if shorter_main(positions) {
                    [[k00, k10, k11], [k00, k11, k01]]
                } else {
                    [[k00, k10, k01], [k10, k11, k01]]
                };
                out.extend(tris.map(|t| t.map(|k| k as u32)));
                continue;
            }
            let main_diagonal = if fold[k00] || fold[k11] {
                true
            } else if fold[k10] || fold[k01] {
                false
            } else {
                shorter_main(positions)
            };
            let tris = if main_diagonal {
                [[k00, k10, k11], [k00, k11, k01]]
            } else {
                [[k00, k10, k01], [k10, k11, k01]]
            };
            for t in tris {
                let v = t.map(target);
                if v[0] == v[1] || v[1] == v[2] || v[0] == v[2] {
                    continue;
                }
                // Only triangles with a fused corner can repeat one already made.
                if fuse_map.is_some() && t.iter().any(|&k| target(k) != k || is_border(n, k)) {
                    let mut key = v;
                    key.sort_unstable();
                    if !seen.insert(key) {
                        continue;
                    }
                }
                out.push(t.map(|k| k as u32));
            }
        }
    }
    out
}

fn is_border(n: usize, k: usize) -> bool {
    let (i, j) = (k % n, k / n);
    i == 0 || j == 0 || i == n - 1 || j == n - 1
}

/// Counts that tell whether a mesh is a closed or bounded 2-manifold of the expected genus.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Topology {
    pub vertices: usize,
    pub edges: usize,
    pub faces: usize,
    /// Edges with one incident triangle.
    pub boundary_edges: usize,
    /// Edges with more than two incident triangles, or two with the same direction (inconsistent orientation).
    pub bad_edges: usize,
    pub boundary_loops: usize,
    pub euler: i64,
}

impl Topology {
    /// Genus from χ = 2 − 2g − b, if consistent.
    pub fn genus(&self) -> Option<i64> {
        let g2 = 2 - self.euler - self.boundary_loops as i64;
        (g2 >= 0 && g2 % 2 == 0).then_some(g2 / 2)
    }

    pub fn is_watertight(&self) -> bool {
        self.boundary_edges == 0 && self.bad_edges == 0
    }
}

impl Mesh {
    pub fn topology(&self) -> Topology {
        let mut directed: HashMap<(u32, u32), u32> = HashMap::new();
        for t in &self.triangles {
            for e in 0..3 {
                *directed.entry((t[e], t[(e + 1) % 3])).or_default() += 1;
            }
        }
        let mut undirected: HashMap<(u32, u32), (u32, u32)> = HashMap::new();
        for (&(a, b), &c) in &directed {
            let key = (a.min(b), a.max(b));
            let entry = undirected.entry(key).or_default();
            if a < b {
                entry.0 += c;
            } else {
                entry.1 += c;
            }
        }
        let mut boundary_edges = 0;
        let mut bad_edges = 0;
        let mut next: HashMap<u32, Vec<u32>> = HashMap::new();
        for (&(a, b), &(fwd, bwd)) in &undirected {
            match (fwd, bwd) {
                (1, 0) => {
                    boundary_edges += 1;
                    next.entry(a).or_default().push(b);
                }
                (0, 1) => {
                    boundary_edges += 1;
                    next.entry(b).or_default().push(a);
                }
                (1, 1) => {}
                _ => bad_edges += 1,
            }
        }
        // Boundary loops: follow boundary edges; each directed boundary edge is used once.
        let mut loops = 0;
        let mut used: HashSet<(u32, u32)> = HashSet::new();
        let mut starts: Vec<(u32, u32)> = next
            .iter()
            .flat_map(|(&a, bs)| bs.iter().map(move |&b| (a, b)))
            .collect();
        starts.sort_unstable();
        for (a, b) in starts {
            if used.contains(&(a, b)) {
                continue;
            }
            loops += 1;
            let (mut u, mut v) = (a, b);
            while used.insert((u, v)) {
                let Some(cands) = next.get(&v) else { break };
                let Some(&w) = cands.iter().find(|&&w| !used.contains(&(v, w))) else {
                    break;
                };
                u = v;
                v = w;
            }
            let _ = u;
        }
        let used_vertices: HashSet<u32> = self.triangles.iter().flatten().copied().collect();
        let vertices = used_vertices.len();
        let edges = undirected.len();
        let faces = self.triangles.len();
        Topology {
            vertices,
            edges,
            faces,
            boundary_edges,
            bad_edges,
            boundary_loops: loops,
            euler: vertices as i64 - edges as i64 + faces as i64,
        }
    }

    /// Signed volume (positive for a closed mesh whose triangles wind counter-clockwise seen from outside).
    pub fn signed_volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| self.positions[v as usize]);
                (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                    + a[2] * (b[0] * c[1] - b[1] * c[0]))
                    / 6.0
            })
            .sum()
    }
}
