//! Triangle meshes: the [`Mesh`] type both ends of the pipeline share and its [`Topology`] counts; with feature
//! `convert`, the converter's front end: reading meshes from strangers (OBJ, PLY, OFF, STL, glTF/GLB), cleaning them
//! (welding, dropping what is degenerate) and checking, before any work, that they are what a geometry image can
//! represent: one connected, orientable 2-manifold with finite coordinates.

#[cfg(feature = "convert")]
mod clean;
#[cfg(feature = "convert")]
mod gltf;
#[cfg(feature = "convert")]
mod import;
#[cfg(feature = "convert")]
mod repair;
#[cfg(feature = "convert")]
mod validate;

#[cfg(feature = "convert")]
pub use clean::{clean, CleanReport};
#[cfg(feature = "convert")]
pub use gltf::GltfColour;
#[cfg(feature = "convert")]
pub use import::{
    gltf_colour, gltf_vertex_colours, load, obj_texcoords, read_mesh, read_obj_colours,
    read_obj_texcoords, read_off_colours, read_ply_colours, MeshFormat, ObjTexcoords,
};
#[cfg(feature = "convert")]
pub use repair::{repair, RepairReport, WELD_TOLERANCE};
#[cfg(feature = "convert")]
pub use validate::{validate, validate_parts, Validated};

pub use crate::error::MeshError;
use std::collections::{HashMap, HashSet};

/// An indexed triangle mesh in f64: what the converter reads and what the decoder gives back.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    pub positions: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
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
    /// The mesh after one midpoint subdivision (the same surface, four times the faces): every edge gets a vertex at
    /// its midpoint (one per edge, shared by both its faces, so a manifold stays manifold and keeps its boundary
    /// loops), every triangle becomes its three corners and the middle, orientation kept.
    pub fn subdivided(&self) -> Mesh {
        let mut positions = self.positions.clone();
        let mut midpoint: std::collections::HashMap<(u32, u32), u32> =
            std::collections::HashMap::with_capacity(3 * self.triangles.len());
        let mut mid = |a: u32, b: u32| -> u32 {
            *midpoint.entry((a.min(b), a.max(b))).or_insert_with(|| {
                let (p, q) = (positions[a as usize], positions[b as usize]);
                positions.push([0, 1, 2].map(|k| 0.5 * (p[k] + q[k])));
                (positions.len() - 1) as u32
            })
        };
        let mut triangles = Vec::with_capacity(4 * self.triangles.len());
        for &[a, b, c] in &self.triangles {
            let (ab, bc, ca) = (mid(a, b), mid(b, c), mid(c, a));
            triangles.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
        }
        Mesh {
            positions,
            triangles,
        }
    }

    /// The meshes one after another: vertices and triangles in order, each part's indices offset past the parts
    /// before it (the parts share no vertex).
    pub fn concat(parts: &[Mesh]) -> Mesh {
        let mut m = Mesh {
            positions: Vec::with_capacity(parts.iter().map(|p| p.positions.len()).sum()),
            triangles: Vec::with_capacity(parts.iter().map(|p| p.triangles.len()).sum()),
        };
        for p in parts {
            let base = m.positions.len() as u32;
            m.positions.extend_from_slice(&p.positions);
            m.triangles
                .extend(p.triangles.iter().map(|t| t.map(|v| v + base)));
        }
        m
    }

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

/// The unit tetrahedron, outward: the smallest closed mesh, for the unit tests of this module's parts.
#[cfg(all(test, feature = "convert"))]
pub(crate) fn tetrahedron() -> Mesh {
    Mesh {
        positions: vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ],
        triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
    }
}
