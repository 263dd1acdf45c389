//! What a geometry image becomes for a renderer (paper §4, `spec/gim.md` §9): the cut fused, the grid remeshed
//! crack-free, mip levels ((2^j+1)² images minified by subsampling, crack-free because cut-nodes sit on the coarse
//! grid) and engine-ready vertex and index buffers.

mod fuse;
mod grid;
mod shading;

pub use fuse::fuse;
pub use grid::remesh;
pub use shading::RenderBuffers;

use fuse::average_mates;
use grid::{grid_triangles, weld, weld_owned};

use crate::error::{param, Result};
use crate::image::{GeometryImage, SampleGrid};
use crate::mesh::Mesh;
use crate::sideband::{CutPath, Sideband};

/// A decoded surface: the samples as decoded, their fused world positions, the sideband and the normal map.
#[derive(Debug, Clone)]
pub struct Surface {
    image: GeometryImage,
    positions: Vec<[f64; 3]>,
    sideband: Option<Sideband>,
    normal_map: Option<SampleGrid>,
    fused: bool,
}

impl Surface {
    /// The reference reconstruction of `spec/gim.md` §9: the cut fused (each class of border samples set to its
    /// average) when there is a sideband, the samples as they are otherwise.
    pub fn new(
        image: GeometryImage,
        sideband: Option<Sideband>,
        normal_map: Option<SampleGrid>,
    ) -> Surface {
        Surface::build(image, sideband, normal_map, true)
    }

    /// The border samples as they are (the mesh then has cracks along the cut); the sideband still gives the mip
    /// levels.
    pub fn unfused(
        image: GeometryImage,
        sideband: Option<Sideband>,
        normal_map: Option<SampleGrid>,
    ) -> Surface {
        Surface::build(image, sideband, normal_map, false)
    }

    fn build(
        image: GeometryImage,
        sideband: Option<Sideband>,
        normal_map: Option<SampleGrid>,
        fuse_cut: bool,
    ) -> Surface {
        let n = image.n();
        let mut positions = image.positions();
        // Averaging alone: diffusing the border corrections inward moves interior samples whose own errors are
        // independent of the border's, and costs 0.3–0.6 dB of mesh PSNR (measured on the corpus).
        let fused = match (&sideband, fuse_cut) {
            (Some(sb), true) => {
                average_mates(n, &mut positions, sb);
                true
            }
            _ => false,
        };
        Surface {
            image,
            positions,
            sideband,
            normal_map,
            fused,
        }
    }

    pub fn n(&self) -> usize {
        self.image.n()
    }

    /// The decoded samples (before fusing).
    pub fn image(&self) -> &GeometryImage {
        &self.image
    }

    /// World positions, raster order, n·n of them; mates are bit-identical when the cut was fused.
    pub fn positions(&self) -> &[[f64; 3]] {
        &self.positions
    }

    pub fn sideband(&self) -> Option<&Sideband> {
        self.sideband.as_ref()
    }

    pub fn normal_map(&self) -> Option<&SampleGrid> {
        self.normal_map.as_ref()
    }

    /// How many mip levels there are: level k is the ((n−1)/2^k + 1)² subsampled grid, and exists while that grid
    /// has at least 5 samples a side (on a 3×3 grid a torus collapses to 4 triangles) and every cut-node (every path end) lies on it — on coarser grids mates would
    /// no longer meet sample to sample.
    pub fn level_count(&self) -> usize {
        level_count(self.n(), self.sideband.as_ref())
    }

    /// Mip level k (0 is the full grid).
    pub fn level(&self, k: usize) -> Result<Level> {
        let count = self.level_count();
        if k >= count {
            return param(format!(
                "level {k} does not exist: this {0}×{0} image has {count} levels (0 to {1})",
                self.n(),
                count - 1
            ));
        }
        let n = self.n();
        let step = 1usize << k;
        let nk = (n - 1) / step + 1;
        let mut positions = Vec::with_capacity(nk * nk);
        let mut samples = Vec::with_capacity(nk * nk);
        for j in 0..nk {
            for i in 0..nk {
                let at = j * step * n + i * step;
                positions.push(self.positions[at]);
                samples.push(self.image.grid.samples()[at]);
            }
        }
        let grid = SampleGrid::new(nk, self.image.grid.bit_depth(), samples)?;
        self.finish_level(k, grid, positions)
    }

    /// Mip level k, giving the surface's own buffers to level 0 instead of copying them.
    pub fn into_level(mut self, k: usize) -> Result<Level> {
        if k != 0 {
            return self.level(k);
        }
        let grid = self.image.grid.take();
        let positions = std::mem::take(&mut self.positions);
        self.finish_level(0, grid, positions)
    }

    fn finish_level(&self, k: usize, grid: SampleGrid, positions: Vec<[f64; 3]>) -> Result<Level> {
        let nk = grid.n();
        let sideband = self
            .sideband
            .as_ref()
            .map(|sb| coarser_sideband(sb, k).expect("level_count checked divisibility"));
        let fuse_map = sideband
            .as_ref()
            .filter(|_| self.fused)
            .map(|s| s.fuse_map());
        let triangles = grid_triangles(nk, &positions, fuse_map.as_deref());
        Ok(Level {
            k,
            image: GeometryImage {
                grid,
                frame: self.image.frame,
                fine: None,
            },
            positions,
            sideband,
            fuse_map,
            triangles,
            texture: self.normal_map.as_ref().map(|m| m.n()),
        })
    }
}

/// The number of mip levels of an n×n image with this sideband (see [`Surface::level_count`]).
pub fn level_count(n: usize, sideband: Option<&Sideband>) -> usize {
    let mut count = 1;
    while (n - 1).is_multiple_of(1 << count)
        && (n - 1) >> count >= 4
        && sideband.is_none_or(|sb| coarser_sideband(sb, count).is_some())
    {
        count += 1;
    }
    count
}

/// The sideband of the grid subsampled by 2^k, if every path starts and ends on it.
fn coarser_sideband(sb: &Sideband, k: usize) -> Option<Sideband> {
    let step = 1u32 << k;
    if !sb.start().is_multiple_of(step) || sb.paths().iter().any(|p| !p.len.is_multiple_of(step)) {
        return None;
    }
    let paths = sb
        .paths()
        .iter()
        .map(|p| CutPath {
            kind: p.kind,
            len: p.len / step,
        })
        .collect();
    Sideband::new((sb.n() - 1) / step as usize + 1, sb.start() / step, paths).ok()
}

/// One mip level: a (2^j+1)² grid, its triangles and what a renderer needs from it.
///
/// Vertex buffers hold one vertex per grid sample (so each can carry its own normal-map texture coordinates);
/// mates along the cut have bit-identical positions, so the rendered surface has no cracks. [`Level::mesh`] gives
/// the welded mesh instead, one vertex per surface point, which is watertight for a closed input.
#[derive(Debug, Clone)]
pub struct Level {
    k: usize,
    image: GeometryImage,
    positions: Vec<[f64; 3]>,
    sideband: Option<Sideband>,
    fuse_map: Option<Vec<usize>>,
    triangles: Vec<[u32; 3]>,
    texture: Option<usize>,
}

/// Interleaved buffers for a GPU: positions (x, y, z), normal-map texture coordinates (u, v) and triangle indices.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MeshBuffers {
    pub positions: Vec<f32>,
    pub texcoords: Vec<f32>,
    pub indices: Vec<u32>,
}

fn check_len(what: &str, got: usize, want: usize) -> Result<()> {
    if got != want {
        return param(format!(
            "the {what} buffer holds {got} values; this level needs {want}"
        ));
    }
    Ok(())
}

/// The texture coordinate of grid index i of an n-sample side for an m-texel texture.
fn texcoord(n: usize, m: usize) -> Result<impl Fn(usize) -> f32> {
    if m < 2 {
        return param(format!(
            "a {m}×{m} texture is too small for texture coordinates"
        ));
    }
    let scale = (m - 1) as f64 / (n - 1) as f64;
    Ok(move |i: usize| ((0.5 + i as f64 * scale) / m as f64) as f32)
}

impl Level {
    /// Which level this is (0: full resolution).
    pub fn index(&self) -> usize {
        self.k
    }

    /// Samples per side: (n − 1)/2^k + 1.
    pub fn n(&self) -> usize {
        self.image.n()
    }

    /// The subsampled decoded samples (before fusing).
    pub fn image(&self) -> &GeometryImage {
        &self.image
    }

    /// Fused world positions, raster order.
    pub fn positions(&self) -> &[[f64; 3]] {
        &self.positions
    }

    /// The sideband of this grid (path lengths and start divided by 2^k).
    pub fn sideband(&self) -> Option<&Sideband> {
        self.sideband.as_ref()
    }

    /// `mesh` without copying: the level's position and triangle buffers become the mesh's.
    pub fn into_mesh(self) -> Mesh {
        weld_owned(
            self.n(),
            self.positions,
            self.fuse_map.as_deref(),
            self.triangles,
        )
    }

    /// The welded mesh: mates are one vertex, so a closed input gives a watertight mesh.
    pub fn mesh(&self) -> Mesh {
        weld(
            self.n(),
            &self.positions,
            self.fuse_map.as_deref(),
            &self.triangles,
        )
    }

    /// The grid sample that sample k is fused into (k itself off the cut, or when the cut was not fused).
    pub fn fused_vertex(&self, k: usize) -> usize {
        self.fuse_map.as_ref().map_or(k, |m| m[k])
    }

    /// Triangles as indices of grid samples (j·n + i), split along the shorter diagonal, all wound the same way.
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    pub fn index_count(&self) -> usize {
        3 * self.triangles.len()
    }

    /// Writes x, y, z of every grid sample as f32 into `out` (3 · `vertex_count()` values). Allocates nothing.
    pub fn write_positions(&self, out: &mut [f32]) -> Result<()> {
        check_len("position", out.len(), 3 * self.vertex_count())?;
        self.put_positions(out);
        Ok(())
    }

    /// Writes the texture coordinates (u, v) of every grid sample for an m×m normal map into `out`
    /// (2 · `vertex_count()` values): sample (i, j) gets ((0.5 + i·(m−1)/(n−1))/m, (0.5 + j·(m−1)/(n−1))/m), the
    /// centre of the texel at the same parameter (paper §4; `spec/gim.md` §8). v grows with j, i.e. downwards in
    /// the image, as glTF and Vulkan expect. Allocates nothing.
    pub fn write_texcoords(&self, m: usize, out: &mut [f32]) -> Result<()> {
        check_len("texture-coordinate", out.len(), 2 * self.vertex_count())?;
        self.put_texcoords(texcoord(self.n(), m)?, out);
        Ok(())
    }

    /// Writes the triangle indices into `out` (`index_count()` values). Allocates nothing.
    pub fn write_indices(&self, out: &mut [u32]) -> Result<()> {
        check_len("index", out.len(), self.index_count())?;
        self.put_indices(out);
        Ok(())
    }

    // The writers without their length checks, for `fill`, which sizes the buffers itself (no error to unwrap).
    fn put_positions(&self, out: &mut [f32]) {
        for (o, p) in out.chunks_exact_mut(3).zip(&self.positions) {
            o[0] = p[0] as f32;
            o[1] = p[1] as f32;
            o[2] = p[2] as f32;
        }
    }

    fn put_texcoords(&self, coord: impl Fn(usize) -> f32, out: &mut [f32]) {
        let n = self.n();
        // u depends on i only and v on j only: the first row's u values are computed, later rows copy them.
        let (first, rest) = out.split_at_mut((2 * n).min(out.len()));
        for (i, o) in first.chunks_exact_mut(2).enumerate() {
            o[0] = coord(i);
            o[1] = coord(0);
        }
        for (j, row) in rest.chunks_mut(2 * n).enumerate() {
            let v = coord(j + 1);
            for (o, f) in row.chunks_exact_mut(2).zip(first.chunks_exact(2)) {
                o[0] = f[0];
                o[1] = v;
            }
        }
    }

    fn put_indices(&self, out: &mut [u32]) {
        out.copy_from_slice(self.triangles.as_flattened());
    }

    /// Fills `buffers`, reusing their capacity: once they have held a level this large, no allocation happens.
    /// Texture coordinates are for the file's normal map, or for an n×n texture when it has none.
    pub fn fill(&self, buffers: &mut MeshBuffers) {
        buffers.positions.resize(3 * self.vertex_count(), 0.0);
        buffers.texcoords.resize(2 * self.vertex_count(), 0.0);
        buffers.indices.resize(self.index_count(), 0);
        self.put_positions(&mut buffers.positions);
        // Both sizes are at least 2 (a normal map's and a level's), so texcoord cannot refuse them.
        if let Ok(coord) = texcoord(self.n(), self.texture.unwrap_or(self.n())) {
            self.put_texcoords(coord, &mut buffers.texcoords);
        }
        self.put_indices(&mut buffers.indices);
    }

    /// New buffers (see [`Level::fill`]).
    pub fn buffers(&self) -> MeshBuffers {
        let mut b = MeshBuffers::default();
        self.fill(&mut b);
        b
    }

    /// Positions as glam vectors (one per grid sample) into `out`. Allocates nothing.
    #[cfg(feature = "glam")]
    pub fn write_positions_vec3(&self, out: &mut [glam::Vec3]) -> Result<()> {
        check_len("position", out.len(), self.vertex_count())?;
        for (o, p) in out.iter_mut().zip(&self.positions) {
            *o = glam::DVec3::from_array(*p).as_vec3();
        }
        Ok(())
    }

    /// Texture coordinates as glam vectors into `out` (see [`Level::write_texcoords`]). Allocates nothing.
    #[cfg(feature = "glam")]
    pub fn write_texcoords_vec2(&self, m: usize, out: &mut [glam::Vec2]) -> Result<()> {
        check_len("texture-coordinate", out.len(), self.vertex_count())?;
        let coord = texcoord(self.n(), m)?;
        let n = self.n();
        for (k, o) in out.iter_mut().enumerate() {
            *o = glam::Vec2::new(coord(k % n), coord(k / n));
        }
        Ok(())
    }
}
