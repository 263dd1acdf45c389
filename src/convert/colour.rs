//! The source's colour on the square (`spec/gim.md` §8, base colour): each texel of an m×m image gets the colour of
//! the surface point the parametrization puts at its parameter, looked up on the source mesh itself — the nearest
//! point of the source's triangles (the texel's point lies on the surface, so this is the same triangle up to
//! round-off), then that triangle's texture coordinates into its texture, or its vertex colours. Working from the
//! point rather than through face indices keeps the lookup independent of cleaning, repair and subdivision.

use crate::image::SampleGrid;
use crate::mesh::Mesh;
use crate::metric::Bvh;

/// An RGB8 texture, row 0 at the top (as image files store it).
#[derive(Debug, Clone, PartialEq)]
pub struct Texture {
    pub width: usize,
    pub height: usize,
    /// `width·height` texels, row by row.
    pub texels: Vec<[u8; 3]>,
}

impl Texture {
    /// Bilinear lookup at texture coordinates (u, v) with v = 0 at the bottom (OBJ's convention), repeating outside
    /// [0, 1] (what OBJ and glTF assets expect by default).
    pub fn sample(&self, u: f64, v: f64) -> [f64; 3] {
        let (w, h) = (self.width, self.height);
        let x = u.rem_euclid(1.0) * w as f64 - 0.5;
        let y = (1.0 - v.rem_euclid(1.0)) * h as f64 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let wrap = |k: f64, n: usize| (k as i64).rem_euclid(n as i64) as usize;
        let at = |i: f64, j: f64| self.texels[wrap(j, h) * w + wrap(i, w)].map(f64::from);
        let (a, b, c, d) = (
            at(x0, y0),
            at(x0 + 1.0, y0),
            at(x0, y0 + 1.0),
            at(x0 + 1.0, y0 + 1.0),
        );
        [0, 1, 2].map(|k| {
            (a[k] * (1.0 - fx) + b[k] * fx) * (1.0 - fy) + (c[k] * (1.0 - fx) + d[k] * fx) * fy
        })
    }
}

/// Where a source mesh's colour comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum Colours {
    /// Per-corner texture coordinates (`uv_triangles[t]` indexes `uvs` for the corners of triangle t) into a
    /// texture.
    Texture {
        uvs: Vec<[f64; 2]>,
        uv_triangles: Vec<[u32; 3]>,
        texture: Texture,
    },
    /// One sRGB colour per vertex.
    Vertex(Vec<[u8; 3]>),
}

/// A mesh as read from its file, with its colour.
#[derive(Debug, Clone, PartialEq)]
pub struct ColourSource {
    pub mesh: Mesh,
    pub colours: Colours,
}

impl ColourSource {
    /// Checks that the colour data fits the mesh, so that lookups cannot fail.
    pub fn validate(&self) -> Result<(), String> {
        let nt = self.mesh.triangles.len();
        match &self.colours {
            Colours::Texture {
                uvs,
                uv_triangles,
                texture,
            } => {
                if uv_triangles.len() != nt {
                    return Err(format!(
                        "{} triangles have texture coordinates, the mesh has {nt}",
                        uv_triangles.len()
                    ));
                }
                if let Some(bad) = uv_triangles
                    .iter()
                    .flatten()
                    .find(|&&i| i as usize >= uvs.len())
                {
                    return Err(format!(
                        "texture coordinate {bad} but there are {}",
                        uvs.len()
                    ));
                }
                if texture.width == 0
                    || texture.height == 0
                    || texture.texels.len() != texture.width * texture.height
                {
                    return Err(format!(
                        "a {}×{} texture with {} texels",
                        texture.width,
                        texture.height,
                        texture.texels.len()
                    ));
                }
                if uvs.iter().flatten().any(|c| !c.is_finite()) {
                    return Err("a texture coordinate is not finite".into());
                }
            }
            Colours::Vertex(c) if c.len() != self.mesh.positions.len() => {
                return Err(format!(
                    "{} vertex colours for {} vertices",
                    c.len(),
                    self.mesh.positions.len()
                ))
            }
            Colours::Vertex(_) => {}
        }
        Ok(())
    }
}

/// The m×m base colour image of the surface points `points` (texel (a, b) at `points[b·m + a]`).
pub fn colour_image(source: &ColourSource, points: &[[f64; 3]], m: usize) -> SampleGrid {
    let bvh = Bvh::new(&source.mesh);
    let colour_at = |p: [f64; 3]| -> [u16; 3] {
        let Some((t, w)) = bvh.nearest_triangle(p) else {
            return [0; 3];
        };
        let c = match &source.colours {
            Colours::Texture {
                uvs,
                uv_triangles,
                texture,
            } => {
                let corner = uv_triangles[t].map(|i| uvs[i as usize]);
                let uv =
                    [0, 1].map(|k| w[0] * corner[0][k] + w[1] * corner[1][k] + w[2] * corner[2][k]);
                texture.sample(uv[0], uv[1])
            }
            Colours::Vertex(colours) => {
                let corner = source.mesh.triangles[t].map(|v| colours[v as usize].map(f64::from));
                [0, 1, 2].map(|k| w[0] * corner[0][k] + w[1] * corner[1][k] + w[2] * corner[2][k])
            }
        };
        c.map(|v| v.round().clamp(0.0, 255.0) as u16)
    };
    // Two halves on two threads: each texel's lookup is independent and deterministic.
    let colour_at = &colour_at;
    let half = points.len().div_ceil(2).max(1);
    let texels: Vec<[u16; 3]> = std::thread::scope(|s| {
        let parts: Vec<_> = points
            .chunks(half)
            .map(|chunk| s.spawn(move || chunk.iter().map(|&p| colour_at(p)).collect::<Vec<_>>()))
            .collect();
        parts
            .into_iter()
            .flat_map(|h| h.join().expect("colour worker"))
            .collect()
    });
    SampleGrid::new(m, 8, texels).expect("m×m texels of 8 bits")
}
