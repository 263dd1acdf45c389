//! The converter's front end: reading triangle meshes from strangers (OBJ, PLY, OFF, STL), cleaning them (welding,
//! dropping what is degenerate) and checking, before any work, that they are what a geometry image can represent:
//! one connected, orientable 2-manifold with finite coordinates.

mod clean;
mod import;
mod topology;

pub use clean::{clean, CleanReport};
pub use import::{load, read_mesh, MeshFormat};
pub use topology::{validate, Validated};

use std::fmt;

/// An indexed triangle mesh in f64 (the same type the remesher produces).
pub use crate::remesh::Mesh as TriMesh;

/// What is wrong with an input mesh. Each variant names the problem, how many elements have it and the first one,
/// so the user can find it in a mesh editor.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum MeshError {
    /// The file cannot be parsed; `at` says where (line or byte offset).
    Parse {
        format: &'static str,
        at: String,
        msg: String,
    },
    /// The file is larger than the limits allow (counts in a header, or the data itself).
    TooLarge(String),
    /// No triangles are left after cleaning.
    Empty,
    /// A vertex has a NaN or infinite coordinate.
    NonFinite { count: usize, first_vertex: usize },
    /// Edges shared by more than two triangles.
    NonManifoldEdge {
        count: usize,
        first_edge: (u32, u32),
    },
    /// Vertices whose triangles form more than one fan (a pinch, like two cones touching at their tips).
    NonManifoldVertex { count: usize, first_vertex: u32 },
    /// No consistent orientation exists (a Möbius strip or Klein bottle).
    NonOrientable { first_face: usize },
    /// More than one connected component (use `largest_component` to keep the largest).
    Components { count: usize, sizes: Vec<usize> },
}

impl fmt::Display for MeshError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MeshError::Parse { format, at, msg } => write!(f, "cannot parse {format} at {at}: {msg}"),
            MeshError::TooLarge(s) => write!(f, "mesh too large: {s}"),
            MeshError::Empty => write!(f, "the mesh has no triangles left after dropping degenerate faces"),
            MeshError::NonFinite { count, first_vertex } => {
                write!(f, "{count} vertices have NaN or infinite coordinates (first: vertex {first_vertex})")
            }
            MeshError::NonManifoldEdge { count, first_edge } => write!(
                f,
                "not edge-manifold: {count} edges are shared by more than two triangles (first: edge {}–{})",
                first_edge.0, first_edge.1
            ),
            MeshError::NonManifoldVertex { count, first_vertex } => write!(
                f,
                "not vertex-manifold: {count} {} where separate fans of triangles meet (first: vertex {first_vertex})",
                if *count == 1 { "vertex is a pinch point" } else { "vertices are pinch points" }
            ),
            MeshError::NonOrientable { first_face } => {
                write!(f, "not orientable: no consistent winding exists (the conflict shows at triangle {first_face})")
            }
            MeshError::Components { count, sizes } => write!(
                f,
                "{count} connected components (triangles: {}); a geometry image holds one: pass --largest-component to keep the largest",
                sizes.iter().take(8).map(|s| s.to_string()).collect::<Vec<_>>().join(", ")
            ),
        }
    }
}

impl std::error::Error for MeshError {}

impl From<MeshError> for crate::Error {
    fn from(e: MeshError) -> Self {
        crate::Error::Mesh(e)
    }
}
